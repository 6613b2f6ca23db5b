//! Nothing silent, nothing lost: damaged, foreign and finished checkpoints, output folders
//! shared by two runs, and resumed runs, all through the command line (exit codes and
//! messages). Each test is named after what it mends.

mod common;
use common::{dusty, root, scratch, summary, write_case};
use std::path::Path;
use std::process::Output;

/// The case of these tests: [`common::DEM_BOX`].
const BOX: &str = common::DEM_BOX;

fn run(args: &[&str]) -> Output {
    dusty().args(args).output().expect("dusty runs")
}

/// `dusty run CASE --out OUT`, then the `extra` arguments.
fn run_into(case: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "run",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    run(&args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit code 1, no panic, and every word in the message.
fn fails_with(o: &Output, words: &[&str]) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(1), "exit code; stderr: {e}");
    assert!(!e.contains("panicked"), "{e}");
    for w in words {
        assert!(e.contains(w), "`{w}` missing from: {e}");
    }
}

/// Every plain file of a folder, by name (the lock and temporaries included).
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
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

/// The case written into `dir`, run into `dir/out` with a checkpoint every 30 steps and
/// stopped after step 95 as a SIGINT stops it (the flag raised; in this process, so that
/// the step is exact), then its summary removed, as a run killed (SIGKILL) after step 95
/// leaves it: the checkpoint of step 90 and the outputs of the steps before.
fn killed_run(dir: &Path, case: &str) -> std::path::PathBuf {
    use std::sync::atomic::{AtomicBool, Ordering};
    let path = write_case(dir, "box.toml", case);
    let out = dir.join("out");
    let prepared = common::prepared(&path, &out);
    let flag = AtomicBool::new(false);
    let control = dusty::runner::RunControl {
        checkpoint_every: 30,
        stop: Some(&flag),
        ..Default::default()
    };
    // the flag is raised after step 95, then checked: the checkpoint of step 90 is kept
    // by copying it aside before the stop writes its own
    let keep = dir.join("checkpoint_90");
    let err = dusty::runner::run_with(prepared, &control, &mut |s, _| {
        if s == 91 {
            std::fs::copy(out.join("checkpoint.json"), &keep).unwrap();
        }
        if s == 95 {
            flag.store(true, Ordering::SeqCst);
        }
    })
    .unwrap_err();
    assert!(
        matches!(err, dusty::error::Error::Interrupted { step: 95, .. }),
        "{err}"
    );
    std::fs::rename(&keep, out.join("checkpoint.json")).unwrap();
    std::fs::remove_file(out.join("summary.json")).unwrap();
    out
}

/// The checkpoint's JSON body, changed by `edit`, sealed again with a correct hash (so
/// that the checks behind the hash are what refuses it).
fn resealed(file: &Path, edit: impl Fn(&mut serde_json::Value)) -> Vec<u8> {
    let bytes = std::fs::read(file).unwrap();
    let nl = bytes.iter().position(|&b| b == b'\n').unwrap();
    let mut v: serde_json::Value = serde_json::from_slice(&bytes[nl + 1..]).unwrap();
    edit(&mut v);
    dusty::checkpoint::seal(&serde_json::to_vec(&v).unwrap())
}

