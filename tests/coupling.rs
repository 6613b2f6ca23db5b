//! Two-way coupling (`dusty::coupling`): the iterations of a coupled run on a small Mach 6
//! sphere scene (a coarse Euler grid, DSMC with a large weight, a short run).

mod common;
use common::{run_case, scratch, write_case};
use std::path::Path;

/// The Mach 6 sphere of R = 3 cm at 10 km in `euler_hll` on 48 x 48 cells, Al2O3 particles
/// of 10 um entering at volume fraction `phi` through the upstream face, DSMC with a
/// weight of 2e4 (about 7000 particles at phi = 1e-4), 250 steps of 0.2 us (50 us: the
/// stream crosses the 2.2 cm to the nose in 12 us), the sources gathered from 20 us on.
fn scene(phi: f64, iterations: u32) -> String {
    format!(
        r#"
[run]
dt = "0.2 us"
steps = 250
seed = 3

[domain]
type = "box"
min = ["-5.2 cm", "-4.5 cm", "-4.5 cm"]
max = ["0.5 cm", "4.5 cm", "4.5 cm"]
faces = {{ x_min = "inflow", x_max = "outflow", y = "outflow", z = "outflow" }}

[particles]
material = {{ density = "3987 kg/m3", heat_capacity = "753 J/(kg K)" }}
diameter = "10 um"
inflow = {{ volume_fraction = {phi:e} }}

[gas]
type = "euler_hll"
altitude = "10 km"
mach = 6.0
center = [0, 0, 0]
cells = [48, 48]
levels = 1
residual = 1e-4

[forces]
drag = {{ type = "henderson" }}
heat = {{ type = "ranz_marshall" }}

[collisions]
type = "dsmc_ntc"
factor = 2e4
cell_size = "2 mm"
sampler = {{ type = "bird" }}
model = {{ type = "hard_sphere", restitution = 0.5 }}

[obstacle]
type = "sphere"
radius = "3 cm"
center = [0, 0, 0]
wall = {{ type = "restitution", normal = 0.5, tangential = 1.0 }}

[[diagnostics]]
type = "surface"
start = "20 us"

[coupling]
mode = "two_way"
start = "20 us"
relaxation = 0.5
tolerance = 0.03
iterations = {iterations}

[output]
every = 1000
"#
    )
}

/// The rows of a coupled run's `coupling.csv` (the header checked).
fn rows(dir: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(dir.join("coupling.csv")).unwrap();
    let mut lines = text.lines();
    assert!(lines.next().unwrap().starts_with("iteration,source_change"));
    lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

/// The cached fields beside a case.
fn cached(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir.join(".dusty_cache"))
        .map(|d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".csv"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn with_zero_loading_the_coupled_gas_is_the_one_way_field_bit_for_bit() {
    // a volume fraction whose inflow brings no particle in the run: nothing is exchanged,
    // the sources are zero, and the second iteration runs in the one-way field itself
    let dir = scratch("coupling_zero");
    let path = write_case(&dir, "case.toml", &scene(1e-30, 4));
    let out = dir.join("out");
    run_case(&path, &out);
    let r = rows(&out);
    assert_eq!(r.len(), 2, "{r:?}");
    assert_eq!(r[1][1], 0.0, "the sources' change");
    assert_eq!(
        cached(&dir).len(),
        1,
        "one field solved: {:?}",
        cached(&dir)
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["coupling"]["converged"], true);
    assert_eq!(summary["particles"], 0);
    assert_eq!(summary["coupling"]["iterations"], 2);
    // both runs stand in the same gas: the same axis figures, bit for bit
    assert_eq!(r[0][3].to_bits(), r[1][3].to_bits());
    assert_eq!(r[0][4].to_bits(), r[1][4].to_bits());
}

#[test]
fn a_loaded_stream_pushes_the_shock_layer_and_a_repeated_run_solves_nothing() {
    // at the paper's volume fraction (mass loading 0.96) the particles, faster than the
    // gas behind the bow shock, push it towards the body: the sources' axial momentum is
    // positive in total and the stagnation pressure rises
    let dir = scratch("coupling_loaded");
    let path = write_case(&dir, "case.toml", &scene(1e-4, 3));
    let out = dir.join("out");
    run_case(&path, &out);
    let r = rows(&out);
    assert_eq!(r.len(), 3, "{r:?}");
    for k in 0..3 {
        assert!(out.join(format!("iteration_{k}/surface.csv")).is_file());
    }
    let sources = std::fs::read_to_string(out.join("sources.csv")).unwrap();
    let total: f64 = sources
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            // S_x times the ring's volume (the cell's r and the grid's spacing are
            // uniform, so r weights it)
            v[2] * v[1]
        })
        .sum();
    assert!(
        total > 0.0,
        "the particles' axial momentum to the gas: {total:e}"
    );
    // the window's halves differ by the particles' noise (cell by cell: 7000 particles on
    // 48 x 48 cells, about half the rms of the sources)
    for row in &r {
        assert!(row[9] > 0.01 && row[9] < 1.0, "noise {}", row[9]);
    }
    let (p0, p1) = (r[0][4], r[2][4]);
    assert!(
        p1 > 1.01 * p0,
        "stagnation pressure one-way {p0:e}, two-way {p1:e}"
    );
    // again: every field is in the cache, and the run is the same bits (was not: the
    // first run took the free stream of the solve's parameters, its repetition that of
    // the cached solution's upstream corner, and the particles entered a hair faster)
    let fields = cached(&dir);
    assert_eq!(fields.len(), 3, "{fields:?}");
    let before = std::fs::read(out.join("coupling.csv")).unwrap();
    let first = std::fs::read(out.join("iteration_2/surface.csv")).unwrap();
    let one_way = std::fs::read(out.join("iteration_0/surface.csv")).unwrap();
    run_case(&path, &out);
    assert_eq!(cached(&dir), fields);
    let after = std::fs::read_to_string(out.join("coupling.csv")).unwrap();
    // (the wall times differ: the last column)
    let strip = |t: &str| -> Vec<String> {
        t.lines()
            .map(|l| l.rsplit_once(',').map_or(l, |x| x.0).to_string())
            .collect()
    };
    assert_eq!(strip(&after), strip(&String::from_utf8(before).unwrap()));
    assert_eq!(
        std::fs::read(out.join("iteration_0/surface.csv")).unwrap(),
        one_way
    );
    assert_eq!(
        std::fs::read(out.join("iteration_2/surface.csv")).unwrap(),
        first
    );
}

