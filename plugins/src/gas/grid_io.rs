//! Readers of tabulated gas fields: CSV with a header of named columns, and legacy VTK
//! (ASCII) `STRUCTURED_POINTS` or `RECTILINEAR_GRID`. Both give a [`GridData`]: the
//! node coordinates along each axis and the node values, x fastest. Errors name the
//! file's line; no input makes a reader panic.
//!
//! Names (case-insensitive): coordinates `x`, `y`, `z` (3-D) or `x`, `r` (axisymmetric);
//! `density` (or `rho`, kg/m^3), `temperature` (or `T`, K), `pressure` (or `p`, Pa),
//! velocity components `u`, `v`, `w` (m/s; in an axisymmetric field `u` is axial and `v`
//! radial), or in VTK a `VECTORS velocity` (or `U`) array. Other columns and arrays are
//! ignored.

use std::path::Path;

/// The axes of a field: 3-D (x, y, z) or axisymmetric about x (x, r).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Geometry {
    /// Nodes at (x, y, z), velocity (u, v, w).
    ThreeD,
    /// Nodes at (x, r), r >= 0 the distance from the axis; velocity (u axial, v radial).
    Axisymmetric,
}

impl Geometry {
    fn axes(self) -> usize {
        match self {
            Geometry::ThreeD => 3,
            Geometry::Axisymmetric => 2,
        }
    }
}

/// A field on a rectilinear grid (SI units).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GridData {
    /// Node coordinates along each axis, strictly increasing (m); the third is `[0]` for
    /// an axisymmetric field.
    pub coords: [Vec<f64>; 3],
    /// Density at the nodes (kg/m^3), if given.
    pub density: Option<Vec<f64>>,
    /// Temperature at the nodes (K).
    pub temperature: Vec<f64>,
    /// Pressure at the nodes (Pa), if given.
    pub pressure: Option<Vec<f64>>,
    /// Velocity components at the nodes (m/s): u, v, w (w zero when axisymmetric).
    pub velocity: [Vec<f64>; 3],
}

impl GridData {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.coords.iter().map(Vec::len).product()
    }

    /// Whether the grid has no node.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Checks the values: finite, positive density, temperature and pressure, velocity
    /// components below [`dusty_core::scene::SPEED_MAX`] (m/s), r >= 0.
    fn validate(&self, geometry: Geometry) -> Result<(), String> {
        let node = |n: usize| {
            let (nx, ny) = (self.coords[0].len(), self.coords[1].len());
            let (i, j, k) = (n % nx, (n / nx) % ny, n / (nx * ny));
            let c = [self.coords[0][i], self.coords[1][j], self.coords[2][k]];
            match geometry {
                Geometry::ThreeD => format!("node (x, y, z) = ({}, {}, {})", c[0], c[1], c[2]),
                Geometry::Axisymmetric => format!("node (x, r) = ({}, {})", c[0], c[1]),
            }
        };
        if self.density.is_none() && self.pressure.is_none() {
            return Err("give `density` or `pressure` (or both)".into());
        }
        let positive = [
            ("density", self.density.as_ref()),
            ("temperature", Some(&self.temperature)),
            ("pressure", self.pressure.as_ref()),
        ];
        for (name, values) in positive {
            if let Some(v) = values {
                if let Some(n) = v.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
                    return Err(format!(
                        "{name} at {} is {}: it must be positive and finite (fill the body's inside with a valid state)",
                        node(n),
                        dusty_core::units::shown(v[n])
                    ));
                }
            }
        }
        let most = dusty_core::scene::SPEED_MAX;
        for (name, v) in ["u", "v", "w"].iter().zip(&self.velocity) {
            if let Some(n) = v.iter().position(|x| x.is_nan() || x.abs() > most) {
                return Err(format!(
                    "{name} at {} is {}: a gas velocity must be finite and below {most:e} m/s \
                     (past the fastest meteors)",
                    node(n),
                    dusty_core::units::shown(v[n])
                ));
            }
        }
        if geometry == Geometry::Axisymmetric && self.coords[1][0] < 0.0 {
            return Err(format!(
                "r = {} < 0: an axisymmetric field has r >= 0",
                self.coords[1][0]
            ));
        }
        Ok(())
    }
}

