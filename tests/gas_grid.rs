//! The tabulated gas field `grid`: exact for fields linear in each coordinate, second
//! order for smooth ones, CSV and VTK alike, axisymmetric fields turned about the axis,
//! and a sphere run on a grid exported from `shock_layer` that matches the analytic one.

mod common;
use common::{SPHERE_BOX_AND_PARTICLES, SPHERE_OBSTACLE, scratch, write_case};
use dusty::Vec3;
use dusty::build::{BuildCtx, SceneInfo};
use dusty::plugin::{GasField, GasFieldConfig, GasState};
use dusty::registry::Plugin;
use rand::{RngExt, SeedableRng};
use std::fmt::Write;
use std::path::Path;

fn field(table: &str, dir: &Path) -> Result<Box<dyn GasField>, String> {
    dusty::init();
    let v: toml::Value = toml::from_str::<toml::Table>(table).unwrap().into();
    let cfg = Plugin::<dyn GasFieldConfig>::from_value(v).map_err(|e| e.to_string())?;
    let info = SceneInfo {
        has_gas: true,
        ..SceneInfo::new(1e-7, 1)
    };
    cfg.build(&BuildCtx::new("gas", dir, &info, false))
        .map(|f| f.expect("a gas"))
        .map_err(|e| e.to_string())
}

fn at(f: &dyn GasField, p: Vec3) -> GasState {
    let mut out = [GasState::default()];
    f.sample(&[p], &mut out);
    out[0]
}

/// T, p, u, v, w of a field linear in each coordinate (and bilinear terms, which
/// trilinear interpolation also reproduces).
fn linear(p: [f64; 3]) -> [f64; 5] {
    let [x, y, z] = p;
    [
        300.0 + 1000.0 * x - 500.0 * y + 200.0 * z + 3e4 * x * y,
        1e4 * (1.0 + 2.0 * x + y - z),
        500.0 + 2000.0 * y,
        -100.0 + 300.0 * z + 1e4 * x * z,
        50.0 * x,
    ]
}

/// A CSV of `f` on the nodes `xs` x `ys` x `zs`, rows in a scrambled order.
fn csv_3d(xs: &[f64], ys: &[f64], zs: &[f64], f: impl Fn([f64; 3]) -> [f64; 5]) -> String {
    let mut rows = Vec::new();
    for &z in zs {
        for &y in ys {
            for &x in xs {
                let [t, p, u, v, w] = f([x, y, z]);
                rows.push(format!("{w:e},{x:e},{p:e},{y:e},{u:e},{z:e},{v:e},{t:e},7"));
            }
        }
    }
    rows.reverse();
    rows.swap(0, 5);
    format!(
        "# generated\nw,x,pressure,y,u,z,v,T,ignored\n{}\n",
        rows.join("\n")
    )
}

