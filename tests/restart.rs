//! Checkpoint and restart: a run stopped after any step and resumed from its checkpoint
//! writes the same files, byte for byte, as the run that was never stopped; SIGINT stops
//! `dusty run` with a checkpoint and the outputs so far, exit code 130; a step that fails
//! writes the outputs of the steps before it.

mod common;
use common::SPHERE_SHOCK_LAYER;
use common::{
    SPHERE_BOX_AND_PARTICLES, SPHERE_OBSTACLE, comparable, dusty, scratch, summary, write_case,
};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// The sphere scene, small: inflow, shock layer, walls, and every diagnostic with state.
fn sphere(collisions: &str) -> String {
    format!(
        r#"
[run]
dt = "0.1 us"
steps = 240
seed = 5

{SPHERE_BOX_AND_PARTICLES}
{SPHERE_SHOCK_LAYER}
[collisions]
{collisions}

{SPHERE_OBSTACLE}
[[diagnostics]]
type = "energy"

[[diagnostics]]
type = "collision_angles"

[[diagnostics]]
type = "surface"
start = "10 us"

[[diagnostics]]
type = "concentration"
geometry = "axisymmetric"
cells = [30, 20]

[[diagnostics]]
type = "vtk"
every = 60

[output]
every = 10
"#
    )
}

/// Every output file but the checkpoint, the summary (compared apart) and case.toml
/// (which differs by the output folder only), sorted by name.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy();
            n != "checkpoint.json" && n != "summary.json" && n != "case.toml"
        })
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

fn same_summary(a: &Path, b: &Path) {
    let strip = |s: serde_json::Value| {
        let mut s = comparable(s);
        let m = s.as_object_mut().unwrap();
        // the restart's own mark; the work counters add up over the segments
        m.remove("resumed_at_step");
        s
    };
    assert_eq!(strip(summary(a)), strip(summary(b)));
}

/// Runs the case file at `path` into `out` under `control`; with `stop = (flag, k)`, the
/// flag is raised once step k is done (as a SIGINT handler would).
fn run_to(
    path: &Path,
    out: &Path,
    control: &dusty::runner::RunControl<'_>,
    stop: Option<(&AtomicBool, u64)>,
) -> Result<dusty::runner::RunReport, dusty::error::Error> {
    let loaded = dusty::input::load(path).unwrap();
    let opts = dusty::runner::RunOptions {
        out: Some(out.to_path_buf()),
        seed: None,
    };
    let prepared = dusty::runner::prepare(loaded, &opts, false).unwrap();
    dusty::runner::run_with(prepared, control, &mut |s, _| {
        if let Some((flag, at)) = stop {
            if s == at {
                flag.store(true, Ordering::SeqCst);
            }
        }
    })
}

fn stop_and_resume(name: &str, collisions: &str, stop_at: u64) {
    dusty::init();
    let dir = scratch(name);
    let path = write_case(&dir, "case.toml", &sphere(collisions));
    let run = |out: &Path, control: &dusty::runner::RunControl<'_>, stop| {
        run_to(&path, out, control, stop)
    };
    // the run never stopped
    let whole = dir.join("whole");
    run(&whole, &Default::default(), None).unwrap();
    // stopped after step `stop_at`: checkpoint and outputs so far, then resumed
    let part = dir.join("part");
    let flag = AtomicBool::new(false);
    let control = dusty::runner::RunControl {
        stop: Some(&flag),
        ..Default::default()
    };
    let err = run(&part, &control, Some((&flag, stop_at))).unwrap_err();
    assert!(
        matches!(err, dusty::error::Error::Interrupted { step, .. } if step == stop_at),
        "{err}"
    );
    assert_eq!(err.exit_code(), 130);
    let s = summary(&part);
    assert_eq!(s["interrupted"], true);
    assert_eq!(s["steps"], stop_at);
    let checkpoint = dusty::checkpoint::read(&part.join("checkpoint.json")).unwrap();
    assert_eq!(checkpoint.step, stop_at);
    // resumed with the case written in the folder, as `dusty run --resume` does
    let loaded = dusty::input::load(&part.join("case.toml")).unwrap();
    let opts = dusty::runner::RunOptions {
        out: Some(part.clone()),
        seed: None,
    };
    let prepared = dusty::runner::prepare(loaded, &opts, false).unwrap();
    let control = dusty::runner::RunControl {
        resume: Some(checkpoint),
        ..Default::default()
    };
    dusty::runner::run_with(prepared, &control, &mut |_, _| {}).unwrap();
    let (a, b) = (files(&whole), files(&part));
    assert_eq!(
        a.iter().map(|f| &f.0).collect::<Vec<_>>(),
        b.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{name} differs after the restart");
    }
    assert!(
        a.iter().any(|f| f.0 == "surface.csv") && a.iter().any(|f| f.0 == "particles_000120.vtp")
    );
    same_summary(&whole, &part);
    assert_eq!(summary(&part)["resumed_at_step"], stop_at);
}