/// Reads a field by extension: `.csv` or `.vtk` (case-insensitive).
pub fn read_grid(path: &Path, geometry: Geometry) -> Result<GridData, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let data = match ext.as_str() {
        "csv" => parse_csv(&text, geometry),
        "vtk" => parse_vtk(&text, geometry),
        _ => Err(format!("unknown field format `.{ext}`; use .csv or .vtk")),
    }
    .and_then(|d| d.validate(geometry).map(|_| d))
    .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(data)
}

/// Which quantity a column or array name stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Quantity {
    Coord(usize),
    Density,
    Temperature,
    Pressure,
    Velocity(usize),
}

fn quantity(name: &str, geometry: Geometry) -> Option<Quantity> {
    let n = name.trim().trim_matches('"').to_ascii_lowercase();
    Some(match (n.as_str(), geometry) {
        ("x", _) => Quantity::Coord(0),
        ("y", Geometry::ThreeD) | ("r", Geometry::Axisymmetric) => Quantity::Coord(1),
        ("z", Geometry::ThreeD) => Quantity::Coord(2),
        ("density" | "rho", _) => Quantity::Density,
        ("temperature" | "t", _) => Quantity::Temperature,
        ("pressure" | "p", _) => Quantity::Pressure,
        ("u", _) => Quantity::Velocity(0),
        ("v", _) => Quantity::Velocity(1),
        ("w", Geometry::ThreeD) => Quantity::Velocity(2),
        _ => return None,
    })
}

/// Sorted distinct values.
fn distinct(v: &[f64]) -> Vec<f64> {
    let mut d = v.to_vec();
    d.sort_by(f64::total_cmp);
    d.dedup();
    d
}

/// Parses CSV: comment lines start with `#`; the first other line names the columns;
/// each row is one node, in any order, and every node of the grid spanned by the distinct
/// coordinates must appear exactly once.
pub fn parse_csv(text: &str, geometry: Geometry) -> Result<GridData, String> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(n, l)| (n + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (_, header) = lines.next().ok_or("no header line")?;
    let names: Vec<&str> = header.split(',').collect();
    let columns: Vec<Option<Quantity>> = names.iter().map(|n| quantity(n, geometry)).collect();
    let find = |q: Quantity| columns.iter().position(|c| *c == Some(q));
    for (k, q) in columns.iter().enumerate() {
        if q.is_some() && columns[..k].contains(q) {
            return Err(format!("column `{}` appears twice", names[k].trim()));
        }
    }
    let axes = geometry.axes();
    let coord_names = match geometry {
        Geometry::ThreeD => ["x", "y", "z"],
        Geometry::Axisymmetric => ["x", "r", ""],
    };
    let vel_names = ["u", "v", "w"];
    let mut need = Vec::new();
    for a in 0..axes {
        need.push((Quantity::Coord(a), coord_names[a]));
        need.push((Quantity::Velocity(a), vel_names[a]));
    }
    need.push((Quantity::Temperature, "temperature"));
    for (q, name) in &need {
        if find(*q).is_none() {
            return Err(format!(
                "line 1: no column `{name}`; the columns are {header:?}"
            ));
        }
    }
    let mut rows: Vec<(usize, Vec<f64>)> = Vec::new();
    for (ln, line) in lines {
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != names.len() {
            return Err(format!(
                "line {ln}: {} cells, the header has {}",
                cells.len(),
                names.len()
            ));
        }
        let mut vals = vec![f64::NAN; names.len()];
        for (k, cell) in cells.iter().enumerate() {
            if columns[k].is_some() {
                vals[k] = cell.trim().parse::<f64>().map_err(|_| {
                    format!(
                        "line {ln}: column `{}`: `{}` is not a number",
                        names[k].trim(),
                        cell.trim()
                    )
                })?;
            }
        }
        rows.push((ln, vals));
    }
    if rows.is_empty() {
        return Err("no data rows".into());
    }
    let mut coords: [Vec<f64>; 3] = [vec![0.0], vec![0.0], vec![0.0]];
    let mut cols = [0usize; 3];
    for a in 0..axes {
        cols[a] = find(Quantity::Coord(a)).unwrap_or_default();
        let all: Vec<f64> = rows.iter().map(|(_, v)| v[cols[a]]).collect();
        if let Some(r) = rows.iter().find(|(_, v)| !v[cols[a]].is_finite()) {
            return Err(format!("line {}: `{}` is not finite", r.0, coord_names[a]));
        }
        coords[a] = distinct(&all);
    }
    let dims = [coords[0].len(), coords[1].len(), coords[2].len()];
    let n = dims
        .iter()
        .try_fold(1usize, |a, &d| a.checked_mul(d))
        .unwrap_or(usize::MAX);
    if n != rows.len() {
        return Err(format!(
            "the {} rows do not form a full grid: the coordinates take {} x {}{} distinct values ({n} nodes)",
            rows.len(),
            dims[0],
            dims[1],
            if axes == 3 {
                format!(" x {}", dims[2])
            } else {
                String::new()
            }
        ));
    }
    let column = |q: Quantity| find(q);
    let mut data = GridData {
        coords,
        density: column(Quantity::Density).map(|_| vec![0.0; n]),
        temperature: vec![0.0; n],
        pressure: column(Quantity::Pressure).map(|_| vec![0.0; n]),
        velocity: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
    };
    let mut seen = vec![0usize; n];
    for (ln, v) in &rows {
        let mut idx = [0usize; 3];
        for a in 0..axes {
            idx[a] = data.coords[a]
                .binary_search_by(|c| c.total_cmp(&v[cols[a]]))
                .unwrap_or_default();
        }
        let node = idx[0] + dims[0] * (idx[1] + dims[1] * idx[2]);
        if seen[node] != 0 {
            return Err(format!("line {ln}: the same node as line {}", seen[node]));
        }
        seen[node] = *ln;
        let get = |q: Quantity| column(q).map(|c| v[c]);
        if let (Some(d), Some(x)) = (data.density.as_mut(), get(Quantity::Density)) {
            d[node] = x;
        }
        if let (Some(d), Some(x)) = (data.pressure.as_mut(), get(Quantity::Pressure)) {
            d[node] = x;
        }
        data.temperature[node] = get(Quantity::Temperature).unwrap_or_default();
        for a in 0..axes {
            data.velocity[a][node] = get(Quantity::Velocity(a)).unwrap_or_default();
        }
    }
    Ok(data)
}

