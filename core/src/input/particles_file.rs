//! Initial particles from a CSV file (`[particles] file = "initial.csv"`): one
//! computational particle per row, columns named in a header row, in SI units:
//!
//! ```text
//! # comment lines start with '#'
//! x,y,z,vx,vy,vz
//! 0.001,0.002,0.003,10,0,0
//! ```
//!
//! `x, y, z` (m) and `vx, vy, vz` (m/s) are required, in any order; other columns are
//! ignored, but every row has as many values as the header has columns. Errors name the
//! file, the line and the column.

use crate::math::Vec3;
use std::path::Path;

/// Particles read from a file.
#[derive(Clone, Debug, PartialEq)]
pub struct InitialParticles {
    /// The file as the case names it.
    pub file: String,
    /// Positions (m).
    pub pos: Vec<Vec3>,
    /// Velocities (m/s).
    pub vel: Vec<Vec3>,
    /// The file's line of each particle (1-based), for messages.
    pub line: Vec<usize>,
}

/// Reads `path` (shown as `shown` in messages).
pub fn read_particles(
    path: &Path,
    shown: &str,
    max_particles: u64,
) -> Result<InitialParticles, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read {shown}: {e}"))?;
    if !meta.is_file() {
        return Err(format!(
            "{shown} is not a regular file (a device, a pipe or a folder): give a CSV file"
        ));
    }
    // a row takes at least 12 bytes ("0,0,0,0,0,0\n"); more than max_particles rows of
    // up to MAX_ROW_BYTES cannot be meant
    let most = max_particles
        .saturating_mul(MAX_ROW_BYTES)
        .saturating_add(1 << 20);
    if meta.len() > most {
        return Err(format!(
            "{shown} has {} bytes, more than [run] max_particles = {max_particles} rows of up \
             to {MAX_ROW_BYTES} bytes could take",
            meta.len()
        ));
    }
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {shown}: {e}"))?;
    parse_particles(&text, shown)
}

/// The longest row of a particles file that [`read_particles`] allows for in its size
/// check (bytes).
pub const MAX_ROW_BYTES: u64 = 1024;

/// Parses the text of a particles file.
pub fn parse_particles(text: &str, shown: &str) -> Result<InitialParticles, String> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(k, l)| (k + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (hline, header) = lines
        .next()
        .ok_or_else(|| format!("{shown} is empty: it needs a header row `x,y,z,vx,vy,vz`"))?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let col = |n: &str| -> Result<usize, String> {
        let k = names.iter().position(|h| *h == n).ok_or_else(|| {
            format!("{shown} line {hline}: no column `{n}`; the header needs x, y, z, vx, vy, vz, got `{header}`")
        })?;
        if names[k + 1..].contains(&n) {
            return Err(format!(
                "{shown} line {hline}: column `{n}` appears twice in `{header}`"
            ));
        }
        Ok(k)
    };
    let idx = [
        col("x")?,
        col("y")?,
        col("z")?,
        col("vx")?,
        col("vy")?,
        col("vz")?,
    ];
    let mut out = InitialParticles {
        file: shown.to_string(),
        pos: Vec::new(),
        vel: Vec::new(),
        line: Vec::new(),
    };
    for (ln, l) in lines {
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        // a row of another length than the header is malformed (a comma too many or too
        // few would shift the columns after it)
        if f.len() != names.len() {
            return Err(format!(
                "{shown} line {ln}: {} values, but the header on line {hline} names {} columns (`{header}`)",
                f.len(),
                names.len()
            ));
        }
        let mut v = [0.0; 6];
        for (k, &c) in idx.iter().enumerate() {
            let name = ["x", "y", "z", "vx", "vy", "vz"][k];
            // (in range: the row has as many values as the header has columns)
            let s = f[c];
            let x: f64 = s.parse().map_err(|_| {
                format!("{shown} line {ln}: `{s}` in column `{name}` is not a number")
            })?;
            if !x.is_finite() {
                return Err(format!(
                    "{shown} line {ln}: column `{name}` must be finite, got {s}"
                ));
            }
            v[k] = x;
        }
        out.pos.push(Vec3::new(v[0], v[1], v[2]));
        out.vel.push(Vec3::new(v[3], v[4], v[5]));
        out.line.push(ln);
    }
    if out.pos.is_empty() {
        return Err(format!("{shown} holds a header but no particles"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_in_any_order_with_comments_and_extras() {
        let p = parse_particles(
            "# two\nvz,vy,vx,id,z,y,x\n3,2,1,7,0.3,0.2,0.1\n\n6,5,4,8,1,2,3\n",
            "f.csv",
        )
        .unwrap();
        assert_eq!(
            p.pos,
            vec![Vec3::new(0.1, 0.2, 0.3), Vec3::new(3.0, 2.0, 1.0)]
        );
        assert_eq!(
            p.vel,
            vec![Vec3::new(1.0, 2.0, 3.0), Vec3::new(4.0, 5.0, 6.0)]
        );
        assert_eq!(p.line, vec![3, 5]);
    }

    #[test]
    fn bad_files_name_the_line_and_column() {
        let e = parse_particles("x,y,z,vx,vy\n", "f.csv").unwrap_err();
        assert_eq!(
            e,
            "f.csv line 1: no column `vz`; the header needs x, y, z, vx, vy, vz, got `x,y,z,vx,vy`"
        );
        let e = parse_particles("x,y,z,vx,vy,vz,x\n1,2,3,4,5,6,7\n", "f.csv").unwrap_err();
        assert_eq!(
            e,
            "f.csv line 1: column `x` appears twice in `x,y,z,vx,vy,vz,x`"
        );
        let e = parse_particles("x,y,z,vx,vy,vz\n1,2,3,4,5,NaN\n", "f.csv").unwrap_err();
        assert_eq!(e, "f.csv line 2: column `vz` must be finite, got NaN");
        let e = parse_particles("x,y,z,vx,vy,vz\n1,2,3,4,five,6\n", "f.csv").unwrap_err();
        assert_eq!(e, "f.csv line 2: `five` in column `vy` is not a number");
        let e = parse_particles("x,y,z,vx,vy,vz\n1,2,3\n", "f.csv").unwrap_err();
        assert_eq!(
            e,
            "f.csv line 2: 3 values, but the header on line 1 names 6 columns (`x,y,z,vx,vy,vz`)"
        );
        let e = parse_particles("# c\nx,y,z,vx,vy,vz\n1,2,3,4,5,6\n1,2,3,4,5,6,7\n", "f.csv")
            .unwrap_err();
        assert_eq!(
            e,
            "f.csv line 4: 7 values, but the header on line 2 names 6 columns (`x,y,z,vx,vy,vz`)"
        );
        assert!(
            parse_particles("", "f.csv")
                .unwrap_err()
                .contains("is empty")
        );
        assert!(
            parse_particles("x,y,z,vx,vy,vz\n", "f.csv")
                .unwrap_err()
                .contains("no particles")
        );
    }
}
