//! Triangle meshes from STL (ASCII or binary) and Wavefront OBJ files. Errors name the
//! file and the line (or byte) at fault; no input makes the readers panic.

use dusty_core::Vec3;
use std::collections::HashMap;
use std::path::Path;

/// Vertices (file units) and triangles (indices into them).
pub type Mesh = (Vec<Vec3>, Vec<[u32; 3]>);

/// Reads a mesh, by extension: `.stl` or `.obj` (case-insensitive).
pub fn read_mesh(path: &Path) -> Result<Mesh, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let mesh = match ext.as_str() {
        "stl" => parse_stl(&bytes),
        "obj" => parse_obj(&bytes),
        _ => Err(format!("unknown mesh format `.{ext}`; use .stl or .obj")),
    }
    .map_err(|e| format!("{}: {e}", path.display()))?;
    if mesh.1.is_empty() {
        return Err(format!("{}: the mesh has no triangles", path.display()));
    }
    Ok(mesh)
}

/// Parses STL bytes: binary if the size matches its triangle count, ASCII otherwise.
/// Equal vertices are welded.
pub fn parse_stl(bytes: &[u8]) -> Result<Mesh, String> {
    let mut welder = Welder::default();
    let mut tris = Vec::new();
    let binary = bytes.len() >= 84 && {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        bytes.len() as u64 == 84 + 50 * n
    };
    if binary {
        let n = (bytes.len() - 84) / 50;
        for t in 0..n {
            let base = 84 + 50 * t + 12;
            let mut idx = [0u32; 3];
            for (v, slot) in idx.iter_mut().enumerate() {
                let p: [f64; 3] = std::array::from_fn(|k| {
                    let o = base + 12 * v + 4 * k;
                    f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]) as f64
                });
                if p.iter().any(|x| !x.is_finite()) {
                    return Err(format!("triangle {t}: a vertex is not finite"));
                }
                *slot = welder.index(Vec3::from(p));
            }
            tris.push(idx);
        }
    } else {
        let text =
            std::str::from_utf8(bytes).map_err(|_| "neither binary STL nor text".to_string())?;
        let mut pending = Vec::new();
        for (ln, line) in text.lines().enumerate() {
            let mut w = line.split_whitespace();
            if w.next() == Some("vertex") {
                let p: Result<Vec<f64>, _> = w.map(str::parse::<f64>).collect();
                let p = p.map_err(|e| format!("line {}: {e}", ln + 1))?;
                if p.len() != 3 || p.iter().any(|x| !x.is_finite()) {
                    return Err(format!(
                        "line {}: a vertex needs three finite numbers",
                        ln + 1
                    ));
                }
                pending.push(welder.index(Vec3::new(p[0], p[1], p[2])));
                if pending.len() == 3 {
                    tris.push([pending[0], pending[1], pending[2]]);
                    pending.clear();
                }
            } else if line.trim_start().starts_with("endloop") && !pending.is_empty() {
                return Err(format!(
                    "line {}: a facet needs exactly three vertices",
                    ln + 1
                ));
            }
        }
    }
    Ok((welder.vertices, tris))
}

