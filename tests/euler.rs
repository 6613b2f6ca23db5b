//! The `euler_hll` gas field: solved once, cached by its inputs, loaded after; a run that
//! does not converge is a clear error. (The solver's physics is tested in
//! `plugins/src/gas/euler`: Sod against the exact Riemann solution; pitot pressure and
//! Billig's standoff at M = 3, 6 and 10.)

mod common;
use common::{SPHERE_BOX_AND_PARTICLES, SPHERE_OBSTACLE, dusty_out, scratch, write_case};

fn case(cells: u32, iterations: u32) -> String {
    format!(
        r#"
[run]
dt = "0.1 us"
steps = 5

{SPHERE_BOX_AND_PARTICLES}
[gas]
type = "euler_hll"
altitude = "10 km"
mach = 6.0
radius = "3 cm"
cells = [{cells}, {cells}]
max_iterations = {iterations}

[collisions]
type = "none"
factor = 10000

{SPHERE_OBSTACLE}"#
    )
}

fn caches(dir: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir.join(".dusty_cache"))
        .map(|it| {
            it.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// The cached fields beside a case in `dir`, in file-name order: each the values of its
/// CSV, row by row (x, r, u, v, rho, p, T per cell, x fastest).
fn cached_fields(dir: &std::path::Path) -> Vec<Vec<f64>> {
    caches(dir)
        .iter()
        .filter(|f| f.ends_with(".csv"))
        .map(|f| {
            std::fs::read_to_string(dir.join(".dusty_cache").join(f))
                .unwrap()
                .lines()
                .skip(1)
                .flat_map(|l| {
                    l.split(',')
                        .map(|t| t.parse::<f64>().unwrap())
                        .collect::<Vec<_>>()
                })
                .collect()
        })
        .collect()
}

#[test]
fn the_field_is_solved_once_cached_by_its_inputs_and_loaded_after() {
    let dir = scratch("euler_cache");
    let _ = std::fs::remove_dir_all(dir.join(".dusty_cache"));
    let path = write_case(&dir, "case.toml", &case(40, 20_000));
    let p = path.to_str().unwrap();
    // `dusty check` never solves
    assert!(dusty_out(&["check", p]).status.success());
    assert!(caches(&dir).is_empty());
    let out = dir.join("out");
    let first = dusty_out(&["run", p, "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&first.stderr);
    assert!(first.status.success(), "{err}");
    assert!(err.contains("euler_hll: converged in"), "{err}");
    let files = caches(&dir);
    assert_eq!(files.len(), 2, "{files:?}"); // the CSV and its VTK twin
    assert!(files[0].ends_with(".csv") && files[1].ends_with(".vtk"));
    // the second run loads it: no solving
    let second = dusty_out(&["run", p, "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(
        second.status.success() && !err.contains("converged"),
        "{err}"
    );
    assert_eq!(caches(&dir), files);
    // the cached field is the grid field: free stream upstream, the shock layer at the nose
    let mut sim = common::simulation(&path, &out);
    let gas = sim.scene.gas.as_ref().unwrap();
    let mut st = [dusty::plugin::GasState::default(); 2];
    gas.sample(
        &[
            dusty::Vec3::new(-0.045, 0.0, 0.0),
            dusty::Vec3::new(-0.0305, 0.0, 0.0),
        ],
        &mut st,
    );
    assert!((st[0].density / 0.41351 - 1.0).abs() < 2e-3, "{:?}", st[0]);
    assert!(
        st[1].density > 4.0 * 0.41351 && st[1].velocity.x < 400.0,
        "{:?}",
        st[1]
    );
    sim.step().unwrap();
    // other inputs, another cache
    let path2 = write_case(&dir, "case2.toml", &case(32, 20_000));
    let third = dusty_out(&[
        "run",
        path2.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--force",
    ]);
    assert!(third.status.success());
    assert_eq!(caches(&dir).len(), 4);
}

#[test]
fn a_flow_that_does_not_converge_is_an_error_with_the_remedy() {
    let dir = scratch("euler_no_convergence");
    let _ = std::fs::remove_dir_all(dir.join(".dusty_cache"));
    let path = write_case(&dir, "case.toml", &case(40, 30));
    let out = dusty_out(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("did not converge") && err.contains("raise max_iterations"),
        "{err}"
    );
    assert!(err.contains("gas.max_iterations"), "{err}");
    assert!(caches(&dir).is_empty());
}

/// The flow is solved last, once every other table of the case is built: an error in
/// `[collisions]` (built after `[gas]`) is reported before the solve, which would itself
/// have failed here (30 iterations do not converge), and no cache is written.
#[test]
fn an_input_error_after_the_gas_table_is_reported_before_the_flow_is_solved() {
    let dir = scratch("euler_error_before_solve");
    let _ = std::fs::remove_dir_all(dir.join(".dusty_cache"));
    let text = case(40, 30).replace("factor = 10000", "factor = -1");
    let path = write_case(&dir, "case.toml", &text);
    let out = dusty_out(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("collisions.factor"), "{err}");
    assert!(!err.contains("did not converge"), "{err}");
    assert!(caches(&dir).is_empty());
}

/// The conical flow of Taylor and Maccoll (Anderson, *Modern Compressible Flow*, 3rd ed.,
/// section 10.4) about a cone of half-angle `cone` (rad) at Mach `m`, gamma = 1.4: the
/// shock angle beta (found by bisection so that the integrated flow meets the surface at
/// `cone`), and the pressure over the free-stream pressure at polar angles between the
/// cone and the shock, as (theta, p / p_inf) from the shock inwards.
fn taylor_maccoll(m: f64, cone: f64) -> (f64, Vec<(f64, f64)>) {
    let g = 1.4f64;
    // behind the oblique shock of angle b: deflection, Mach, normal Mach ahead
    let shock = |b: f64| {
        let mn1 = m * b.sin();
        let d = (2.0 / b.tan() * (mn1 * mn1 - 1.0) / (m * m * (g + (2.0 * b).cos()) + 2.0)).atan();
        let mn2 = ((1.0 + 0.5 * (g - 1.0) * mn1 * mn1) / (g * mn1 * mn1 - 0.5 * (g - 1.0))).sqrt();
        (d, mn2 / (b - d).sin(), mn1)
    };
    // V_r'' of the Taylor-Maccoll equation, velocities over the limiting speed
    let rhs = |th: f64, vr: f64, vt: f64| {
        let a = 0.5 * (g - 1.0) * (1.0 - vr * vr - vt * vt);
        (
            vt,
            (vt * vt * vr - a * (2.0 * vr + vt / th.tan())) / (a - vt * vt),
        )
    };
    // RK4 from the shock inwards until V_theta = 0
    let march = |b: f64| {
        let (d, m2, _) = shock(b);
        let v = (2.0 / ((g - 1.0) * m2 * m2) + 1.0).powf(-0.5);
        let (mut th, mut vr, mut vt) = (b, v * (b - d).cos(), -v * (b - d).sin());
        let h = -2e-5;
        let mut path = vec![(th, vr, vt)];
        while vt < 0.0 && th > 1e-3 {
            let k1 = rhs(th, vr, vt);
            let k2 = rhs(th + 0.5 * h, vr + 0.5 * h * k1.0, vt + 0.5 * h * k1.1);
            let k3 = rhs(th + 0.5 * h, vr + 0.5 * h * k2.0, vt + 0.5 * h * k2.1);
            let k4 = rhs(th + h, vr + h * k3.0, vt + h * k3.1);
            let nvr = vr + h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            let nvt = vt + h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
            if nvt >= 0.0 {
                return (th + h * vt / (vt - nvt), path);
            }
            (th, vr, vt) = (th + h, nvr, nvt);
            path.push((th, vr, vt));
        }
        (th, path)
    };
    let (mut lo, mut hi) = (cone + 1e-3, 1.2);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if march(mid).0 > cone {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let beta = 0.5 * (lo + hi);
    let (_, path) = march(beta);
    let mn1 = shock(beta).2;
    let e = g / (g - 1.0);
    let p01 = (1.0 + 0.5 * (g - 1.0) * m * m).powf(e);
    let p02 = p01
        * ((g + 1.0) * mn1 * mn1 / ((g - 1.0) * mn1 * mn1 + 2.0)).powf(e)
        * ((g + 1.0) / (2.0 * g * mn1 * mn1 - (g - 1.0))).powf(1.0 / (g - 1.0));
    let p = path
        .iter()
        .map(|&(th, vr, vt)| {
            let v2 = vr * vr + vt * vt;
            let m2 = 2.0 / (g - 1.0) * v2 / (1.0 - v2);
            (th, p02 * (1.0 + 0.5 * (g - 1.0) * m2).powf(-e))
        })
        .collect();
    (beta, p)
}

/// The body from `[obstacle]`: a parry cone of half-angle 20 degrees turned apex
/// upstream, at Mach 6. Away from its tip the Euler field is the Taylor-Maccoll conical
/// flow: the attached shock at beta = 24.07 degrees and the pressure between shock and
/// cone (6.82 p_inf behind the shock, 7.45 p_inf on the cone) at each cell's polar
/// angle. Checked over the downstream 40 % of the grid, where the layer is 12 to 15 cells
/// thick (measured: 727 cells within 1.8 %, the shock within 0.2 degrees).
#[test]
fn a_cone_from_the_obstacle_plugins_carries_the_taylor_maccoll_conical_flow() {
    let cone = 20f64.to_radians();
    let (beta, tm) = taylor_maccoll(6.0, cone);
    assert!(
        (beta.to_degrees() - 24.07).abs() < 0.02,
        "{}",
        beta.to_degrees()
    );
    let half_height = 0.015 / (2.0 * cone.tan());
    let dir = scratch("euler_cone");
    let case = format!(
        r#"
[run]
dt = "0.1 us"
steps = 1

[domain]
type = "box"
min = ["-2.5 cm", "-2.5 cm", "-2.5 cm"]
max = ["2.5 cm", "2.5 cm", "2.5 cm"]
faces = {{ x_min = "inflow", x_max = "outflow", y = "outflow", z = "outflow" }}

[particles]
material = {{ density = "3987 kg/m3", heat_capacity = "753 J/(kg K)" }}
diameter = "10 um"
inflow = {{ volume_fraction = 1e-6 }}

[gas]
type = "euler_hll"
altitude = "10 km"
mach = 6.0
x = ["-2.2 cm", "1.6 cm"]
r_max = "2 cm"
cells = [192, 100]

[collisions]
type = "none"
factor = 10000

[obstacle]
type = "cone"
radius = "1.5 cm"
half_height = {half_height}
rotation = [0, 0, "90 deg"]
wall = {{ type = "restitution", normal = 0.5, tangential = 1.0 }}
"#
    );
    let path = write_case(&dir, "cone.toml", &case);
    let run = dusty_out(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    // (x, r, p) per cell, x fastest
    let cells: Vec<[f64; 3]> = cached_fields(&dir)[0]
        .chunks(7)
        .map(|v| [v[0], v[1], v[5]])
        .collect();
    let (nx, nr) = (192, 100);
    assert_eq!(cells.len(), nx * nr);
    let p_inf = 26_499.9;
    let apex = -half_height;
    let tm_p = |th: f64| {
        let k = tm.iter().position(|q| q.0 <= th).unwrap_or(tm.len() - 1);
        tm[k].1
    };
    let (mut worst_p, mut worst_beta) = (0.0f64, 0.0f64);
    let mut checked = 0;
    for i in (nx * 6 / 10)..nx {
        let x = cells[i][0] - apex;
        // pressures in the layer, from the first cell off the cone to 2 cells below the
        // shock (the captured shock spreads over about 3 cells)
        let col: Vec<[f64; 3]> = (0..nr).map(|j| cells[i + nx * j]).collect();
        let first = col.iter().position(|c| c[1] > x * cone.tan()).unwrap();
        let shock = col
            .iter()
            .rposition(|c| c[2] > 0.5 * (p_inf + 6.82 * p_inf))
            .unwrap();
        // the shock's radius: where the pressure crosses the middle of its jump
        let (a, b) = (col[shock], col[shock + 1]);
        let mid = 0.5 * (p_inf + 6.82 * p_inf);
        let r_shock = a[1] + (b[1] - a[1]) * (a[2] - mid) / (a[2] - b[2]);
        worst_beta = worst_beta.max((r_shock.atan2(x) - beta).to_degrees().abs());
        for c in &col[first..shock - 2] {
            let th = c[1].atan2(x);
            let rel = c[2] / p_inf / tm_p(th) - 1.0;
            worst_p = worst_p.max(rel.abs());
            checked += 1;
        }
    }
    println!(
        "cone: {checked} cells, pressure within {:.2} % of Taylor-Maccoll, shock angle within {worst_beta:.3} deg",
        100.0 * worst_p
    );
    assert!(checked > 500, "{checked}");
    assert!(worst_p < 0.03, "{worst_p}");
    assert!(worst_beta < 0.5, "{worst_beta}");
}

/// A body that is not one of revolution about the x axis through `center` is refused,
/// with the point where it differs.
#[test]
fn an_obstacle_that_is_not_a_body_of_revolution_about_x_is_refused() {
    let dir = scratch("euler_not_revolved");
    let text = case(40, 100).replace(
        "radius = \"3 cm\"\ncells",
        "center = [0, \"5 mm\", 0]\ncells",
    );
    let path = write_case(&dir, "case.toml", &text);
    let out = dusty_out(&["check", path.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("gas.center") && err.contains("not a body of revolution about the x axis"),
        "{err}"
    );
}

/// The sphere of `[obstacle]` (parry-free `sphere` plugin) and the sphere of `radius`
/// give the same field: the body reaches the solver the same way whichever names it.
#[test]
fn the_obstacle_sphere_gives_the_field_of_a_sphere_of_radius() {
    let dir = scratch("euler_obstacle_sphere");
    let own = write_case(&dir, "own.toml", &case(40, 20_000));
    let from_obstacle = write_case(
        &dir,
        "obstacle.toml",
        &case(40, 20_000).replace("radius = \"3 cm\"\ncells", "cells"),
    );
    for p in [&own, &from_obstacle] {
        let out = dusty_out(&[
            "run",
            p.to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
            "--force",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let fields = cached_fields(&dir);
    assert_eq!(fields.len(), 2);
    // each of x, r, u, v, rho, p, T against the largest value in its column
    let scale: Vec<f64> = (0..7)
        .map(|k| {
            fields[0]
                .iter()
                .skip(k)
                .step_by(7)
                .fold(0.0, |m, v| v.abs().max(m))
        })
        .collect();
    let worst = fields[0]
        .iter()
        .zip(&fields[1])
        .enumerate()
        .map(|(k, (a, b))| (a - b).abs() / scale[k % 7])
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "{worst}");
}

/// Regression: a flat-faced cylinder holds its bow shock about 0.55 R off its face, past
/// the default grid's upstream end (2.5 sphere standoffs, 0.39 R); the solution then
/// "converged" with the shock standing on the inflow boundary, a field with no right to
/// be used. That is now an error naming `gas.x`, and nothing is cached; with the grid
/// started further upstream the same body solves, its upstream column the free stream.
#[test]
fn a_bow_shock_that_reaches_the_inflow_boundary_is_an_error_naming_x() {
    let dir = scratch("euler_flat_face");
    let cylinder = |x: &str| {
        case(40, 20_000)
            .replace("radius = \"3 cm\"\ncells = [40, 40]", &format!("cells = [80, 60]\n{x}"))
            .replace(
                "type = \"sphere\"\nradius = \"3 cm\"",
                "type = \"cylinder\"\nradius = \"1.5 cm\"\nhalf_height = \"2 cm\"\nrotation = [0, 0, \"90 deg\"]",
            )
    };
    let run = |name: &str, text: &str| {
        let path = write_case(&dir, name, text);
        dusty_out(&[
            "run",
            path.to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
        ])
    };
    let short = run("short.toml", &cylinder(""));
    let err = String::from_utf8_lossy(&short.stderr);
    assert_eq!(short.status.code(), Some(2), "{err}");
    assert!(
        err.contains("the bow shock reaches the grid's upstream end") && err.contains("gas.x"),
        "{err}"
    );
    assert!(caches(&dir).is_empty());
    let long = run(
        "long.toml",
        &cylinder("x = [\"-4 cm\", \"-0.5 cm\"]\nr_max = \"3 cm\""),
    );
    assert!(
        long.status.success(),
        "{}",
        String::from_utf8_lossy(&long.stderr)
    );
    let field = &cached_fields(&dir)[0];
    let rho_inf = 0.41351;
    for row in field.chunks(7 * 80) {
        assert!((row[4] / rho_inf - 1.0).abs() < 1e-2, "{:?}", &row[..7]);
    }
}
