//! ParaView output read back with an independent VTK reader (vtkio): particle snapshots
//! and their .pvd series, the obstacle surface with the surface statistics as cell data,
//! the gas field and the particle concentration on their grids.

mod common;
use common::{
    SPHERE_BOX_AND_PARTICLES, SPHERE_OBSTACLE, SPHERE_SHOCK_LAYER, scratch, summary, write_case,
};
use std::collections::HashMap;
use std::path::Path;
use vtkio::Vtk;
use vtkio::model::{Attribute, DataSet, Extent, Piece, VertexNumbers};

type Arrays = HashMap<String, Vec<f64>>;

fn arrays(list: &[Attribute]) -> Arrays {
    list.iter()
        .filter_map(|a| match a {
            Attribute::DataArray(d) => Some((d.name.clone(), d.data.clone().cast_into::<f64>()?)),
            _ => None,
        })
        .collect()
}

/// Points, triangles (connectivity) and point and cell arrays of a .vtp file.
fn read_poly(path: &Path) -> (Vec<f64>, Option<Vec<u64>>, Arrays, Arrays) {
    let vtk = Vtk::import(path).unwrap_or_else(|e| panic!("{}: {e:?}", path.display()));
    let DataSet::PolyData { pieces, .. } = vtk.data else {
        panic!("{}: not PolyData", path.display())
    };
    let Piece::Inline(p) = &pieces[0] else {
        panic!("not inline")
    };
    let polys = p.polys.as_ref().map(|v| match v {
        VertexNumbers::XML { connectivity, .. } => connectivity.clone(),
        VertexNumbers::Legacy { vertices, .. } => vertices.iter().map(|&x| x as u64).collect(),
    });
    (
        p.points.clone().cast_into::<f64>().unwrap(),
        polys,
        arrays(&p.data.point),
        arrays(&p.data.cell),
    )
}

/// Dimensions, origin, spacing and point arrays of a legacy structured-points file.
fn read_image(path: &Path) -> ([u32; 3], [f32; 3], [f32; 3], Arrays) {
    let vtk = Vtk::import(path).unwrap_or_else(|e| panic!("{}: {e:?}", path.display()));
    let DataSet::ImageData {
        extent,
        origin,
        spacing,
        pieces,
        ..
    } = vtk.data
    else {
        panic!("{}: not structured points", path.display())
    };
    let dims = match extent {
        Extent::Dims(d) => d,
        Extent::Ranges(r) => r.map(|x| (x.end() - x.start() + 1) as u32),
    };
    let Piece::Inline(p) = &pieces[0] else {
        panic!("not inline")
    };
    (dims, origin, spacing, arrays(&p.data.point))
}

#[test]
fn particle_snapshots_form_a_series_with_each_particles_collisions() {
    let text = r#"
[run]
dt = "0.1 us"
steps = 20
seed = 3

[domain]
type = "periodic_box"
size = ["0.6 mm", "0.6 mm", "0.6 mm"]

[particles]
material = { density = "3987 kg/m3", heat_capacity = "753 J/(kg K)" }
diameter = "10 um"
fill = { volume_fraction = 5e-3, speed = "100 m/s" }

[collisions]
type = "dsmc_ntc"
sampler = { type = "bird" }
cell_size = "0.1 mm"
model = { type = "hard_sphere", restitution = 1.0 }

[[diagnostics]]
type = "vtk"
every = 5
"#;
    let dir = scratch("vtk_particles");
    let path = write_case(&dir, "case.toml", text);
    let out = dir.join("out");
    common::run_case(&path, &out);
    let s = summary(&out);
    let n = s["particles"].as_u64().unwrap() as usize;
    // the series: steps 0, 5, ..., 20 at their times
    let pvd = std::fs::read_to_string(out.join("particles.pvd")).unwrap();
    let files: Vec<(f64, String)> = pvd
        .lines()
        .filter(|l| l.contains("<DataSet"))
        .map(|l| {
            let attr = |k: &str| {
                l.split(&format!("{k}=\""))
                    .nth(1)
                    .unwrap()
                    .split('"')
                    .next()
                    .unwrap()
                    .to_string()
            };
            (attr("timestep").parse().unwrap(), attr("file"))
        })
        .collect();
    assert_eq!(files.len(), 5, "{pvd}");
    for (k, (t, f)) in files.iter().enumerate() {
        assert_eq!(f, &format!("particles_{:06}.vtp", 5 * k));
        assert!((t - 5e-7 * k as f64).abs() < 1e-15, "{t}");
    }
    let (first, ..) = read_poly(&out.join(&files[0].1));
    assert_eq!(first.len(), 3 * n);
    let (pts, polys, point, _) = read_poly(&out.join(&files[4].1));
    assert_eq!(pts.len(), 3 * n);
    assert!(polys.is_none());
    for k in [
        "velocity",
        "weight",
        "collisions",
        "diameter",
        "species",
        "id",
    ] {
        assert!(point.contains_key(k), "{k}");
    }
    // every particle's count: each pair collision counts for both partners
    let total: f64 = point["collisions"].iter().sum();
    assert_eq!(total, 2.0 * s["pair_collisions"].as_f64().unwrap());
    assert!(total > 100.0);
    // the velocities are the final ones: their kinetic energy is the summary's
    let m = 3987.0 * std::f64::consts::PI * 1e-15 / 6.0;
    let v2: f64 = point["velocity"].iter().map(|v| v * v).sum();
    let ke = 0.5 * m * v2 * s["weight"].as_f64().unwrap();
    let want = s["kinetic_energy_final"].as_f64().unwrap();
    assert!((ke / want - 1.0).abs() < 1e-9, "{ke} vs {want}");
    assert!(point["diameter"].iter().all(|&d| (d - 1e-5).abs() < 1e-20));
    // ids are distinct
    let mut ids = point["id"].clone();
    ids.sort_by(f64::total_cmp);
    ids.dedup();
    assert_eq!(ids.len(), n);
}

