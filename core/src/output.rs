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