#[test]
fn a_damaged_or_foreign_checkpoint_is_refused_never_used_and_never_a_panic() {
    let dir = scratch("lost_checkpoint");
    let out = killed_run(&dir, BOX);
    let ck = out.join("checkpoint.json");
    let good = std::fs::read(&ck).unwrap();
    assert!(good.starts_with(b"dusty-checkpoint 2 fnv1a64="));
    let before = files(&out);
    let resume = || run(&["run", "--resume", out.to_str().unwrap()]);
    let text = String::from_utf8(good.clone()).unwrap();
    let edits: Vec<(Vec<u8>, Vec<&str>)> = vec![
        // edited by hand: the hash tells
        (
            text.replacen("\"species\":[0", "\"species\":[7", 1)
                .into_bytes(),
            vec!["it is damaged: its body hashes to", "checkpoint.json"],
        ),
        // cut short
        (good[..good.len() / 2].to_vec(), vec!["it is damaged"]),
        (b"{}".to_vec(), vec!["not a dusty checkpoint"]),
        // sealed again: the checks behind the hash tell
        (
            resealed(&ck, |v| v["particles"]["species"][0] = 7.into()),
            vec!["particles.species[0] = 7 is not one of the case's 1 species"],
        ),
        (
            resealed(&ck, |v| v["step"] = 5000.into()),
            vec!["at step 5000 of a run of 100 steps", "past the run's end"],
        ),
        (
            resealed(&ck, |v| v["step"] = 100.into()),
            vec!["the run is finished, there is nothing to resume"],
        ),
        (
            resealed(&ck, |v| v["particles"]["weight"] = (-1.0).into()),
            vec!["particles.weight = -1 is not the case's factor F = 1"],
        ),
        (
            resealed(&ck, |v| {
                v["particles"]["vel"][3][1] = serde_json::json!(1e308);
                v["particles"]["pos"][2] = serde_json::json!([0.0, "x", 0.0]);
            }),
            vec!["its body is not a checkpoint"],
        ),
        (
            resealed(&ck, |v| {
                let id = v["particles"]["id"][0].clone();
                v["particles"]["id"][1] = id;
            }),
            vec!["is repeated or not below next_id"],
        ),
        (
            resealed(&ck, |v| {
                v["diagnostics"][1]["mass"].as_array_mut().unwrap().pop();
            }),
            vec!["diagnostics[1]: bad concentration state: mass has 63 cells, the case 64"],
        ),
        (
            resealed(&ck, |v| {
                v["diagnostics"].as_array_mut().unwrap().truncate(1)
            }),
            vec!["it has 1 diagnostics, the case 2"],
        ),
        (
            resealed(&ck, |v| v["dusty_version"] = "0.0.1".into()),
            vec!["written by dusty 0.0.1"],
        ),
    ];
    for (bytes, words) in &edits {
        std::fs::write(&ck, bytes).unwrap();
        fails_with(&resume(), words);
        // nothing of the folder changed but the file we wrote
        std::fs::write(&ck, &good).unwrap();
        assert!(files(&out) == before, "the folder changed after {words:?}");
    }
    // an edited case.toml (a shorter step): refused, not run with the new step
    let case = std::fs::read_to_string(out.join("case.toml")).unwrap();
    let edited = case.replacen("dt = 0.0000001", "dt = 0.0000002", 1);
    assert_ne!(case, edited);
    std::fs::write(out.join("case.toml"), &edited).unwrap();
    fails_with(
        &resume(),
        &[
            "it belongs to another case",
            "case.toml was edited after the run started",
        ],
    );
    std::fs::write(out.join("case.toml"), &case).unwrap();
    // the checkpoint of another case (another seed) copied in: refused
    let other = killed_run(
        &scratch("lost_checkpoint_other"),
        &BOX.replace("seed = 1", "seed = 2"),
    );
    std::fs::copy(other.join("checkpoint.json"), &ck).unwrap();
    fails_with(&resume(), &["it belongs to another case"]);
    std::fs::write(&ck, &good).unwrap();
    // and the real one resumes
    let o = resume();
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn resume_keeps_the_checkpoint_interval_and_adds_up_wall_time_and_work() {
    let dir = scratch("lost_resume");
    let case = BOX.replace("steps = 100", "steps = 200");
    // the run never stopped
    let path = write_case(&dir, "whole.toml", &case);
    let whole = dir.join("whole");
    let o = run_into(&path, &whole, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    // killed after its checkpoint of step 90, resumed without --checkpoint-every
    let out = killed_run(&dir, &case);
    let ck = dusty::checkpoint::read(&out.join("checkpoint.json")).unwrap();
    assert_eq!((ck.step, ck.checkpoint_every), (90, 30));
    assert!(ck.wall_time_s > 0.0);
    let o = run(&["run", "--resume", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    // it went on checkpointing every 30 steps: the last at step 180
    let last = dusty::checkpoint::read(&out.join("checkpoint.json")).unwrap();
    assert_eq!(last.step, 180);
    assert!(last.wall_time_s > ck.wall_time_s);
    let (s, w) = (summary(&out), summary(&whole));
    // the work of both segments: that of the run never stopped
    assert_eq!(s["work"], w["work"]);
    assert!(s["wall_time_s"].as_f64().unwrap() >= ck.wall_time_s);
    assert_eq!(s["resumed_at_step"], 90);
    // resuming the finished run: refused, its summary untouched
    let before = std::fs::read(out.join("summary.json")).unwrap();
    fails_with(
        &run(&["run", "--resume", out.to_str().unwrap()]),
        &["is finished", "nothing to resume"],
    );
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), before);
}

/// A pid that no process has (for the lock and temporaries of a killed run).
fn dead_pid() -> u32 {
    (4_000_000..)
        .find(|p| !Path::new(&format!("/proc/{p}")).exists())
        .unwrap()
}

#[test]
fn two_runs_into_one_folder_never_mix() {
    let dir = scratch("lost_folder");
    let one = write_case(&dir, "one.toml", BOX);
    // the second without the concentration diagnostic, another seed
    let cut = BOX
        .find("[[diagnostics]]\ntype = \"concentration\"")
        .unwrap();
    let two = write_case(
        &dir,
        "two.toml",
        &BOX[..cut].replace("seed = 1", "seed = 2"),
    );
    let out = dir.join("out");
    let first = run_into(&one, &out, &[]);
    assert!(first.status.success(), "{}", stderr(&first));
    let before = files(&out);
    assert!(before.iter().any(|f| f.0 == "concentration.csv"));
    // another case into the same folder: refused, the folder untouched
    fails_with(
        &run_into(&two, &out, &[]),
        &["holds the outputs of another run", "--force"],
    );
    assert!(files(&out) == before);
    // the same case again: the run repeated, the same files
    // (named by another path: case.toml's header differs, the case does not)
    let again = run_into(&dir.join(".").join("one.toml"), &out, &[]);
    assert!(again.status.success(), "{}", stderr(&again));
    let after = files(&out);
    // (case.toml differs in its header line only)
    let body = |t: &[u8]| t[t.iter().position(|&c| c == b'\n').unwrap()..].to_vec();
    assert_eq!(before.len(), after.len());
    for ((a, x), (b, y)) in before.iter().zip(&after) {
        assert_eq!(a, b);
        match a.as_str() {
            "summary.json" => {}
            "case.toml" => assert!(x != y && body(x) == body(y), "case.toml"),
            _ => assert!(x == y, "{a} differs"),
        }
    }
    // --force clears the earlier run: no stale concentration.csv beside the new files
    let forced = run_into(&two, &out, &["--force"]);
    assert!(forced.status.success(), "{}", stderr(&forced));
    let names: Vec<String> = files(&out).into_iter().map(|f| f.0).collect();
    assert!(
        !names.contains(&"concentration.csv".to_string()),
        "{names:?}"
    );
    assert_eq!(summary(&out)["seed"], 2);
    // a folder of something else: refused even with --force
    let other = dir.join("notes");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("thesis.tex"), "mine").unwrap();
    fails_with(
        &run_into(&one, &other, &["--force"]),
        &["is not empty and holds no dusty run", "thesis.tex"],
    );
    assert_eq!(
        std::fs::read_to_string(other.join("thesis.tex")).unwrap(),
        "mine"
    );
}

#[test]
fn a_folder_in_use_is_refused_and_a_killed_run_s_lock_and_temporaries_are_cleared() {
    let dir = scratch("lost_lock");
    let case = write_case(&dir, "box.toml", BOX);
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    // a live process holds the lock (this test's own process)
    std::fs::write(out.join(".dusty.lock"), std::process::id().to_string()).unwrap();
    fails_with(
        &run_into(&case, &out, &[]),
        &[
            "is in use by another dusty run",
            &format!("process {}", std::process::id()),
        ],
    );
    // a killed run's lock and temporary files: taken over and removed
    let dead = dead_pid();
    std::fs::write(out.join(".dusty.lock"), dead.to_string()).unwrap();
    std::fs::write(out.join(format!(".checkpoint.json.tmp-{dead}")), "torn").unwrap();
    let o = run_into(&case, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
    assert!(names.contains(&"summary.json".to_string()));
}

#[test]
fn command_line_options_out_of_range_are_clear_errors() {
    let case = root("cases/box_free.toml");
    let c = case.to_str().unwrap();
    let o = run(&["run", c, "--checkpoint-every", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--checkpoint-every 0: must be at least 1"));
    for t in ["0", "4096"] {
        let o = run(&["run", c, "--threads", t]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(
            stderr(&o).contains(&format!("--threads {t}: must lie in 1 to")),
            "{}",
            stderr(&o)
        );
    }
}

/// A stress scene with its `[collisions]` table replaced, written into `dir` beside the
/// particle files the scenes name.
fn stress_case(dir: &Path, scene: &str, collisions: &str) -> std::path::PathBuf {
    for e in std::fs::read_dir(root("cases/stress")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "csv") {
            std::fs::copy(&p, dir.join(p.file_name().unwrap())).unwrap();
        }
    }
    let text = std::fs::read_to_string(root(&format!("cases/stress/{scene}.toml"))).unwrap();
    let cut = text.find("\n[collisions]").unwrap();
    write_case(
        dir,
        &format!("{scene}.toml"),
        &format!("{}\n[collisions]\n{collisions}\n", &text[..cut]),
    )
}

#[test]
fn check_finds_what_the_first_step_would_refuse() {
    let dir = scratch("lost_check");
    // above random close packing at the probe particles' contact radius: an input error
    let dense = stress_case(
        &dir,
        "dense",
        "type = \"dem_probe\"\nfactor = 8\nmodel = { type = \"hard_sphere\", restitution = 1.0 }",
    );
    for cmd in ["check", "run"] {
        let o = match cmd {
            "check" => run(&["check", dense.to_str().unwrap()]),
            _ => run_into(&dense, &dir.join("o"), &[]),
        };
        assert_eq!(o.status.code(), Some(2), "{cmd}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("above random close packing"),
            "{}",
            stderr(&o)
        );
        assert!(
            stderr(&o).contains("(key `particles.fill.volume_fraction`)"),
            "{}",
            stderr(&o)
        );
    }
    // a step too long for the periodic box: found by the first step, in check as in run
    let huge = stress_case(
        &dir,
        "huge_dt",
        "type = \"dem_exact\"\nmodel = { type = \"hard_sphere\", restitution = 1.0 }",
    );
    let c = run(&["check", huge.to_str().unwrap()]);
    fails_with(
        &c,
        &["the run would stop in its first step", "shorten dt below"],
    );
    let r = run_into(&huge, &dir.join("huge"), &[]);
    fails_with(&r, &["shorten dt below"]);
    // and a valid case says its first step ran
    let ok = run(&["check", root("cases/box_dem.toml").to_str().unwrap()]);
    assert!(ok.status.success(), "{}", stderr(&ok));
    assert!(
        String::from_utf8_lossy(&ok.stdout).contains("its first step runs (32"),
        "{}",
        String::from_utf8_lossy(&ok.stdout)
    );
}

#[test]
fn a_non_finite_state_stops_the_run_naming_the_particle_and_the_keys() {
    let dir = scratch("lost_nonfinite");
    // a body force of 1e308 m/s2 over steps of 10 s: the velocity overflows in step 0
    let case = std::fs::read_to_string(root("cases/box_free.toml"))
        .unwrap()
        .replace("dt = \"0.1 us\"", "dt = 10")
        .replace("[gas]", "[forces]\ngravity = [1e308, 0, 0]\n\n[gas]");
    let path = write_case(&dir, "case.toml", &case);
    let out = dir.join("out");
    let o = run_into(&path, &out, &[]);
    fails_with(
        &o,
        &[
            "step 0 (t = 0e0 s): particle ",
            "has a non-finite",
            "the forces, and [run] dt",
        ],
    );
    // nothing non-finite written: the summary says where the run stopped
    let s = summary(&out);
    assert_eq!(s["failed"]["step"], 0);
    assert!(
        !std::fs::read_to_string(out.join("energy.csv"))
            .unwrap()
            .contains("NaN")
    );
}

#[test]
fn an_inflow_that_brings_no_particle_is_a_warning() {
    let text = std::fs::read_to_string(root("cases/sphere_m6_collisionless.toml"))
        .unwrap()
        .replace("factor = 1000", "factor = 1e300");
    let dir = scratch("lost_inflow");
    let path = write_case(&dir, "case.toml", &text);
    let o = run(&["check", path.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning: the inflow brings") && stderr(&o).contains("none may enter"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_fill_too_big_for_the_memory_is_refused_before_anything_is_allocated() {
    // box_free: 6446 particles, about 1.9 MB at 300 bytes a particle
    let o = dusty()
        .args(["check", root("cases/box_free.toml").to_str().unwrap()])
        .env("DUSTY_MEMORY_LIMIT", "1e6")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    for w in [
        "the run starts with 6.446e3 computational particles",
        "more than the 1.000e6 bytes of memory available (DUSTY_MEMORY_LIMIT)",
        "(key `particles.fill.volume_fraction`)",
    ] {
        assert!(stderr(&o).contains(w), "`{w}` missing: {}", stderr(&o));
    }
    let ok = dusty()
        .args(["check", root("cases/box_free.toml").to_str().unwrap()])
        .env("DUSTY_MEMORY_LIMIT", "1e7")
        .output()
        .unwrap();
    assert!(ok.status.success(), "{}", stderr(&ok));
}

#[test]
fn a_particle_file_that_is_a_device_is_refused_not_read() {
    let dir = scratch("lost_devzero");
    let case = std::fs::read_to_string(root("cases/box_free.toml"))
        .unwrap()
        .replace("fill = {", "file = \"/dev/zero\"\nfill = {");
    let path = write_case(&dir, "case.toml", &case);
    let o = run(&["check", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("/dev/zero is not a regular file"),
        "{}",
        stderr(&o)
    );
}
