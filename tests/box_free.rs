//! The first scene end to end: `cases/box_free.toml` (collisionless particles in a
//! periodic box, no gas).

mod common;
use common::{comparable, dusty_out, scratch, summary};
use std::path::Path;

fn run(args: &[&str]) {
    let out = dusty_out(args);
    assert!(
        out.status.success(),
        "dusty {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn writes_every_output_and_conserves_energy_and_momentum_exactly() {
    let d = scratch("box_free_outputs");
    let a = d.join("a");
    run(&["run", "cases/box_free.toml", "--out", a.to_str().unwrap()]);
    for f in [
        "case.toml",
        "summary.json",
        "energy.csv",
        "collision_angles.csv",
    ] {
        assert!(a.join(f).is_file(), "{f} missing");
    }
    let s = summary(&a);
    for key in [
        "particles",
        "steps",
        "pair_collisions",
        "wall_collisions",
        "wall_time_s",
        "kinetic_energy_initial",
        "kinetic_energy_final",
        "momentum_initial",
        "momentum_final",
        "seed",
        "threads",
        "dusty_version",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks `{key}`");
    }
    assert_eq!(s["steps"], 2000);
    assert_eq!(s["pair_collisions"], 0);
    // Free flight: every velocity is untouched, so the totals are bit-identical.
    assert_eq!(s["kinetic_energy_initial"], s["kinetic_energy_final"]);
    assert_eq!(s["momentum_initial"], s["momentum_final"]);
    // N = phi V / (pi d^3 / 6) = 1e-3 * (1.5e-3)^3 / 5.236e-16 = 6446
    assert_eq!(s["particles"], 6446);
    // 6446 particles of 2.0876e-12 kg at 100 m/s: E = 0.5 N m v^2 = 6.7283e-5 J
    let e = s["kinetic_energy_initial"].as_f64().unwrap();
    assert!(
        (e - 0.5 * 6446.0 * 2.087_58e-12 * 1e4).abs() / e < 1e-5,
        "{e}"
    );

    let energy = read(&a, "energy.csv");
    let mut lines = energy.lines();
    assert_eq!(
        lines.next(),
        Some("time,kinetic_energy,dissipated,pair_collisions,wall_collisions")
    );
    // t = 0 and every 20 steps: 101 rows
    assert_eq!(lines.count(), 101);
    let angles = read(&a, "collision_angles.csv");
    assert!(angles.starts_with("angle_lo_deg,angle_hi_deg,count,fraction\n"));
    assert_eq!(angles.lines().count(), 19);
}

#[test]
fn thread_count_does_not_change_a_single_bit() {
    let d = scratch("box_free_threads");
    let (one, two) = (d.join("t1"), d.join("t2"));
    run(&[
        "run",
        "cases/box_free.toml",
        "--out",
        one.to_str().unwrap(),
        "--threads",
        "1",
    ]);
    run(&[
        "run",
        "cases/box_free.toml",
        "--out",
        two.to_str().unwrap(),
        "--threads",
        "2",
    ]);
    for f in ["energy.csv", "collision_angles.csv"] {
        assert_eq!(
            read(&one, f),
            read(&two, f),
            "{f} differs between 1 and 2 threads"
        );
    }
    assert_eq!(summary(&one)["threads"], 1);
    assert_eq!(summary(&two)["threads"], 2);
    assert_eq!(comparable(summary(&one)), comparable(summary(&two)));
}

#[test]
fn the_written_case_reproduces_the_run() {
    let d = scratch("box_free_rerun");
    let (a, b) = (d.join("a"), d.join("b"));
    run(&["run", "cases/box_free.toml", "--out", a.to_str().unwrap()]);
    let written = a.join("case.toml");
    run(&[
        "run",
        written.to_str().unwrap(),
        "--out",
        b.to_str().unwrap(),
    ]);
    assert_eq!(comparable(summary(&a)), comparable(summary(&b)));
    for f in ["energy.csv", "collision_angles.csv"] {
        assert_eq!(read(&a, f), read(&b, f), "{f}");
    }
    // The resolved case of the resolved case is the same case (but for its header).
    let body = |t: String| t.lines().skip(2).collect::<Vec<_>>().join("\n");
    let (ta, tb) = (read(&a, "case.toml"), read(&b, "case.toml"));
    assert_eq!(
        body(ta.replace(a.to_str().unwrap(), "OUT")),
        body(tb.replace(b.to_str().unwrap(), "OUT"))
    );
}

#[test]
fn another_seed_gives_another_fill_and_the_seed_is_recorded() {
    let d = scratch("box_free_seed");
    let (a, b) = (d.join("a"), d.join("b"));
    run(&["run", "cases/box_free.toml", "--out", a.to_str().unwrap()]);
    run(&[
        "run",
        "cases/box_free.toml",
        "--out",
        b.to_str().unwrap(),
        "--seed",
        "2",
    ]);
    assert_eq!(summary(&a)["seed"], 1);
    assert_eq!(summary(&b)["seed"], 2);
    assert_ne!(
        summary(&a)["momentum_initial"],
        summary(&b)["momentum_initial"]
    );
    assert!(read(&b, "case.toml").contains("seed = 2"));
}

#[test]
fn outputs_replace_old_ones_and_leave_no_temporary_files() {
    let d = scratch("box_free_replace");
    let a = d.join("a");
    // an earlier run of the same case, one of its files damaged since
    run(&["run", "cases/box_free.toml", "--out", a.to_str().unwrap()]);
    std::fs::write(a.join("energy.csv"), "stale").unwrap();
    run(&["run", "cases/box_free.toml", "--out", a.to_str().unwrap()]);
    assert!(read(&a, "energy.csv").starts_with("time,"));
    let names: Vec<String> = std::fs::read_dir(&a)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
}