/// Tokens of a text with their line numbers.
struct Tokens<'a> {
    items: Vec<(usize, &'a str)>,
    at: usize,
}

impl<'a> Tokens<'a> {
    fn next(&mut self, what: &str) -> Result<(usize, &'a str), String> {
        let t = self
            .items
            .get(self.at)
            .copied()
            .ok_or_else(|| format!("the file ends where {what} was expected"))?;
        self.at += 1;
        Ok(t)
    }

    fn peek(&self) -> Option<(usize, &'a str)> {
        self.items.get(self.at).copied()
    }

    fn number<T: std::str::FromStr>(&mut self, what: &str) -> Result<T, String> {
        let (ln, t) = self.next(what)?;
        t.parse()
            .map_err(|_| format!("line {ln}: {what}: `{t}` is not a number"))
    }

    fn keyword(&mut self, want: &str) -> Result<usize, String> {
        let (ln, t) = self.next(want)?;
        if t.eq_ignore_ascii_case(want) {
            Ok(ln)
        } else {
            Err(format!("line {ln}: `{t}` where `{want}` was expected"))
        }
    }

    fn numbers(&mut self, n: usize, what: &str) -> Result<Vec<f64>, String> {
        let left = self.items.len().saturating_sub(self.at);
        if n > left {
            let ln = self.items.last().map_or(0, |t| t.0);
            return Err(format!(
                "line {ln}: {what} needs {n} values, the file holds only {left} more"
            ));
        }
        (0..n).map(|_| self.number(what)).collect()
    }
}