#[test]
fn discrete_trajectories_couple_with_their_discharges() {
    // the steady method: each trajectory carries its stream tube's discharge, every step
    // of it counts, and the sources are rates without a window
    let text = scene(1e-4, 2).replace(
        "[collisions]\ntype = \"dsmc_ntc\"\nfactor = 2e4\ncell_size = \"2 mm\"\nsampler = { type = \"bird\" }\nmodel = { type = \"hard_sphere\", restitution = 0.5 }",
        "[collisions]\ntype = \"trajectories\"\ngrid = [40, 40]",
    );
    assert!(text.contains("trajectories"));
    let dir = scratch("coupling_dtm");
    let path = write_case(&dir, "case.toml", &text);
    let out = dir.join("out");
    run_case(&path, &out);
    let r = rows(&out);
    assert_eq!(r.len(), 2, "{r:?}");
    // trajectories have no noise
    assert_eq!(r[0][9], 0.0);
    // the same push on the shock layer as the unsteady DSMC run's: positive axial
    // momentum to the gas, a higher stagnation pressure
    assert!(r[0][2] > 0.0, "rms of S_x {}", r[0][2]);
    assert!(
        r[1][4] > 1.01 * r[0][4],
        "stagnation pressure {} then {}",
        r[0][4],
        r[1][4]
    );
}

#[test]
fn every_collision_method_runs_inside_the_coupled_iteration() {
    // the unsteady methods besides DSMC (the tests above): none and the probe DEM, whose
    // sources raise the stagnation pressure; and the exact DEM, full scale (F = 1) at a
    // volume fraction of 2e-8, about 1.8e4 particles, whose loading (2e-4) is too small to
    // move the gas measurably but whose exchange is gathered and solved with. Each gives
    // sources that are not zero, a second field and the coupled outputs
    let dsmc = "[collisions]\ntype = \"dsmc_ntc\"\nfactor = 2e4\ncell_size = \"2 mm\"\nsampler = { type = \"bird\" }\nmodel = { type = \"hard_sphere\", restitution = 0.5 }";
    let model = "model = { type = \"hard_sphere\", restitution = 0.5 }";
    for (name, table, phi, pushes) in [
        ("none", "factor = 2e4".to_string(), 1e-4, true),
        ("dem_probe", format!("factor = 2e4\n{model}"), 1e-4, true),
        ("dem_exact", model.to_string(), 2e-8, false),
    ] {
        let collisions = format!("[collisions]\ntype = \"{name}\"\n{table}");
        let text = scene(phi, 2).replace(dsmc, &collisions);
        assert!(text.contains(&format!("type = \"{name}\"")));
        let dir = scratch(&format!("coupling_{name}"));
        let path = write_case(&dir, "case.toml", &text);
        let out = dir.join("out");
        run_case(&path, &out);
        let r = rows(&out);
        assert_eq!(r.len(), 2, "{name}: {r:?}");
        assert!(
            r[0][2] > 0.0 && r[1][2] > 0.0,
            "{name}: rms of S_x {} {}",
            r[0][2],
            r[1][2]
        );
        if pushes {
            assert!(
                r[1][4] > 1.005 * r[0][4],
                "{name}: stagnation pressure {} then {}",
                r[0][4],
                r[1][4]
            );
        }
        assert_eq!(cached(&dir).len(), 2, "{name}: {:?}", cached(&dir));
        for file in ["gas.csv", "sources.csv", "iteration_1/surface.csv"] {
            assert!(out.join(file).is_file(), "{name}: {file}");
        }
    }
}