#[test]
fn a_linear_field_is_reproduced_exactly_and_clamped_outside() {
    let dir = scratch("grid_linear");
    // uneven spacing along y
    let xs = [-0.1, 0.0, 0.05, 0.1];
    let ys = [-0.05, -0.01, 0.0, 0.03, 0.05];
    let zs = [-0.02, 0.02];
    std::fs::write(dir.join("f.csv"), csv_3d(&xs, &ys, &zs, linear)).unwrap();
    let f = field("type = \"grid\"\nfile = \"f.csv\"", &dir).unwrap();
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(5);
    for _ in 0..200 {
        let p = [
            rng.random_range(-0.1..0.1),
            rng.random_range(-0.05..0.05),
            rng.random_range(-0.02..0.02),
        ];
        let s = at(f.as_ref(), Vec3::from(p));
        let [t, pr, u, v, w] = linear(p);
        let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-12 * scale;
        assert!(
            close(s.temperature, t, 300.0),
            "{p:?}: {} vs {t}",
            s.temperature
        );
        assert!(close(s.pressure, pr, 1e4), "{p:?}");
        assert!(
            close(s.velocity.x, u, 500.0)
                && close(s.velocity.y, v, 500.0)
                && close(s.velocity.z, w, 500.0),
            "{p:?}"
        );
        // no density column: rho = p / (R T); Sutherland's viscosity of T
        assert!(
            (s.density / (pr / (287.05 * t)) - 1.0).abs() < 1e-3,
            "{p:?}"
        );
        assert!((s.sound_speed - (1.4 * 287.05 * t).sqrt()).abs() < 1e-2 * s.sound_speed);
    }
    // outside: the nearest point of the box
    let s = at(f.as_ref(), Vec3::new(-0.5, 0.01, 0.9));
    let [t, ..] = linear([-0.1, 0.01, 0.02]);
    assert!((s.temperature - t).abs() < 1e-9, "{} vs {t}", s.temperature);
    // the free stream is the upstream corner's state
    let [t, ..] = linear([-0.1, -0.05, -0.02]);
    assert!((f.free_stream().temperature - t).abs() < 1e-9);
    // vorticity of u = 500 + 2000 y, v = -100 + 300 z + 1e4 x z, w = 50 x at a point:
    // curl = (dw/dy - dv/dz, du/dz - dw/dx, dv/dx - du/dy)
    let p = Vec3::new(0.02, 0.01, 0.005);
    let mut w = [Vec3::zeros()];
    f.vorticity(&[p], &mut w);
    let want = Vec3::new(-(300.0 + 1e4 * p.x), -50.0, 1e4 * p.z - 2000.0);
    assert!(
        (w[0] - want).norm() < 1e-8 * want.norm(),
        "{:?} vs {want:?}",
        w[0]
    );
}

#[test]
fn csv_and_vtk_files_of_one_field_give_the_same_states() {
    let dir = scratch("grid_vtk");
    let (nx, ny, nz) = (5, 4, 3);
    let (o, h) = ([-0.1, -0.05, -0.02], [0.05, 0.03, 0.02]);
    let node = |i: usize, a: usize| o[a] + i as f64 * h[a];
    let xs: Vec<f64> = (0..nx).map(|i| node(i, 0)).collect();
    let ys: Vec<f64> = (0..ny).map(|i| node(i, 1)).collect();
    let zs: Vec<f64> = (0..nz).map(|i| node(i, 2)).collect();
    // a field that is not linear: values at nodes only matter
    let f = |p: [f64; 3]| {
        let [t, pr, u, v, w] = linear(p);
        [
            t + 30.0 * (40.0 * p[0]).sin(),
            pr,
            u * (1.0 + p[1] * p[1]),
            v,
            w,
        ]
    };
    std::fs::write(dir.join("f.csv"), csv_3d(&xs, &ys, &zs, f)).unwrap();
    let mut vtk = format!(
        "# vtk DataFile Version 3.0\nsame field\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS {nx} {ny} {nz}\nORIGIN {} {} {}\nSPACING {} {} {}\nPOINT_DATA {}\n",
        o[0],
        o[1],
        o[2],
        h[0],
        h[1],
        h[2],
        nx * ny * nz
    );
    let mut vals: Vec<[f64; 5]> = Vec::new();
    for &z in &zs {
        for &y in &ys {
            for &x in &xs {
                vals.push(f([x, y, z]));
            }
        }
    }
    for (name, k) in [("temperature", 0), ("pressure", 1)] {
        writeln!(vtk, "SCALARS {name} double 1\nLOOKUP_TABLE default").unwrap();
        for v in &vals {
            writeln!(vtk, "{:e}", v[k]).unwrap();
        }
    }
    writeln!(vtk, "VECTORS velocity double").unwrap();
    for v in &vals {
        writeln!(vtk, "{:e} {:e} {:e}", v[2], v[3], v[4]).unwrap();
    }
    std::fs::write(dir.join("f.vtk"), vtk).unwrap();
    let a = field("type = \"grid\"\nfile = \"f.csv\"", &dir).unwrap();
    let b = field("type = \"grid\"\nfile = \"f.vtk\"", &dir).unwrap();
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(6);
    for _ in 0..100 {
        let p = Vec3::new(
            rng.random_range(-0.12..0.12),
            rng.random_range(-0.06..0.06),
            rng.random_range(-0.03..0.03),
        );
        let (sa, sb) = (at(a.as_ref(), p), at(b.as_ref(), p));
        assert!(
            (sa.temperature - sb.temperature).abs() < 1e-9 * sa.temperature,
            "{p:?}"
        );
        assert!(
            (sa.velocity - sb.velocity).norm() < 1e-9 * sa.velocity.norm(),
            "{p:?}"
        );
        assert!(
            (sa.pressure - sb.pressure).abs() < 1e-9 * sa.pressure,
            "{p:?}"
        );
    }
}

