//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod boxes;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `dusty` binary of this build.
pub fn dusty() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dusty"))
}

/// Runs `dusty` with `args`, from the package root.
pub fn dusty_out(args: &[&str]) -> Output {
    dusty()
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the dusty binary runs")
}

/// A fresh, empty scratch folder for one test.
pub fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A path below the package root.
pub fn root(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// The summary of a run as JSON.
pub fn summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

/// A summary without the entries that may differ between identical runs.
pub fn comparable(mut s: serde_json::Value) -> serde_json::Value {
    let m = s.as_object_mut().unwrap();
    m.remove("wall_time_s");
    m.remove("threads");
    s
}

/// Loads, resolves and builds the case file at `path` with its outputs in `out`, ready
/// to run (`dusty::runner::run_with`).
pub fn prepared(path: &Path, out: &Path) -> dusty::runner::Prepared {
    dusty::init();
    let loaded = dusty::input::load(path).expect("case loads");
    let opts = dusty::runner::RunOptions {
        out: Some(out.to_path_buf()),
        seed: None,
    };
    dusty::runner::prepare(loaded, &opts, false).expect("case builds")
}

/// Loads, resolves and builds a case file, ready to step by hand.
pub fn simulation(path: &Path, out: &Path) -> dusty::sim::Simulation {
    dusty::sim::Simulation::new(prepared(path, out).scene).expect("simulation starts")
}

/// A periodic box of 0.5 mm with about 2400 particles of 10 um colliding (DEM, e = 0.5,
/// the TC model with tc = 1 ns), 100 steps of 0.1 us, with the concentration diagnostic
/// on 4^3 cells beside `energy`: a second or so.
pub const DEM_BOX: &str = r#"
[run]
dt = "0.1 us"
steps = 100
seed = 1

[domain]
type = "periodic_box"
size = ["0.5 mm", "0.5 mm", "0.5 mm"]

[particles]
material = { density = "3987 kg/m3", heat_capacity = "753 J/(kg K)" }
diameter = "10 um"
fill = { volume_fraction = 1e-2, speed = "100 m/s", directions = "isotropic" }

[collisions]
type = "dem_exact"
tc = "1 ns"
model = { type = "hard_sphere", restitution = 0.5 }

[[diagnostics]]
type = "energy"

[[diagnostics]]
type = "concentration"
cells = [4, 4, 4]
"#;

/// Writes a case file into a scratch folder and returns its path.
pub fn write_case(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Property-test settings: `cases` cases drawn from a fixed seed, so that every CI run
/// tests the same cases and a failure is reproduced by running the test again. Set
/// `PROPTEST_RNG_SEED` (a number) to explore other cases.
pub fn prop_config(cases: u32) -> proptest::test_runner::Config {
    use proptest::test_runner::{Config, RngSeed};
    let rng_seed = match std::env::var("PROPTEST_RNG_SEED") {
        Ok(_) => Config::default().rng_seed,
        Err(_) => RngSeed::Fixed(0x5eed_d057),
    };
    Config {
        cases,
        rng_seed,
        ..Config::default()
    }
}

/// Runs the case at `path` in this process, its outputs in `out`, and returns the report;
/// panics with the error if the run fails.
pub fn run_case(path: &Path, out: &Path) -> dusty::runner::RunReport {
    let opts = dusty::runner::RunOptions {
        out: Some(out.to_path_buf()),
        seed: None,
    };
    dusty::run(path, &opts).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The sphere scene's box (inflow at x_min = -4 cm, outflow elsewhere, to x = 2 cm and
/// |y|, |z| = 4 cm) and its particles (Al2O3, 10 um, entering at the free-stream
/// velocity at volume fraction 1e-4), as case-file tables.
pub const SPHERE_BOX_AND_PARTICLES: &str = r#"
[domain]
type = "box"
min = ["-4 cm", "-4 cm", "-4 cm"]
max = ["2 cm", "4 cm", "4 cm"]
faces = { x_min = "inflow", x_max = "outflow", y = "outflow", z = "outflow" }

[particles]
material = { density = "3987 kg/m3", heat_capacity = "753 J/(kg K)" }
diameter = "10 um"
inflow = { volume_fraction = 1e-4 }
"#;

/// The sphere of the scene, R = 3 cm at the origin, walls of normal restitution 0.5.
pub const SPHERE_OBSTACLE: &str = r#"
[obstacle]
type = "sphere"
radius = "3 cm"
wall = { type = "restitution", normal = 0.5, tangential = 1.0 }
"#;

/// The sphere scene's gas, the analytic shock layer of Mach 6 at 10 km about R = 3 cm,
/// and Henderson's drag in it.
pub const SPHERE_SHOCK_LAYER: &str = r#"
[gas]
type = "shock_layer"
altitude = "10 km"
mach = 6.0
radius = "3 cm"

[forces]
drag = { type = "henderson" }
"#;