#[test]
fn dsmc_stopped_and_resumed_is_bit_identical() {
    stop_and_resume(
        "restart_dsmc",
        "type = \"dsmc_ntc\"\nfactor = 1000\ncell_size = \"2 mm\"\nsampler = { type = \"bird\" }\nsort_every = 7\nmodel = { type = \"hard_sphere\", restitution = 0.5 }",
        97,
    );
}

#[test]
fn probe_dem_with_the_tc_model_stopped_and_resumed_is_bit_identical() {
    stop_and_resume(
        "restart_dem",
        "type = \"dem_probe\"\nfactor = 2000\ntc = \"0.2 us\"\nmodel = { type = \"hard_sphere\", restitution = 0.5, friction = 0.2 }",
        131,
    );
}

#[test]
fn sigint_writes_a_checkpoint_and_the_outputs_and_resume_finishes_the_run() {
    let dir = scratch("restart_sigint");
    // about 4 s: the box of box_dem_inelastic.toml
    let case = std::fs::read_to_string(common::root("cases/box_dem_inelastic.toml")).unwrap();
    let path = write_case(&dir, "case.toml", &case);
    let whole = dir.join("whole");
    let part = dir.join("part");
    let ok = dusty()
        .args([
            "run",
            path.to_str().unwrap(),
            "--out",
            whole.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(ok.status.success());
    let child = dusty()
        .args([
            "run",
            path.to_str().unwrap(),
            "--out",
            part.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // wait until it is stepping (its case.toml is written before the first step)
    let t0 = std::time::Instant::now();
    while !part.join("case.toml").exists() && t0.elapsed().as_secs() < 30 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("go on with `dusty run --resume"), "{err}");
    let s = summary(&part);
    assert_eq!(s["interrupted"], true);
    let stopped = s["steps"].as_u64().unwrap();
    assert!(stopped > 0 && stopped < 400, "{stopped}");
    // the outputs so far are complete files: energy.csv has a row per 10 steps done
    let rows = std::fs::read_to_string(part.join("energy.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows as u64, 1 + 1 + stopped / 10);
    let resumed = dusty()
        .args(["run", "--resume", part.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    let (a, b) = (files(&whole), files(&part));
    assert_eq!(a.len(), b.len());
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{name} differs after SIGINT and --resume");
    }
    same_summary(&whole, &part);
}

/// A run whose step fails (here the inflow outgrowing `max_particles`) loses nothing: it
/// writes the outputs of its whole steps, the same bytes as the same run interrupted just
/// before the failing step, and a summary that says where and why it stopped.
#[test]
fn a_run_that_fails_in_a_step_writes_the_outputs_of_the_steps_before() {
    dusty::init();
    let dir = scratch("restart_failed");
    // about 10 computational particles enter a step, so 1000 are passed near step 100
    let case = sphere("type = \"none\"\nfactor = 20000")
        .replace("seed = 5", "seed = 5\nmax_particles = 1000");
    let path = write_case(&dir, "case.toml", &case);
    let run = |out: &Path, control: &dusty::runner::RunControl<'_>, stop| {
        run_to(&path, out, control, stop)
    };
    let failed = dir.join("failed");
    let err = run(&failed, &Default::default(), None).unwrap_err();
    assert_eq!(err.exit_code(), 1);
    let s = summary(&failed);
    let step = s["failed"]["step"].as_u64().expect("the failed step");
    assert!((50..240).contains(&step), "failed at step {step}");
    assert_eq!(s["steps"], step);
    let msg = err.to_string();
    for words in [
        format!("step {step} (t = "),
        "more than [run] max_particles = 1000".into(),
        format!("({step} whole steps) are written in {}", failed.display()),
    ] {
        assert!(msg.contains(&words), "`{words}` missing from: {msg}");
    }
    assert_eq!(
        s["failed"]["error"].as_str().unwrap(),
        msg.lines().next().unwrap()
    );
    assert!(s["particles"].as_u64().unwrap() <= 1000);
    // the same run interrupted after the same number of steps
    let part = dir.join("part");
    let flag = AtomicBool::new(false);
    let control = dusty::runner::RunControl {
        stop: Some(&flag),
        ..Default::default()
    };
    let err = run(&part, &control, Some((&flag, step))).unwrap_err();
    assert!(
        matches!(err, dusty::error::Error::Interrupted { .. }),
        "{err}"
    );
    let (a, b) = (files(&failed), files(&part));
    assert_eq!(
        a.iter().map(|f| &f.0).collect::<Vec<_>>(),
        b.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    assert!(a.iter().any(|f| f.0 == "surface.csv") && a.iter().any(|f| f.0 == "energy.csv"));
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{name} differs from the interrupted run's");
    }
    // the inflow's check comes before any particle enters: the state is the last step's
    let strip = |dir: &Path, mark: &str| {
        let mut s = comparable(summary(dir));
        let m = s.as_object_mut().unwrap();
        assert!(m.remove(mark).is_some(), "no `{mark}` in {}", dir.display());
        m.remove("work");
        s
    };
    assert_eq!(strip(&failed, "failed"), strip(&part, "interrupted"));
}