/// Parses OBJ text: `v x y z` and `f a b c ...` (1-based or negative indices, `a/t/n`
/// forms; polygons are fanned into triangles).
pub fn parse_obj(bytes: &[u8]) -> Result<Mesh, String> {
    let text = std::str::from_utf8(bytes).map_err(|_| "not UTF-8 text".to_string())?;
    let mut verts = Vec::new();
    let mut tris = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let mut w = line.split_whitespace();
        match w.next() {
            Some("v") => {
                let p: Result<Vec<f64>, _> = w.take(3).map(str::parse::<f64>).collect();
                let p = p.map_err(|e| format!("line {}: {e}", ln + 1))?;
                if p.len() != 3 || p.iter().any(|x| !x.is_finite()) {
                    return Err(format!(
                        "line {}: a vertex needs three finite numbers",
                        ln + 1
                    ));
                }
                verts.push(Vec3::new(p[0], p[1], p[2]));
            }
            Some("f") => {
                let mut idx = Vec::new();
                for item in w {
                    let first = item.split('/').next().unwrap_or("");
                    let k: i64 = first
                        .parse()
                        .map_err(|_| format!("line {}: bad index `{item}`", ln + 1))?;
                    let n = verts.len() as i64;
                    let k = if k > 0 { k - 1 } else { n + k };
                    if k < 0 || k >= n {
                        return Err(format!(
                            "line {}: index `{item}` out of range (1..{n})",
                            ln + 1
                        ));
                    }
                    idx.push(k as u32);
                }
                if idx.len() < 3 {
                    return Err(format!(
                        "line {}: a face needs at least three vertices",
                        ln + 1
                    ));
                }
                for k in 1..idx.len() - 1 {
                    tris.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {}
        }
    }
    Ok((verts, tris))
}

/// Merges bit-identical vertices.
#[derive(Default)]
struct Welder {
    vertices: Vec<Vec3>,
    seen: HashMap<[u64; 3], u32>,
}

impl Welder {
    fn index(&mut self, p: Vec3) -> u32 {
        let key = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
        *self.seen.entry(key).or_insert_with(|| {
            self.vertices.push(p);
            (self.vertices.len() - 1) as u32
        })
    }
}

/// Checks that triangles `t` over vertices `v` form closed, consistently oriented
/// surfaces: no triangle repeats a vertex, and every edge is shared by exactly two
/// triangles that run along it in opposite directions (so each directed edge appears
/// once, and its reverse once). The error names the first edge at fault (its ends, in
/// file units) and how many edges fail: holes (an edge of one triangle), edges of three
/// or more triangles, and triangles facing the wrong way.
pub fn check_closed(v: &[Vec3], t: &[[u32; 3]]) -> Result<(), String> {
    let at = |k: u32| {
        let p = v[k as usize];
        format!("({}, {}, {})", p.x, p.y, p.z)
    };
    if let Some(k) = t.iter().position(|&[a, b, c]| a == b || b == c || a == c) {
        let [a, b, c] = t[k];
        return Err(format!(
            "triangle {} repeats a vertex ({} {} {}): a degenerate triangle",
            k + 1,
            at(a),
            at(b),
            at(c)
        ));
    }
    // directed edge -> how many triangles run along it
    let mut directed: HashMap<(u32, u32), u32> = HashMap::with_capacity(3 * t.len());
    for &[a, b, c] in t {
        for e in [(a, b), (b, c), (c, a)] {
            *directed.entry(e).or_insert(0) += 1;
        }
    }
    let (mut open, mut shared, mut flipped) = (0usize, 0usize, 0usize);
    let mut first: Option<(u32, u32, String)> = None;
    let mut keys: Vec<_> = directed.keys().copied().collect();
    keys.sort_unstable();
    for (a, b) in keys {
        let forward = directed[&(a, b)];
        let back = directed.get(&(b, a)).copied().unwrap_or(0);
        let what = if forward > 1 && back == 0 {
            flipped += 1;
            format!(
                "{forward} triangles run along it the same way (neighbours facing opposite ways)"
            )
        } else if forward + back > 2 {
            if back > 0 && a > b {
                continue; // counted from (b, a)
            }
            shared += 1;
            format!(
                "it is shared by {} triangles (not a manifold)",
                forward + back
            )
        } else if back == 0 {
            open += 1;
            "it belongs to one triangle only (a hole in the surface)".to_string()
        } else {
            continue;
        };
        if first.is_none() {
            first = Some((a, b, what));
        }
    }
    match first {
        None => Ok(()),
        Some((a, b, what)) => Err(format!(
            "the mesh is not a closed, consistently oriented surface: the edge from {} to {}: \
             {what}; {open} edges on a hole, {shared} shared by more than two triangles, \
             {flipped} with neighbours facing opposite ways. A closed surface has every edge \
             in exactly two triangles, listed in opposite directions",
            at(a),
            at(b)
        )),
    }
}

/// The signed volume enclosed by triangles (positive for outward-facing ones).
pub fn signed_volume(v: &[Vec3], t: &[[u32; 3]]) -> f64 {
    t.iter()
        .map(|&[a, b, c]| v[a as usize].dot(&v[b as usize].cross(&v[c as usize])) / 6.0)
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    const TETRA_OBJ: &str =
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

    #[test]
    fn obj_tetrahedron_has_its_volume() {
        let (v, t) = parse_obj(TETRA_OBJ.as_bytes()).unwrap();
        assert_eq!((v.len(), t.len()), (4, 4));
        assert!((signed_volume(&v, &t) - 1.0 / 6.0).abs() < 1e-15);
    }

    #[test]
    fn ascii_and_binary_stl_agree() {
        let (v, t) = parse_obj(TETRA_OBJ.as_bytes()).unwrap();
        let mut ascii = String::from("solid t\n");
        let mut bin = vec![0u8; 80];
        bin.extend_from_slice(&(t.len() as u32).to_le_bytes());
        for tri in &t {
            ascii.push_str(" facet normal 0 0 0\n  outer loop\n");
            bin.extend_from_slice(&[0u8; 12]);
            for &k in tri {
                let p = v[k as usize];
                ascii.push_str(&format!("   vertex {} {} {}\n", p.x, p.y, p.z));
                for c in [p.x, p.y, p.z] {
                    bin.extend_from_slice(&(c as f32).to_le_bytes());
                }
            }
            ascii.push_str("  endloop\n endfacet\n");
            bin.extend_from_slice(&[0u8; 2]);
        }
        ascii.push_str("endsolid t\n");
        let a = parse_stl(ascii.as_bytes()).unwrap();
        let b = parse_stl(&bin).unwrap();
        assert_eq!(a.1.len(), 4);
        assert_eq!(a.0.len(), 4, "welded");
        assert!((signed_volume(&a.0, &a.1) - signed_volume(&b.0, &b.1)).abs() < 1e-7);
    }

    #[test]
    fn check_closed_accepts_a_closed_mesh_and_names_the_edge_of_an_open_one() {
        let (v, t) = parse_obj(TETRA_OBJ.as_bytes()).unwrap();
        check_closed(&v, &t).unwrap();
        // one face missing: three edges on a hole
        let e = check_closed(&v, &t[..3]).unwrap_err();
        assert!(
            e.contains("a hole in the surface") && e.contains("3 edges on a hole"),
            "{e}"
        );
        // one face turned round: its three edges run the same way as its neighbours'
        let mut turned = t.clone();
        turned[3].swap(1, 2);
        let e = check_closed(&v, &turned).unwrap_err();
        assert!(
            e.contains("facing opposite ways") && e.contains("3 with neighbours"),
            "{e}"
        );
        // a single triangle, and a degenerate one
        assert!(
            check_closed(&v, &t[..1])
                .unwrap_err()
                .contains("3 edges on a hole")
        );
        let e = check_closed(&v, &[[0, 1, 1]]).unwrap_err();
        assert!(e.contains("degenerate"), "{e}");
        // a fin: a fifth triangle on an edge of the tetrahedron
        let mut fin = v.clone();
        fin.push(Vec3::new(2.0, 2.0, 2.0));
        let mut ft = t.clone();
        ft.extend([[0, 1, 4], [1, 0, 4]]);
        let e = check_closed(&fin, &ft).unwrap_err();
        assert!(e.contains("not a manifold"), "{e}");
    }

    #[test]
    fn bad_meshes_are_errors_not_panics() {
        assert!(parse_obj(b"v 0 0\n").unwrap_err().contains("line 1"));
        assert!(
            parse_obj(b"v 0 0 0\nf 1 2 3\n")
                .unwrap_err()
                .contains("out of range")
        );
        assert!(parse_obj(b"v nan 0 0\n").is_err());
        assert!(parse_stl(b"solid\nvertex 1 2\n").is_err());
        assert!(parse_stl(&[0xff, 0xfe, 0x00]).is_err());
        let mut bin = vec![0u8; 84];
        bin[80] = 5; // claims 5 triangles, has none: not binary, not text
        assert!(parse_stl(&bin).is_ok_and(|m| m.1.is_empty()) || parse_stl(&bin).is_err());
    }
}