/// The node coordinates of a `STRUCTURED_POINTS` or `RECTILINEAR_GRID` dataset (`kind`,
/// named on line `ln`) of `dims` nodes, read from its header.
fn vtk_coords(
    tk: &mut Tokens<'_>,
    kind: &str,
    dims: &[usize],
    ln: usize,
) -> Result<[Vec<f64>; 3], String> {
    Ok(match kind {
        "STRUCTURED_POINTS" => {
            let (mut origin, mut spacing) = (None, None);
            while origin.is_none() || spacing.is_none() {
                let (ln, t) = tk.next("ORIGIN or SPACING")?;
                match t.to_ascii_uppercase().as_str() {
                    "ORIGIN" => origin = Some(tk.numbers(3, "ORIGIN")?),
                    "SPACING" | "ASPECT_RATIO" => spacing = Some(tk.numbers(3, "SPACING")?),
                    _ => {
                        return Err(format!(
                            "line {ln}: `{t}` where ORIGIN or SPACING was expected"
                        ));
                    }
                }
            }
            let (o, s) = (origin.unwrap_or_default(), spacing.unwrap_or_default());
            std::array::from_fn(|a| (0..dims[a]).map(|i| o[a] + i as f64 * s[a]).collect())
        }
        "RECTILINEAR_GRID" => {
            let mut c: [Vec<f64>; 3] = Default::default();
            for (a, name) in ["X_COORDINATES", "Y_COORDINATES", "Z_COORDINATES"]
                .iter()
                .enumerate()
            {
                let ln = tk.keyword(name)?;
                let n: usize = tk.number(name)?;
                if n != dims[a] {
                    return Err(format!(
                        "line {ln}: {name} has {n} values, DIMENSIONS says {}",
                        dims[a]
                    ));
                }
                tk.next("a data type")?;
                c[a] = tk.numbers(n, name)?;
            }
            c
        }
        other => {
            return Err(format!(
                "line {ln}: dataset `{other}`: use STRUCTURED_POINTS or RECTILINEAR_GRID"
            ));
        }
    })
}

/// Reads the `POINT_DATA` arrays of `n` nodes (`SCALARS`, `VECTORS`, `FIELD`) into
/// `data`: its density and pressure where given, and the temperature and velocity that
/// every field needs.
fn vtk_point_data(
    tk: &mut Tokens<'_>,
    n: usize,
    geometry: Geometry,
    data: &mut GridData,
) -> Result<(), String> {
    let mut temperature = None;
    let mut velocity: Option<[Vec<f64>; 3]> = None;
    let mut put = |name: &str, comps: usize, vals: Vec<f64>, ln: usize| -> Result<(), String> {
        let lname = name.to_ascii_lowercase();
        let scalar = |vals: Vec<f64>| -> Result<Vec<f64>, String> {
            if comps == 1 {
                Ok(vals)
            } else {
                Err(format!(
                    "line {ln}: `{name}` has {comps} components, 1 expected"
                ))
            }
        };
        match (lname.as_str(), quantity(name, geometry)) {
            ("velocity" | "u", _) if comps == 3 => {
                velocity = Some(std::array::from_fn(|c| {
                    (0..n)
                        .map(|i| {
                            if c < geometry.axes() {
                                vals[3 * i + c]
                            } else {
                                0.0
                            }
                        })
                        .collect()
                }));
            }
            (_, Some(Quantity::Density)) => data.density = Some(scalar(vals)?),
            (_, Some(Quantity::Temperature)) => temperature = Some(scalar(vals)?),
            (_, Some(Quantity::Pressure)) => data.pressure = Some(scalar(vals)?),
            _ => {}
        }
        Ok(())
    };
    while let Some((ln, t)) = tk.peek() {
        tk.at += 1;
        match t.to_ascii_uppercase().as_str() {
            "SCALARS" => {
                let (_, name) = tk.next("a SCALARS name")?;
                tk.next("a data type")?;
                let mut comps = 1;
                if let Some((_, c)) = tk.peek() {
                    if let Ok(c) = c.parse::<usize>() {
                        comps = c;
                        tk.at += 1;
                    }
                }
                tk.keyword("LOOKUP_TABLE")?;
                tk.next("a lookup table name")?;
                let vals = tk.numbers(n * comps, name)?;
                put(name, comps, vals, ln)?;
            }
            "VECTORS" => {
                let (_, name) = tk.next("a VECTORS name")?;
                tk.next("a data type")?;
                let vals = tk.numbers(3 * n, name)?;
                put(name, 3, vals, ln)?;
            }
            "FIELD" => {
                tk.next("a FIELD name")?;
                let arrays: usize = tk.number("the number of arrays")?;
                for _ in 0..arrays {
                    let (aln, name) = tk.next("an array name")?;
                    let comps: usize = tk.number("the number of components")?;
                    let tuples: usize = tk.number("the number of tuples")?;
                    if tuples != n {
                        return Err(format!(
                            "line {aln}: `{name}` has {tuples} tuples, the grid {n} nodes"
                        ));
                    }
                    tk.next("a data type")?;
                    let vals = tk.numbers(comps * tuples, name)?;
                    put(name, comps, vals, aln)?;
                }
            }
            "LOOKUP_TABLE" | "METADATA" | "INFORMATION" => {
                return Err(format!("line {ln}: `{t}` blocks are not read; remove them"));
            }
            _ => {
                return Err(format!(
                    "line {ln}: `{t}` where SCALARS, VECTORS or FIELD was expected"
                ));
            }
        }
    }
    data.temperature = temperature.ok_or("no `temperature` array")?;
    data.velocity = velocity.ok_or("no `velocity` VECTORS array")?;
    Ok(())
}