/// T, p, u (axial), v (radial) of a smooth axisymmetric field.
fn smooth(x: f64, r: f64) -> [f64; 4] {
    [
        300.0 + 50.0 * (20.0 * x).sin() * (15.0 * r).cos(),
        1e4 * (1.0 + 0.1 * x),
        100.0 + 30.0 * (10.0 * x + 5.0 * r).cos(),
        20.0 * (30.0 * r).sin(),
    ]
}

fn csv_axi(nx: usize, nr: usize) -> String {
    let mut s = String::from("x,r,T,p,u,v\n");
    for i in 0..nx {
        for j in 0..nr {
            let (x, r) = (
                -0.1 + 0.2 * i as f64 / (nx - 1) as f64,
                0.1 * j as f64 / (nr - 1) as f64,
            );
            let [t, p, u, v] = smooth(x, r);
            writeln!(s, "{x:e},{r:e},{t:e},{p:e},{u:e},{v:e}").unwrap();
        }
    }
    s
}

#[test]
fn an_axisymmetric_field_converges_at_second_order_and_turns_about_the_axis() {
    let dir = scratch("grid_axi");
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(7);
    let points: Vec<Vec3> = (0..400)
        .map(|_| {
            let (x, r, phi) = (
                rng.random_range(-0.1..0.1),
                rng.random_range(0.0..0.1),
                rng.random_range(0.0..std::f64::consts::TAU),
            );
            Vec3::new(x, r * phi.cos(), r * phi.sin()) + Vec3::new(0.01, -0.02, 0.03)
        })
        .collect();
    let mut errors = Vec::new();
    for (k, n) in [20usize, 40, 80].iter().enumerate() {
        let name = format!("f{k}.csv");
        std::fs::write(dir.join(&name), csv_axi(n + 1, n / 2 + 1)).unwrap();
        let f = field(
            &format!("type = \"grid\"\nfile = \"{name}\"\ngeometry = \"axisymmetric\"\ncenter = [0.01, -0.02, 0.03]"),
            &dir,
        )
        .unwrap();
        let mut worst: f64 = 0.0;
        for p in &points {
            let q = p - Vec3::new(0.01, -0.02, 0.03);
            let r = (q.y * q.y + q.z * q.z).sqrt();
            let [t, _, u, v] = smooth(q.x, r);
            let s = at(f.as_ref(), *p);
            let want = Vec3::new(u, v * q.y / r, v * q.z / r);
            worst = worst
                .max((s.temperature - t).abs() / 50.0)
                .max((s.velocity - want).norm() / 30.0);
        }
        errors.push(worst);
    }
    println!("max errors on 20, 40, 80 cells: {errors:?}");
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(order > 1.8 && order < 2.3, "order {order} from {errors:?}");
    }
    // the free stream: the (x_min, r_max) corner
    let f = field(
        "type = \"grid\"\nfile = \"f0.csv\"\ngeometry = \"axisymmetric\"",
        &dir,
    )
    .unwrap();
    let [t, ..] = smooth(-0.1, 0.1);
    assert!((f.free_stream().temperature - t).abs() < 1e-9);
}

