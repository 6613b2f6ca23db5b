//! What is measured during a run and written at its end.

use crate::build::{BuildCtx, ParamError};
use crate::error::StateError;
use crate::events::{EventLog, RunCounts};
use crate::output::OutputDir;
use crate::particles::{Particles, Totals};
use crate::plugin::Obstacle;
use crate::species::SpeciesTable;
use std::fmt;

/// What a diagnostic needs the core to keep or compute (the LAMMPS `setmask` idea: the
/// core does no work that no diagnostic asked for).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Needs {
    /// Keep every pair collision event of a step.
    pub pair_events: bool,
    /// Keep every wall hit event of a step.
    pub wall_events: bool,
    /// Compute kinetic energy and momentum at output times.
    pub totals: bool,
}

impl Needs {
    /// The union of two sets of needs.
    pub fn or(self, o: Needs) -> Needs {
        Needs {
            pair_events: self.pair_events || o.pair_events,
            wall_events: self.wall_events || o.wall_events,
            totals: self.totals || o.totals,
        }
    }
}

/// The state of the run after a step (or at t = 0, with an empty log).
pub struct Frame<'a> {
    /// Steps done.
    pub step: u64,
    /// Time (s).
    pub time: f64,
    /// The time step (s).
    pub dt: f64,
    /// Whether this is an output time (every `[output] every` steps, and the last step).
    pub output_due: bool,
    /// The particles.
    pub particles: &'a Particles,
    /// The species table.
    pub species: &'a SpeciesTable,
    /// The events of the step just done.
    pub log: &'a EventLog,
    /// Totals since the start of the run.
    pub counts: &'a RunCounts,
    /// Kinetic energy and momentum now, at output times if some diagnostic needs them.
    pub totals: Option<Totals>,
    /// The obstacle, if any.
    pub obstacle: Option<&'a dyn Obstacle>,
    /// The gas field, if any.
    pub gas: Option<&'a dyn crate::plugin::GasField>,
}

/// A diagnostic: records frames and writes its files.
pub trait Diagnostic: Send + fmt::Debug {
    /// What it needs.
    fn needs(&self) -> Needs;

    /// Records a frame: at t = 0 and after every step.
    fn record(&mut self, frame: &Frame<'_>);

    /// Writes its files (atomically, through `out`), at the end of the run.
    fn write(&self, out: &OutputDir) -> std::io::Result<()>;

    /// Writes what it has ready during the run (after each step, and once more before
    /// [`write`](Diagnostic::write)): snapshot series that should not wait in memory.
    /// Default: nothing.
    fn flush(&mut self, out: &OutputDir) -> std::io::Result<()> {
        let _ = out;
        Ok(())
    }

    /// What it has accumulated, for checkpoints (JSON, every f64 exact); `Null` for a
    /// diagnostic that keeps nothing between frames.
    fn save_state(&self) -> serde_json::Value {
        serde_json::Value::Null
    }

    /// Restores what [`save_state`](Diagnostic::save_state) gave (after the frame at
    /// t = 0 of the restarted run, which it replaces).
    fn load_state(&mut self, state: &serde_json::Value) -> Result<(), StateError> {
        let _ = state;
        Ok(())
    }

    /// What it found that the user should know once the run has reached its end (a
    /// sampling window that had not settled, with the step to take): shown on the
    /// terminal and kept in `summary.json` under `warnings`. Default: nothing.
    fn warnings(&self) -> Vec<String> {
        Vec::new()
    }

    /// Adds its entries to `summary.json`.
    fn summary(&self, summary: &mut serde_json::Map<String, serde_json::Value>) {
        let _ = summary;
    }
}

/// Config of a [`Diagnostic`] (`[[diagnostics]]`).
#[typetag::serde(tag = "type")]
pub trait DiagnosticConfig: fmt::Debug + Send + Sync {
    /// Builds the diagnostic.
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn Diagnostic>, ParamError>;
}
super::plugin_kind!(DiagnosticConfig, Diagnostic);
