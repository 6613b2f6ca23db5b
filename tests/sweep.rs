//! `dusty sweep`: every column of sweep.csv, the reference's seed-to-seed noise floor,
//! another seed of the reference method at that floor, a wrong method far above it, and
//! bad sweep files as clear errors.

mod common;
use common::{dusty_out, scratch, write_case};

const BOX: &str = r#"
[run]
dt = "0.1 us"
steps = 150
seed = 1

[domain]
type = "periodic_box"
size = ["0.8 mm", "0.8 mm", "0.8 mm"]

[particles]
material = { density = "3987 kg/m3", heat_capacity = "753 J/(kg K)" }
diameter = "10 um"
fill = { volume_fraction = 5e-3, speed = "100 m/s", directions = "isotropic" }

[collisions]
type = "dem_exact"
model = { type = "hard_sphere", restitution = 0.5 }
"#;

const SWEEP: &str = r#"
case = "box.toml"
seeds = [1, 2, 3]

[reference]
name = "dem_exact"

[[runs]]
name = "dem_exact"
collisions = { type = "dem_exact", model = { type = "hard_sphere", restitution = 0.5 } }
seeds = [7, 8]

[[runs]]
name = "probe"
collisions = { type = "dem_probe", model = { type = "hard_sphere", restitution = 0.5 } }
vary = { factor = [2, 4] }
seeds = [1]

[[runs]]
name = "dsmc centers"
collisions = { type = "dsmc_ntc", sampler = { type = "centers" }, cell_size = "0.2 mm", model = { type = "hard_sphere", restitution = 0.5 } }
seeds = [1, 2]

[[runs]]
name = "none"
collisions = { type = "none" }
seeds = [1]
"#;

type Row = std::collections::HashMap<String, String>;

fn rows(csv: &str) -> Vec<Row> {
    let mut lines = csv.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            head.iter()
                .cloned()
                .zip(l.split(',').map(String::from))
                .collect()
        })
        .collect()
}

fn f(r: &Row, k: &str) -> f64 {
    r[k].parse()
        .unwrap_or_else(|_| panic!("{k} = `{}` in {r:?}", r[k]))
}