/// Parses legacy VTK, ASCII: `STRUCTURED_POINTS` (DIMENSIONS, ORIGIN, SPACING) or
/// `RECTILINEAR_GRID` (DIMENSIONS, X/Y/Z_COORDINATES), then `POINT_DATA` with `SCALARS`
/// (a LOOKUP_TABLE line after each), `VECTORS` and `FIELD` arrays. An axisymmetric field
/// uses x along the axis, y as r, and one node along z.
pub fn parse_vtk(text: &str, geometry: Geometry) -> Result<GridData, String> {
    let mut lines = text.lines();
    let first = lines.next().unwrap_or_default();
    if !first
        .trim_start()
        .to_ascii_lowercase()
        .starts_with("# vtk datafile")
    {
        return Err("line 1: not a legacy VTK file (`# vtk DataFile Version ...`)".into());
    }
    let _title = lines.next();
    let format = lines.next().unwrap_or_default().trim();
    if !format.eq_ignore_ascii_case("ascii") {
        return Err(format!(
            "line 3: `{format}`: only ASCII legacy VTK is read; convert binary files to ASCII"
        ));
    }
    let items = text
        .lines()
        .enumerate()
        .skip(3)
        .flat_map(|(n, l)| l.split_whitespace().map(move |t| (n + 1, t)))
        .collect();
    let mut tk = Tokens { items, at: 0 };
    tk.keyword("DATASET")?;
    let (ln, kind) = tk.next("a dataset type")?;
    let kind = kind.to_ascii_uppercase();
    tk.keyword("DIMENSIONS")?;
    let dims: Vec<usize> = (0..3)
        .map(|_| tk.number::<usize>("DIMENSIONS"))
        .collect::<Result<_, _>>()?;
    if dims.contains(&0) {
        return Err(format!("line {ln}: DIMENSIONS must be positive"));
    }
    // every node needs at least one value per field: a file cannot hold more nodes than
    // it has numbers (and a bad header must not make us allocate for them)
    let left = tk.items.len().saturating_sub(tk.at);
    let nodes = dims.iter().try_fold(1usize, |a, &d| a.checked_mul(d));
    if nodes.is_none_or(|n| n > left) || dims.iter().any(|&d| d > left) {
        return Err(format!(
            "line {ln}: DIMENSIONS {} {} {} promise more nodes than the {left} values the file holds",
            dims[0], dims[1], dims[2]
        ));
    }
    if geometry == Geometry::Axisymmetric && dims[2] != 1 {
        return Err(format!(
            "line {ln}: an axisymmetric field has one node along z (DIMENSIONS nx nr 1), got {}",
            dims[2]
        ));
    }
    let coords = vtk_coords(&mut tk, &kind, &dims, ln)?;
    for (a, c) in coords.iter().enumerate() {
        if c.windows(2)
            .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return Err(format!(
                "the coordinates along axis {} must increase strictly (SPACING > 0)",
                ["x", "y", "z"][a]
            ));
        }
    }
    let n: usize = dims.iter().product();
    let ln = tk.keyword("POINT_DATA")?;
    let np: usize = tk.number("POINT_DATA")?;
    if np != n {
        return Err(format!(
            "line {ln}: POINT_DATA {np}, but the grid has {n} nodes"
        ));
    }
    let mut data = GridData {
        coords,
        ..Default::default()
    };
    vtk_point_data(&mut tk, n, geometry, &mut data)?;
    Ok(data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_rows_in_any_order_fill_the_grid() {
        let t = "# a comment\nx,r,T,u,v,rho,extra\n1,0,300,10,0,1.0,a\n0,0,200,5,0,0.5,b\n0,2,250,6,1,0.7,c\n1,2,350,11,2,1.2,d\n";
        let d = parse_csv(t, Geometry::Axisymmetric).unwrap();
        assert_eq!(d.coords[0], vec![0.0, 1.0]);
        assert_eq!(d.coords[1], vec![0.0, 2.0]);
        assert_eq!(d.temperature, vec![200.0, 300.0, 250.0, 350.0]);
        assert_eq!(d.velocity[1], vec![0.0, 0.0, 1.0, 2.0]);
        assert_eq!(d.density, Some(vec![0.5, 1.0, 0.7, 1.2]));
        assert_eq!(d.pressure, None);
    }

    #[test]
    fn csv_errors_name_the_line_and_column() {
        let g = Geometry::ThreeD;
        let e = parse_csv("x,y,z,T,u,v\n", g).unwrap_err();
        assert!(e.contains("no column `w`"), "{e}");
        let e = parse_csv("x,y,z,T,u,v,w,p\n0,0,0,300,1,2,abc,1e5\n", g).unwrap_err();
        assert_eq!(e, "line 2: column `w`: `abc` is not a number");
        let e = parse_csv(
            "x,y,z,T,u,v,w,p\n0,0,0,300,1,2,3,1e5\n1,0,0,300,1,2,3,1e5\n0,1,0,300,1,2,3,1e5\n",
            g,
        )
        .unwrap_err();
        assert!(
            e.contains("do not form a full grid: the coordinates take 2 x 2 x 1"),
            "{e}"
        );
        let e = parse_csv("x,y,z,T,u,v,w,p\n0,0,0,300,1,2,3,1e5\n1,0,0,300,1,2,3,1e5\n0,1,0,300,1,2,3,1e5\n0,1,0,300,1,2,3,1e5\n", g)
            .unwrap_err();
        assert_eq!(e, "line 5: the same node as line 4");
        let e = parse_csv("x,y,z,T,u,v,w,p\n0,0,0,300,1,2,3\n", g).unwrap_err();
        assert_eq!(e, "line 2: 7 cells, the header has 8");
    }

    #[test]
    fn a_non_positive_temperature_names_the_node() {
        let t = "x,r,T,u,v,p\n0,0,300,1,0,1e5\n1,0,0,1,0,1e5\n";
        let d = parse_csv(t, Geometry::Axisymmetric).unwrap();
        let e = d.validate(Geometry::Axisymmetric).unwrap_err();
        assert!(
            e.starts_with("temperature at node (x, r) = (1, 0) is 0"),
            "{e}"
        );
    }

    #[test]
    fn vtk_structured_points_and_rectilinear_grids() {
        let sp = "# vtk DataFile Version 3.0\nfield\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 1 1\nORIGIN 0 0 0\nSPACING 0.5 1 1\nPOINT_DATA 2\nSCALARS temperature double 1\nLOOKUP_TABLE default\n300 310\nSCALARS pressure float\nLOOKUP_TABLE default\n1e5 2e5\nVECTORS velocity double\n1 2 3 4 5 6\n";
        let d = parse_vtk(sp, Geometry::ThreeD).unwrap();
        assert_eq!(d.coords[0], vec![0.0, 0.5]);
        assert_eq!(d.temperature, vec![300.0, 310.0]);
        assert_eq!(d.velocity[2], vec![3.0, 6.0]);
        let rg = "# vtk DataFile Version 2.0\nf\nASCII\nDATASET RECTILINEAR_GRID\nDIMENSIONS 2 1 1\nX_COORDINATES 2 double\n0 0.5\nY_COORDINATES 1 double\n0\nZ_COORDINATES 1 double\n0\nPOINT_DATA 2\nFIELD data 3\ntemperature 1 2 double\n300 310\npressure 1 2 double\n1e5 2e5\nvelocity 3 2 double\n1 2 3 4 5 6\n";
        assert_eq!(parse_vtk(rg, Geometry::ThreeD).unwrap(), d);
        let e = parse_vtk(&sp.replace("ASCII", "BINARY"), Geometry::ThreeD).unwrap_err();
        assert!(e.starts_with("line 3: `BINARY`: only ASCII"), "{e}");
        let e = parse_vtk(&sp.replace("300 310", "300 hot"), Geometry::ThreeD).unwrap_err();
        assert_eq!(e, "line 11: temperature: `hot` is not a number");
        let e = parse_vtk(
            &sp.replace("POINT_DATA 2", "POINT_DATA 3"),
            Geometry::ThreeD,
        )
        .unwrap_err();
        assert_eq!(e, "line 8: POINT_DATA 3, but the grid has 2 nodes");
    }
}