#[test]
fn the_surface_gas_and_concentration_files_hold_what_the_csvs_hold() {
    let text = format!(
        r#"
[run]
dt = "0.1 us"
steps = 250

{SPHERE_BOX_AND_PARTICLES}
{SPHERE_SHOCK_LAYER}
[collisions]
type = "none"
factor = 2000

{SPHERE_OBSTACLE}
[[diagnostics]]
type = "surface"
bands = 9

[[diagnostics]]
type = "concentration"
geometry = "axisymmetric"
cells = [30, 20]

[[diagnostics]]
type = "vtk"
particles = false
gas = [24, 16, 16]
"#
    );
    let dir = scratch("vtk_sphere");
    let path = write_case(&dir, "case.toml", &text);
    let out = dir.join("out");
    common::run_case(&path, &out);
    assert!(!out.join("particles.pvd").exists());

    // the sphere's triangulation: closed, outward, of area 4 pi R^2
    let (pts, polys, _, cells) = read_poly(&out.join("surface.vtp"));
    let tri = polys.unwrap();
    let p = |k: u64| {
        dusty::Vec3::new(
            pts[3 * k as usize],
            pts[3 * k as usize + 1],
            pts[3 * k as usize + 2],
        )
    };
    let mut area = 0.0;
    for t in tri.chunks(3) {
        let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
        let n = (b - a).cross(&(c - a));
        assert!(n.dot(&((a + b + c) / 3.0)) > 0.0, "inward triangle {t:?}");
        area += 0.5 * n.norm();
    }
    let r = 0.03f64;
    let exact = 4.0 * std::f64::consts::PI * r * r;
    assert!((area / exact - 1.0).abs() < 2e-3, "{area} vs {exact}");
    // each triangle carries its band's values from surface.csv
    let csv = std::fs::read_to_string(out.join("surface.csv")).unwrap();
    let bands: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let ntri = tri.len() / 3;
    assert_eq!(cells["intensity"].len(), ntri);
    let mut hit_bands = 0;
    for (k, t) in tri.chunks(3).enumerate() {
        let c = (p(t[0]) + p(t[1]) + p(t[2])) / 3.0;
        let theta = (-c.x / c.norm()).acos().to_degrees();
        if theta > 90.0 {
            // past the default max_angle of 90 deg: no band
            assert!(cells["intensity"][k].is_nan() && cells["band_theta_deg"][k].is_nan());
            continue;
        }
        let b = ((theta / 10.0) as usize).min(8);
        assert!((cells["band_theta_deg"][k] - (10.0 * b as f64 + 5.0)).abs() < 1e-9);
        assert_eq!(
            cells["intensity"][k], bands[b][4],
            "triangle {k} at {theta} deg"
        );
        assert_eq!(cells["energy_flux"][k], bands[b][6]);
        hit_bands += usize::from(bands[b][3] > 0.0);
    }
    assert!(
        hit_bands > ntri / 4,
        "particles reached the body: {hit_bands} of {ntri}"
    );

    // the gas field: free stream upstream, the shock layer's compression at the nose
    let (dims, origin, spacing, g) = read_image(&out.join("gas.vtk"));
    assert_eq!(dims, [24, 16, 16]);
    assert!((origin[0] as f64 + 0.04 - 0.5 * 0.06 / 24.0).abs() < 1e-6);
    assert!((spacing[0] as f64 - 0.0025).abs() < 1e-7);
    let rho_inf = 0.41351; // 10 km, ISA (docs/theory.md)
    assert!(
        (g["density"][0] / rho_inf - 1.0).abs() < 2e-3,
        "{}",
        g["density"][0]
    );
    assert!((g["mach"][0] - 6.0).abs() < 1e-6);
    assert_eq!(g["velocity"].len(), 3 * 24 * 16 * 16);
    let max_rho = g["density"].iter().copied().fold(0.0, f64::max);
    assert!(max_rho > 4.0 * rho_inf, "{max_rho}");

    // the concentration rings, as the (x, r) plane
    let (dims, _, _, c) = read_image(&out.join("concentration.vtk"));
    assert_eq!(dims, [30, 20, 1]);
    let csv = std::fs::read_to_string(out.join("concentration.csv")).unwrap();
    let n_csv: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(3).unwrap().parse().unwrap())
        .collect();
    assert_eq!(c["number_density"].len(), n_csv.len());
    for (a, b) in c["number_density"].iter().zip(&n_csv) {
        assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "{a} vs {b}");
    }
    assert!(n_csv.iter().any(|&x| x > 0.0));
}