#[test]
fn bad_grid_files_are_errors_naming_the_case_key_the_file_and_the_line() {
    let dir = scratch("grid_bad");
    let cases = [
        (
            "a.csv",
            "x,r,T,u,v\n0,0,300,1,0\n",
            "give `density` or `pressure`",
        ),
        (
            "b.csv",
            "x,r,T,u,v,p\n0,0,300,1,0,1e5\n1,0,300,1,zero,1e5\n",
            "line 3: column `v`: `zero` is not a number",
        ),
        ("c.csv", "x,r,T,u,v,p\n0,-1,300,1,0,1e5\n", "r = -1 < 0"),
        (
            "d.vtk",
            "# vtk DataFile Version 3.0\nt\nBINARY\n",
            "line 3: `BINARY`: only ASCII",
        ),
        ("e.dat", "", "unknown field format `.dat`"),
        ("missing.csv", "", "cannot read"),
    ];
    for (name, text, want) in cases {
        if name != "missing.csv" {
            std::fs::write(dir.join(name), text).unwrap();
        }
        let e = field(
            &format!("type = \"grid\"\nfile = \"{name}\"\ngeometry = \"axisymmetric\""),
            &dir,
        )
        .unwrap_err();
        assert!(e.contains(want), "{name}: {e}");
        assert!(e.contains("gas.file") && e.contains(name), "{name}: {e}");
    }
    let e = field("type = \"grid\"\nfile = \"a.csv\"\ngeometry = \"2d\"", &dir).unwrap_err();
    assert!(e.contains("`3d`") && e.contains("`axisymmetric`"), "{e}");
}

/// The sphere scene's shock layer tabulated on an x-r grid (0.25 mm cells) and read back:
/// a collisionless run of 10 um particles with the same seed gives the same mean normal
/// impact speed at the stagnation point as the analytic field, to 1 %.
#[test]
fn a_sphere_run_on_a_tabulated_shock_layer_matches_the_analytic_one() {
    let dir = scratch("grid_sphere");
    let shock = "type = \"shock_layer\"\naltitude = \"10 km\"\nmach = 6.0\nradius = \"3 cm\"";
    let analytic = field(shock, &dir).unwrap();
    let (nx, nr) = (241, 161);
    let mut csv = String::from("x,r,T,p,rho,u,v\n");
    for i in 0..nx {
        for j in 0..nr {
            let (x, r) = (
                -0.04 + 0.06 * i as f64 / (nx - 1) as f64,
                0.04 * j as f64 / (nr - 1) as f64,
            );
            let s = at(analytic.as_ref(), Vec3::new(x, r, 0.0));
            writeln!(
                csv,
                "{x:e},{r:e},{:e},{:e},{:e},{:e},{:e}",
                s.temperature, s.pressure, s.density, s.velocity.x, s.velocity.y
            )
            .unwrap();
        }
    }
    std::fs::write(dir.join("shock.csv"), csv).unwrap();
    let band = |gas: &str, name: &str| {
        let text = format!(
            r#"
[run]
dt = "0.1 us"
steps = 300
seed = 11
{SPHERE_BOX_AND_PARTICLES}[gas]
{gas}
[forces]
drag = {{ type = "henderson" }}
[collisions]
type = "none"
factor = 2000
{SPHERE_OBSTACLE}[output]
every = 300
[[diagnostics]]
type = "surface"
start = "12 us"
bands = 18
"#
        );
        let path = write_case(&dir, name, &text);
        let out = dir.join(name.replace(".toml", ""));
        common::run_case(&path, &out);
        let text = std::fs::read_to_string(out.join("surface.csv")).unwrap();
        let first: Vec<f64> = text
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .map(|x| x.parse().unwrap())
            .collect();
        (first[5], first[3])
    };
    let (a, na) = band(shock, "analytic.toml");
    let (g, ng) = band(
        "type = \"grid\"\nfile = \"shock.csv\"\ngeometry = \"axisymmetric\"",
        "grid.toml",
    );
    println!(
        "stagnation band normal speed / V_inf: analytic {a:.4} ({na} impacts), grid {g:.4} ({ng})"
    );
    assert!(na > 20.0 && ng > 20.0);
    assert!((g / a - 1.0).abs() < 0.01, "{g} vs {a}");
}
