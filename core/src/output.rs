//! Output files: every file is written atomically (to a temporary file in the same folder,
//! flushed to disk, then renamed over the old one), so that a run stopped at any moment
//! leaves either the previous complete file or the new complete file, never a torn one.
//! Every CSV file has a header row.

use std::fmt::Write as _;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// The output folder of a run.
#[derive(Clone, Debug)]
pub struct OutputDir {
    dir: PathBuf,
}

impl OutputDir {
    /// Opens (and creates, with its parents) the folder.
    pub fn create(dir: impl Into<PathBuf>) -> io::Result<Self> {
        let dir = dir.into();
        std::fs::create_dir_all(&dir)?;
        Ok(Self { dir })
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// Writes `bytes` to the file `name` in the folder, atomically.
    pub fn write(&self, name: &str, bytes: &[u8]) -> io::Result<()> {
        write_atomic(&self.dir.join(name), bytes)
    }

    /// Writes a CSV file: `header` (comma-separated column names) and one line per row.
    pub fn write_csv(&self, name: &str, header: &str, rows: &[Vec<f64>]) -> io::Result<()> {
        self.write(name, csv(header, rows).as_bytes())
    }
}

/// A CSV text: header line, then rows of numbers in Rust's shortest round-trip form
/// (integers without a decimal point, exponent form below 1e-4), so that reading a value
/// back gives the same `f64` bits.
pub fn csv(header: &str, rows: &[Vec<f64>]) -> String {
    let mut s = String::with_capacity(64 * (rows.len() + 1));
    s.push_str(header);
    s.push('\n');
    for r in rows {
        for (k, v) in r.iter().enumerate() {
            if k > 0 {
                s.push(',');
            }
            if v.fract() == 0.0 && v.abs() < 1e15 {
                let _ = write!(s, "{}", *v as i64);
            } else if (1e-4..1e15).contains(&v.abs()) {
                let _ = write!(s, "{v}");
            } else {
                let _ = write!(s, "{v:e}");
            }
        }
        s.push('\n');
    }
    s
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, fsync, rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "no file name"))?;
    let tmp_name = format!(".{}.tmp-{}", name.to_string_lossy(), std::process::id());
    let tmp = match dir {
        Some(d) => d.join(&tmp_name),
        None => PathBuf::from(&tmp_name),
    };
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// The lock file of a run folder: the process id of the run writing into it.
pub const LOCK: &str = ".dusty.lock";

/// How a run takes its output folder.
#[derive(Clone, Copy, Debug)]
pub enum Claim<'a> {
    /// A new run, whose `case.toml` will be this text. The folder must be empty, or hold
    /// the outputs of a run of this very case (cleared: the run is repeated), or `force`
    /// clears the outputs of another run.
    Fresh {
        /// The text of the new run's `case.toml`.
        case_toml: &'a str,
        /// Clear a folder that holds another run's outputs.
        force: bool,
    },
    /// A resumed run: the folder's files are the run's own and stay.
    Resume,
}

/// An output folder taken by one run: it holds the lock file [`LOCK`] with the process's
/// id until dropped, so that a second run into the same folder is refused while the
/// first one writes.
#[derive(Debug)]
pub struct RunFolder {
    out: OutputDir,
    lock: PathBuf,
}

impl std::ops::Deref for RunFolder {
    type Target = OutputDir;
    fn deref(&self) -> &OutputDir {
        &self.out
    }
}

impl Drop for RunFolder {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.lock);
    }
}

/// Why a folder cannot be taken.
#[derive(Debug)]
pub enum ClaimError {
    /// The system refused (create, read, remove): what was being done, the path and the
    /// system's words.
    Io(&'static str, PathBuf, io::Error),
    /// The folder is in use or holds what the run must not mix with: the message.
    Refused(String),
}

/// Whether the process `pid` is alive (on systems without `/proc`: assumed alive).
fn alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    let proc = Path::new("/proc");
    !proc.is_dir() || proc.join(pid.to_string()).exists()
}

/// The first words of every `case.toml` dusty writes ([`crate::input::resolved_text`]).
pub const CASE_HEADER: &str = "# Resolved by dusty";

/// Whether the text is the `case.toml` of a dusty run (its first line says so).
pub fn is_dusty_case(text: &str) -> bool {
    text.starts_with(CASE_HEADER)
}

