//! Errors of dusty: bad input (exit code 2) and failures of a run (exit code 1).

use std::fmt;

/// A run that cannot go on: what happened and what to change, and where the run stopped
/// once the runner knows it.
#[derive(Clone, Debug, PartialEq)]
pub struct RunError {
    /// The message, for the user.
    pub message: String,
    /// Where the run stopped and what it left (set by the runner, shown after the message).
    pub stopped: Option<Stopped>,
}

/// Where a failed run stopped: its outputs hold the whole steps before.
#[derive(Clone, Debug, PartialEq)]
pub struct Stopped {
    /// Whole steps done.
    pub step: u64,
    /// Simulated time at their end (s).
    pub time: f64,
    /// The output folder, with `summary.json`'s `failed` entry.
    pub outputs: std::path::PathBuf,
}

impl RunError {
    /// A run error with a message.
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
            stopped: None,
        }
    }
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)?;
        if let Some(s) = &self.stopped {
            write!(
                f,
                "\nthe outputs up to t = {:e} s ({} whole steps) are written in {} \
                 (summary.json: `failed`)",
                s.time,
                s.step,
                s.outputs.display()
            )?;
        }
        Ok(())
    }
}

impl std::error::Error for RunError {}

/// A saved state (one plugin's part of a checkpoint) that cannot be restored into the
/// run: shown as `bad <owner> state: <problem>`.
#[derive(Clone, Debug, PartialEq)]
pub struct StateError {
    /// Whose state: the plugin's name (`surface`, `dem`, ...).
    pub owner: &'static str,
    /// What does not fit.
    pub problem: String,
}

impl StateError {
    /// The error of `owner`'s state.
    pub fn new(owner: &'static str, problem: impl Into<String>) -> Self {
        Self {
            owner,
            problem: problem.into(),
        }
    }
}

impl fmt::Display for StateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "bad {} state: {}", self.owner, self.problem)
    }
}

impl std::error::Error for StateError {}

/// Any error of dusty.
#[derive(Debug)]
pub enum Error {
    /// The case file (or a file it names) is not usable: it says where and why.
    Input(crate::input::InputError),
    /// The run failed.
    Run(RunError),
    /// The run was interrupted (SIGINT): its checkpoint and outputs so far are written.
    Interrupted {
        /// Steps done.
        step: u64,
        /// The output folder, to resume from.
        dir: std::path::PathBuf,
    },
    /// Reading or writing a file failed.
    Io {
        /// What was being done, in words before the path ("cannot write").
        action: &'static str,
        /// The file.
        path: std::path::PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
}

impl Error {
    /// The process exit code for this error: 2 for bad input, 130 for an interrupted
    /// run (128 + SIGINT), 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input(_) => 2,
            Error::Interrupted { .. } => 130,
            _ => 1,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Input(e) => write!(f, "{e}"),
            Error::Run(e) => write!(f, "{e}"),
            Error::Interrupted { step, dir } => write!(
                f,
                "interrupted after step {step}: the checkpoint and the outputs so far are in {}; go on with `dusty run --resume {}`",
                dir.display(),
                dir.display()
            ),
            Error::Io {
                action,
                path,
                source,
            } => write!(f, "{action} {}: {source}", path.display()),
        }
    }
}

impl std::error::Error for Error {}

impl From<crate::input::InputError> for Error {
    fn from(e: crate::input::InputError) -> Self {
        Error::Input(e)
    }
}

impl From<RunError> for Error {
    fn from(e: RunError) -> Self {
        Error::Run(e)
    }
}