#[test]
fn a_box_sweep_has_every_column_and_errors_measured_against_the_noise_floor() {
    let dir = scratch("sweep_box");
    write_case(&dir, "box.toml", BOX);
    let path = write_case(&dir, "sweep.toml", SWEEP);
    let out = dir.join("out");
    let r = dusty::sweep::sweep(&path, Some(&out), false).unwrap();
    assert_eq!(r.runs, 3 + 2 + 2 + 2 + 1);
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(csv, r.csv);
    assert_eq!(
        csv.lines().next().unwrap(),
        "role,method,detector,parameters,seed,wall_s,cpu_s,peak_mem_bytes,particles,collisions,collisions_real,err_intensity,err_normal_velocity,err_energy_flux,err_dissipated,err_collisions,err_collisions_near,err_collisions_away,err_angles"
    );
    let rows = rows(&csv);
    assert_eq!(rows.len(), r.runs + 1);
    // every run kept its outputs
    assert_eq!(std::fs::read_dir(out.join("runs")).unwrap().count(), r.runs);
    for row in &rows[..r.runs] {
        assert!(f(row, "wall_s") > 0.0 && f(row, "cpu_s") >= 0.0, "{row:?}");
        assert!(f(row, "peak_mem_bytes") > 1e6, "{row:?}");
        assert!(f(row, "particles") > 0.0);
        // the box has no surface: those errors are empty
        for k in [
            "err_intensity",
            "err_normal_velocity",
            "err_energy_flux",
            "err_collisions_near",
        ] {
            assert_eq!(row[k], "", "{k} in {row:?}");
        }
    }
    let by = |m: &str, role: &str| -> Vec<&Row> {
        rows.iter()
            .filter(|r| r["method"] == m && r["role"] == role)
            .collect()
    };
    assert_eq!(by("dem_exact", "reference").len(), 3);
    let floor = by("dem_exact", "noise_floor")[0];
    let probes = by("probe", "run");
    assert_eq!(probes[0]["parameters"], "factor=2");
    assert!((f(probes[1], "particles") * 2.0 - f(probes[0], "particles")).abs() <= 2.0);
    for k in ["err_dissipated", "err_collisions", "err_angles"] {
        let fl = f(floor, k);
        assert!(fl > 0.0 && fl < 0.1, "floor {k} = {fl}");
        let same: f64 = by("dem_exact", "run").iter().map(|r| f(r, k)).sum::<f64>() / 2.0;
        assert!(
            same < 3.0 * fl,
            "dem_exact, other seeds: {k} = {same}, floor {fl}"
        );
        // no collisions at all: exactly 100 % off
        assert_eq!(f(by("none", "run")[0], k), 1.0);
    }
    // the figures, drawn when the sweep ends
    for name in [
        "error_vs_time_dissipated",
        "error_vs_time_collisions",
        "error_vs_time_angles",
        "time_vs_factor",
        "angles",
        "dissipation",
    ] {
        let png = std::fs::read(out.join(format!("{name}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{name}");
        // IHDR: width and height, big-endian, at bytes 16..24
        assert_eq!(
            &png[16..24],
            &[0, 0, 3, 232, 0, 0, 2, 138],
            "{name}: 1000 x 650"
        );
        let svg = std::fs::read_to_string(out.join(format!("{name}.svg"))).unwrap();
        assert!(svg.starts_with("<svg"), "{name}");
    }
    let svg = std::fs::read_to_string(out.join("error_vs_time_dissipated.svg")).unwrap();
    for label in [
        "dem_exact",
        "probe",
        "dsmc centers",
        "Pareto front",
        "noise floor",
        "Error in dissipated against run time",
    ] {
        assert!(svg.contains(label), "{label} missing from the figure");
    }
    // `none` has error 1 and is drawn; every curve has its points as circles
    assert!(svg.matches("<circle").count() >= 5);
    let svg = std::fs::read_to_string(out.join("time_vs_factor.svg")).unwrap();
    assert!(
        svg.contains("probe") && !svg.contains("dsmc"),
        "only the runs that vary F"
    );
    // `dusty plot` redraws them; on a run folder it draws that run's figures
    let again = dusty_out(&["plot", out.to_str().unwrap()]);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    assert!(String::from_utf8_lossy(&again.stdout).contains("6 figures"));
    let first = std::fs::read_dir(out.join("runs"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let files = dusty::plot::plot(&first).unwrap();
    assert_eq!(files.len(), 4, "{files:?}"); // angles and dissipation, PNG and SVG
    let empty = dusty_out(&["plot", dir.to_str().unwrap()]);
    assert_eq!(empty.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&empty.stderr).contains("neither sweep.csv nor"));
    // the `centers` sampler loses too much energy and has the wrong angles (the paper)
    for k in ["err_dissipated", "err_angles"] {
        let wrong: f64 = by("dsmc centers", "run")
            .iter()
            .map(|r| f(r, k))
            .sum::<f64>()
            / 2.0;
        assert!(
            wrong > 10.0 * f(floor, k),
            "centers: {k} = {wrong}, floor {}",
            f(floor, k)
        );
    }
}

#[test]
fn bad_sweep_files_are_clear_errors() {
    let dir = scratch("sweep_bad");
    write_case(&dir, "box.toml", BOX);
    let cases = [
        (
            "unknown.toml",
            "case = \"box.toml\"\nsteps = 3\n",
            "known: case, seeds, set, reference, runs",
        ),
        (
            "nocase.toml",
            "seeds = [1]\n",
            "missing: the case file of the scene",
        ),
        (
            "seeds.toml",
            "case = \"box.toml\"\nseeds = [-1]\n",
            "seeds are non-negative integers, got -1",
        ),
        (
            "plugin.toml",
            "case = \"box.toml\"\n[[runs]]\nname = \"x\"\ncollisions = { type = \"dsmc_ntcc\" }\n",
            "did you mean `dsmc_ntc`?",
        ),
        (
            "vary.toml",
            "case = \"box.toml\"\n[[runs]]\nname = \"x\"\nvary = { factor = [2] }\n",
            "needs a `collisions` table to vary",
        ),
    ];
    for (name, text, want) in cases {
        let path = write_case(&dir, name, text);
        let out = dusty_out(&[
            "sweep",
            path.to_str().unwrap(),
            "--out",
            dir.join("o").to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(want) && err.contains(name), "{name}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

/// A reference read `from` finished runs of the case (one that takes hours, as
/// full-scale DEM, is run once): the sweep gives the same errors as the sweep that runs
/// the same reference runs itself, the runs' seeds, and copies their small outputs under
/// `runs/`; a folder that is missing, of another scene or not finished is an error
/// naming it and the step to take.
#[test]
fn a_reference_read_from_finished_runs_gives_the_errors_of_running_it() {
    let dir = scratch("sweep_from");
    let case = write_case(&dir, "box.toml", &BOX.replace("steps = 150", "steps = 60"));
    for seed in ["1", "2"] {
        let o = dusty_out(&[
            "run",
            case.to_str().unwrap(),
            "--out",
            dir.join(format!("ref{seed}")).to_str().unwrap(),
            "--seed",
            seed,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let runs = "[[runs]]\nname = \"probe\"\ncollisions = { type = \"dem_probe\", factor = 4, model = { type = \"hard_sphere\", restitution = 0.5 } }\nseeds = [1]\n";
    let ran = write_case(
        &dir,
        "ran.toml",
        &format!("case = \"box.toml\"\nseeds = [1, 2]\n[reference]\nname = \"dem_exact\"\n{runs}"),
    );
    let read = write_case(
        &dir,
        "read.toml",
        &format!(
            "case = \"box.toml\"\n[reference]\nname = \"dem_exact\"\nfrom = [\"ref1\", \"ref2\"]\n{runs}"
        ),
    );
    let a = dusty::sweep::sweep(&ran, Some(&dir.join("out_ran")), false).unwrap();
    let b = dusty::sweep::sweep(&read, Some(&dir.join("out_read")), false).unwrap();
    let (ra, rb) = (rows(&a.csv), rows(&b.csv));
    assert_eq!(ra.len(), rb.len());
    for (x, y) in ra.iter().zip(&rb) {
        for k in [
            "role",
            "method",
            "detector",
            "seed",
            "particles",
            "collisions",
            "collisions_real",
        ] {
            assert_eq!(x[k], y[k], "{k}: {x:?} vs {y:?}");
        }
        for k in x.keys().filter(|k| k.starts_with("err_")) {
            assert_eq!(x[k], y[k], "{k}: {x:?} vs {y:?}");
        }
    }
    // the read rows: the folders' wall time, no CPU time or peak memory
    assert_eq!(rb[0]["role"], "reference");
    assert!(
        f(&rb[0], "wall_s") > 0.0
            && rb[0]["cpu_s"].is_empty()
            && rb[0]["peak_mem_bytes"].is_empty(),
        "{:?}",
        rb[0]
    );
    let copied = std::fs::read_dir(dir.join("out_read/runs"))
        .unwrap()
        .count();
    assert_eq!(copied, 3);
    assert!(
        dir.join("out_read/runs/000_dem_exact_s1/summary.json")
            .is_file()
    );
    assert!(
        dir.join("out_read/runs/001_dem_exact_s2/energy.csv")
            .is_file()
    );

    let check = |sweep: &str| {
        let p = write_case(&dir, "bad.toml", sweep);
        let o = dusty_out(&["check", p.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let err = check("case = \"box.toml\"\n[reference]\nname = \"x\"\nfrom = \"nowhere\"\n");
    assert!(
        err.contains("nowhere/summary.json") && err.contains("run the reference first"),
        "{err}"
    );
    assert!(err.contains("(key `reference.from[0]`)"), "{err}");
    // another scene: the case's steps changed since
    write_case(&dir, "box2.toml", BOX);
    let err = check("case = \"box2.toml\"\n[reference]\nname = \"x\"\nfrom = [\"ref1\"]\n");
    assert!(
        err.contains("holds a run of another scene") && err.contains("in [run]"),
        "{err}"
    );
    let err =
        check("case = \"box.toml\"\n[reference]\nname = \"x\"\nfrom = [\"ref1\"]\nseeds = [3]\n");
    assert!(
        err.contains("no `collisions`, `vary` or `seeds` beside it"),
        "{err}"
    );
    let err = check(&format!("case = \"box.toml\"\n{runs}from = [\"ref1\"]\n"));
    assert!(
        err.contains("(key `runs[0].from`); known: name, collisions, vary, seeds"),
        "{err}"
    );
    // an unfinished run
    let s = dir.join("ref2/summary.json");
    let text = std::fs::read_to_string(&s).unwrap();
    std::fs::write(&s, text.replacen('{', "{\"interrupted\": true, ", 1)).unwrap();
    let err = check("case = \"box.toml\"\n[reference]\nname = \"x\"\nfrom = [\"ref2\"]\n");
    assert!(
        err.contains("did not finish (interrupted)") && err.contains("--resume"),
        "{err}"
    );
}

/// `resume`: a sweep made again keeps the runs that finished with the same resolved case
/// (their rows, wall times included, are the first sweep's, and their folders are not
/// cleared), makes a new entry's runs and those whose case changed; without `resume`
/// every run is made again.
#[test]
fn a_resumed_sweep_keeps_its_finished_runs_and_makes_the_new_and_the_changed_ones() {
    let dir = scratch("sweep_resume");
    write_case(&dir, "box.toml", &BOX.replace("steps = 150", "steps = 40"));
    let probe = |factor: u32, name: &str| {
        format!(
            "[[runs]]\nname = \"{name}\"\ncollisions = {{ type = \"dem_probe\", factor = {factor}, model = {{ type = \"hard_sphere\", restitution = 0.5 }} }}\n"
        )
    };
    let head = "case = \"box.toml\"\nseeds = [1]\n[reference]\nname = \"dem_exact\"\n";
    let path = dir.join("s.toml");
    let out = dir.join("out");
    let sweep = |text: &str, resume: bool| {
        std::fs::write(&path, text).unwrap();
        let r = dusty::sweep::sweep(&path, Some(&out), resume).unwrap();
        rows(&r.csv)
    };
    let runs = out.join("runs");
    let mark = || {
        for e in std::fs::read_dir(&runs).unwrap() {
            std::fs::write(e.unwrap().path().join("marker"), "kept").unwrap();
        }
    };
    let marked = |run: &str| runs.join(run).join("marker").exists();
    let a = sweep(&format!("{head}{}", probe(4, "probe")), false);
    assert_eq!(a.len(), 2 + 1);
    mark();
    // a new entry: the two runs kept, bit for bit, the new one made
    let b = sweep(
        &format!("{head}{}{}", probe(4, "probe"), probe(8, "coarse")),
        true,
    );
    assert_eq!(b.len(), 3 + 1);
    for (x, y) in a[..2].iter().zip(&b[..2]) {
        assert_eq!(x, y);
    }
    assert!(marked("000_dem_exact_s1") && marked("001_probe_s1"));
    assert!(!marked("002_coarse_s1") && runs.join("002_coarse_s1/summary.json").exists());
    assert!(f(&b[2], "particles") > 0.0 && f(&b[2], "wall_s") > 0.0);
    // a changed entry is made again, the rest kept
    mark();
    let c = sweep(
        &format!("{head}{}{}", probe(5, "probe"), probe(8, "coarse")),
        true,
    );
    assert!(marked("000_dem_exact_s1") && marked("002_coarse_s1"));
    assert!(!marked("001_probe_s1"));
    assert_eq!(c[0], b[0]);
    assert_eq!(c[2], b[2]);
    assert_ne!(c[1]["collisions"], b[1]["collisions"]);
    // an unfinished run is made again
    let summary = runs.join("002_coarse_s1/summary.json");
    let text = std::fs::read_to_string(&summary).unwrap();
    std::fs::write(&summary, text.replacen('{', "{\"interrupted\": true, ", 1)).unwrap();
    sweep(
        &format!("{head}{}{}", probe(5, "probe"), probe(8, "coarse")),
        true,
    );
    assert!(marked("000_dem_exact_s1") && !marked("002_coarse_s1"));
    // without resume, every run is made again
    sweep(
        &format!("{head}{}{}", probe(5, "probe"), probe(8, "coarse")),
        false,
    );
    assert!(!marked("000_dem_exact_s1") && !marked("001_probe_s1"));
}