/// A `case.toml` without its header comment (which names the file it was resolved from):
/// two runs of the same case from differently written paths have the same body.
fn case_body(text: &str) -> &str {
    let mut rest = text;
    while rest.starts_with('#') {
        rest = rest.split_once('\n').map_or("", |(_, r)| r);
    }
    rest
}

/// Takes `dir` (created with its parents) for a run: refuses it while another live
/// process holds its lock; removes the lock and the temporary files (`.NAME.tmp-PID`) of
/// dead processes (a run killed with SIGKILL); for a [`Claim::Fresh`] run, refuses a
/// folder that holds files of something else, as the variant says, and clears the
/// outputs of an earlier run (every plain file of the folder; subfolders stay).
pub fn claim(dir: &Path, how: Claim<'_>) -> Result<RunFolder, ClaimError> {
    let ioe = |p: &Path| {
        let p = p.to_path_buf();
        move |e| ClaimError::Io("cannot take the output folder", p, e)
    };
    std::fs::create_dir_all(dir)
        .map_err(|e| ClaimError::Io("cannot create the output folder", dir.to_path_buf(), e))?;
    let lock = dir.join(LOCK);
    let me = std::process::id();
    loop {
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&lock)
        {
            Ok(mut f) => {
                f.write_all(me.to_string().as_bytes()).map_err(ioe(&lock))?;
                break;
            }
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
                let text = std::fs::read_to_string(&lock).unwrap_or_default();
                match text.trim().parse::<u32>() {
                    Ok(pid) if alive(pid) => {
                        return Err(ClaimError::Refused(format!(
                            "{} is in use by another dusty run (process {pid}, lock file {}): \
                             wait for it to end, or choose another output folder with --out",
                            dir.display(),
                            LOCK
                        )));
                    }
                    // a dead process's lock (or a torn one): take it over
                    _ => std::fs::remove_file(&lock).map_err(ioe(&lock))?,
                }
            }
            Err(e) => return Err(ClaimError::Io("cannot take the output folder", lock, e)),
        }
    }
    let folder = RunFolder {
        out: OutputDir {
            dir: dir.to_path_buf(),
        },
        lock,
    };
    let mut files = Vec::new();
    for e in std::fs::read_dir(dir).map_err(ioe(dir))? {
        let e = e.map_err(ioe(dir))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if name == LOCK {
            continue;
        }
        // temporaries of dead writers
        if let Some(pid) = name
            .strip_prefix('.')
            .and_then(|n| n.rsplit_once(".tmp-"))
            .and_then(|(_, p)| p.parse::<u32>().ok())
        {
            if !alive(pid) || pid == me {
                std::fs::remove_file(e.path()).map_err(ioe(&e.path()))?;
            }
            continue;
        }
        if e.file_type().map_err(ioe(&e.path()))?.is_file() {
            files.push(e.path());
        }
    }
    if let Claim::Fresh { case_toml, force } = how
        && !files.is_empty()
    {
        let old = std::fs::read_to_string(dir.join("case.toml")).ok();
        match old.as_deref() {
            Some(t) if is_dusty_case(t) && (force || case_body(t) == case_body(case_toml)) => {}
            Some(t) if is_dusty_case(t) => {
                return Err(ClaimError::Refused(format!(
                    "{} holds the outputs of another run (its case.toml is not this run's): \
                     choose another output folder with --out, or pass --force to clear it",
                    dir.display()
                )));
            }
            _ => {
                return Err(ClaimError::Refused(format!(
                    "{} is not empty and holds no dusty run (no case.toml of dusty's; {} files, \
                     {} among them): choose an empty or new output folder with --out",
                    dir.display(),
                    files.len(),
                    files[0].file_name().unwrap_or_default().to_string_lossy()
                )));
            }
        }
        for f in &files {
            std::fs::remove_file(f).map_err(ioe(f))?;
        }
    }
    Ok(folder)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_has_header_and_exact_numbers() {
        let s = csv("a,b", &[vec![1.0, 0.1], vec![-3.0, 1e-7]]);
        assert_eq!(s, "a,b\n1,0.1\n-3,1e-7\n");
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("dusty-out-{}", std::process::id()));
        let out = OutputDir::create(&dir).unwrap();
        out.write("x.txt", b"one").unwrap();
        out.write("x.txt", b"two").unwrap();
        assert_eq!(std::fs::read_to_string(dir.join("x.txt")).unwrap(), "two");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
