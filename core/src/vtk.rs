//! VTK files for ParaView, written by hand (no dependency): XML PolyData (`.vtp`) for
//! particles and surfaces, a ParaView collection (`.pvd`) for a time series, and legacy
//! ASCII structured points (`.vtk`) for fields on a grid.
//!
//! Why by hand and ASCII: the three formats are short to write, ASCII files can be read
//! and diffed by a person and by any VTK reader (ParaView, VisIt, vtkio, meshio), and
//! nothing is added to the build. Binary appended data would be about 3 times smaller and
//! faster to load; a snapshot of 10^5 particles is about 10 MB in ASCII.

use crate::math::Vec3;
use std::fmt::Write;

/// A named array of `components` values per point or cell, laid out point after point.
#[derive(Clone, Copy, Debug)]
pub struct Array<'a> {
    /// The name ParaView shows.
    pub name: &'a str,
    /// Values per point or cell (1 or 3).
    pub components: usize,
    /// The values.
    pub values: &'a [f64],
}

fn data_array(s: &mut String, a: &Array<'_>) {
    let _ = writeln!(
        s,
        "        <DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"ascii\">",
        a.name, a.components
    );
    for chunk in a.values.chunks(a.components.max(1) * 4) {
        s.push_str("          ");
        for v in chunk {
            let _ = write!(s, "{v:e} ");
        }
        s.push('\n');
    }
    s.push_str("        </DataArray>\n");
}

fn int_array(s: &mut String, name: &str, values: impl Iterator<Item = u64>) {
    let _ = writeln!(
        s,
        "        <DataArray type=\"Int64\" Name=\"{name}\" format=\"ascii\">"
    );
    s.push_str("          ");
    for (k, v) in values.enumerate() {
        let _ = write!(s, "{v} ");
        if k % 16 == 15 {
            s.push_str("\n          ");
        }
    }
    s.push_str("\n        </DataArray>\n");
}

/// An XML PolyData file: `points` (m) as vertices (one `Verts` cell each) when
/// `triangles` is None, else the triangles as `Polys`; `point_data` per point and
/// `cell_data` per cell (vertex or triangle).
pub fn polydata(
    points: &[Vec3],
    triangles: Option<&[[u32; 3]]>,
    point_data: &[Array<'_>],
    cell_data: &[Array<'_>],
) -> String {
    let n = points.len();
    let (nv, np) = match triangles {
        None => (n, 0),
        Some(t) => (0, t.len()),
    };
    let mut s = String::with_capacity(64 * n + 1024);
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <PolyData>\n");
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{nv}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"{np}\">"
    );
    s.push_str("      <PointData>\n");
    for a in point_data {
        data_array(&mut s, a);
    }
    s.push_str("      </PointData>\n      <CellData>\n");
    for a in cell_data {
        data_array(&mut s, a);
    }
    s.push_str("      </CellData>\n      <Points>\n");
    let xyz: Vec<f64> = points.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    data_array(
        &mut s,
        &Array {
            name: "Points",
            components: 3,
            values: &xyz,
        },
    );
    s.push_str("      </Points>\n");
    match triangles {
        None => {
            s.push_str("      <Verts>\n");
            int_array(&mut s, "connectivity", 0..n as u64);
            int_array(&mut s, "offsets", 1..=n as u64);
            s.push_str("      </Verts>\n");
        }
        Some(t) => {
            s.push_str("      <Polys>\n");
            int_array(
                &mut s,
                "connectivity",
                t.iter().flat_map(|c| c.map(u64::from)),
            );
            int_array(&mut s, "offsets", (1..=t.len() as u64).map(|k| 3 * k));
            s.push_str("      </Polys>\n");
        }
    }
    s.push_str("    </Piece>\n  </PolyData>\n</VTKFile>\n");
    s
}

/// A ParaView collection: the files (relative names) of a time series with their times
/// (s).
pub fn pvd(entries: &[(f64, String)]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (t, f) in entries {
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{f}\"/>"
        );
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    s
}

/// Legacy ASCII structured points: a grid of `dims` points from `origin` with `spacing`
/// (m), x fastest; `scalars` and `vectors` per point.
pub fn structured_points(
    title: &str,
    dims: [usize; 3],
    origin: Vec3,
    spacing: Vec3,
    scalars: &[(&str, &[f64])],
    vectors: &[(&str, &[Vec3])],
) -> String {
    let n: usize = dims.iter().product();
    let mut s = format!(
        "# vtk DataFile Version 3.0\n{title}\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS {} {} {}\nORIGIN {:e} {:e} {:e}\nSPACING {:e} {:e} {:e}\nPOINT_DATA {n}\n",
        dims[0], dims[1], dims[2], origin.x, origin.y, origin.z, spacing.x, spacing.y, spacing.z
    );
    for (name, v) in scalars {
        let _ = writeln!(s, "SCALARS {name} double 1\nLOOKUP_TABLE default");
        for x in v.iter() {
            let _ = writeln!(s, "{x:e}");
        }
    }
    for (name, v) in vectors {
        let _ = writeln!(s, "VECTORS {name} double");
        for x in v.iter() {
            let _ = writeln!(s, "{:e} {:e} {:e}", x.x, x.y, x.z);
        }
    }
    s
}
