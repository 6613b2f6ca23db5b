//! The stress suite: every scene of `cases/stress/` with every collision method it admits
//! (`none`, `dem_exact`, `dem_probe`, `dsmc_ntc`; `trajectories` where particles flow in).
//! Each must finish with finite values, keep what its method keeps, never leave a
//! particle inside the obstacle, or stop with an error that says what is wrong and what
//! to change; never a panic, never a hang (each run is small: the whole suite takes
//! seconds). Each is run twice: stepped in this process for the physics checks, and by
//! `dusty run` for the exit code (0, 1 for a run that stops, 2 for bad input). Prints
//! the table of the closing note: `cargo test --release --test stress -- --nocapture`.

mod common;
use common::{dusty, root, scratch, write_case};
use std::time::Instant;

/// What a run must give.
enum Expect {
    /// Finishes; then the checks.
    Ok(&'static [Check]),
    /// Fails with an error containing these words, and `dusty run` exits with this code.
    Err(i32, &'static [&'static str]),
}

#[derive(Clone, Copy, Debug)]
enum Check {
    /// Total momentum kept to 1e-9 of sum m |v|.
    Momentum,
    /// Kinetic energy kept to 1e-9.
    Energy,
    /// Kinetic energy never grows.
    Dissipates,
    /// Every particle at rest with the gas (speed below 1e-9 of the start).
    AtRest,
    /// Exactly this many pair collisions.
    Pairs(u64),
    /// At least this many pair collisions.
    SomePairs(u64),
}

const DSMC: &str = "type = \"dsmc_ntc\"\nsampler = { type = \"bird\" }\ncell_size = \"0.1 mm\"\nmodel = { type = \"hard_sphere\", restitution = E }";
const DEM: &str = "type = \"dem_exact\"\nmodel = { type = \"hard_sphere\", restitution = E }";
const PROBE: &str =
    "type = \"dem_probe\"\nfactor = 8\nmodel = { type = \"hard_sphere\", restitution = E }";
const NONE: &str = "type = \"none\"";

fn table(t: &str, e: &str) -> String {
    t.replace('E', e)
}

/// The scene file with its `[collisions]` table (the last one) replaced.
fn with_collisions(scene: &str, collisions: &str) -> String {
    let text = std::fs::read_to_string(root(&format!("cases/stress/{scene}.toml"))).unwrap();
    let cut = text
        .find("\n[collisions]")
        .expect("the stress cases end with [collisions]");
    format!("{}\n[collisions]\n{collisions}\n", &text[..cut])
}

struct Outcome {
    result: String,
    events: u64,
    seconds: f64,
}

fn run(scene: &str, label: &str, collisions: &str, expect: &Expect) -> Outcome {
    let dir = scratch(&format!("stress_{scene}_{label}"));
    // the scene's data files sit beside it: copy them
    for e in std::fs::read_dir(root("cases/stress")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "csv") {
            std::fs::copy(&p, dir.join(p.file_name().unwrap())).unwrap();
        }
    }
    let path = write_case(&dir, "case.toml", &with_collisions(scene, collisions));
    let clock = Instant::now();
    let loaded = dusty::input::load(&path).unwrap();
    let opts = dusty::runner::RunOptions {
        out: Some(dir.join("out")),
        seed: None,
    };
    let outcome = (|| -> Result<dusty::sim::Simulation, dusty::error::Error> {
        let prepared = dusty::runner::prepare(loaded, &opts, false)?;
        let mut sim = dusty::sim::Simulation::new(prepared.scene)?;
        let mut last = sim.particles.totals(&sim.scene.species).kinetic_energy;
        while !sim.done() {
            sim.step()?;
            let ke = sim.particles.totals(&sim.scene.species).kinetic_energy;
            if matches!(expect, Expect::Ok(c) if c.iter().any(|c| matches!(c, Check::Dissipates))) {
                assert!(
                    ke <= last * (1.0 + 1e-12),
                    "{scene}/{label}: energy grew {last} -> {ke}"
                );
            }
            last = ke;
        }
        Ok(sim)
    })();
    let seconds = clock.elapsed().as_secs_f64();
    let name = format!("{scene} / {label}");
    // the same through the command line: its exit code
    let cli = dusty()
        .args([
            "run",
            path.to_str().unwrap(),
            "--out",
            dir.join("cli").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let want = match expect {
        Expect::Ok(_) => 0,
        Expect::Err(code, _) => *code,
    };
    let err = String::from_utf8_lossy(&cli.stderr);
    assert_eq!(cli.status.code(), Some(want), "{name}: dusty run: {err}");
    assert!(!err.contains("panicked"), "{name}: {err}");
    match (outcome, expect) {
        (Ok(sim), Expect::Ok(checks)) => {
            let p = &sim.particles;
            for k in 0..p.len() {
                assert!(
                    p.pos[k]
                        .iter()
                        .chain(p.vel[k].iter())
                        .all(|x| x.is_finite()),
                    "{name}: particle {k} not finite"
                );
            }
            if let Some(o) = &sim.scene.obstacle {
                for k in 0..p.len() {
                    let a = sim.scene.species.get(p.species[k]).radius;
                    let d = o.body.signed_distance(&p.pos[k]);
                    assert!(
                        d >= a * (1.0 - 1e-9),
                        "{name}: particle {k} inside the body ({d} < {a})"
                    );
                }
            }
            let t0 = sim.initial;
            let t1 = p.totals(&sim.scene.species);
            let scale: f64 = (0..p.len())
                .map(|k| sim.scene.species.get(p.species[k]).mass * p.vel[k].norm())
                .sum::<f64>()
                .max(t0.momentum.norm())
                * p.weight;
            for c in *checks {
                match c {
                    Check::Momentum => assert!(
                        (t1.momentum - t0.momentum).norm() <= 1e-9 * scale.max(f64::MIN_POSITIVE),
                        "{name}: momentum {:?} -> {:?}",
                        t0.momentum,
                        t1.momentum
                    ),
                    Check::Energy => assert!(
                        (t1.kinetic_energy / t0.kinetic_energy - 1.0).abs() < 1e-9,
                        "{name}: energy {} -> {}",
                        t0.kinetic_energy,
                        t1.kinetic_energy
                    ),
                    Check::Dissipates => assert!(t1.kinetic_energy <= t0.kinetic_energy),
                    Check::AtRest => {
                        let vmax = p.vel.iter().map(|v| v.norm()).fold(0.0, f64::max);
                        assert!(vmax < 3e-7, "{name}: {vmax} m/s left");
                    }
                    Check::Pairs(n) => assert_eq!(sim.counts.pair_collisions, *n, "{name}"),
                    Check::SomePairs(n) => {
                        assert!(
                            sim.counts.pair_collisions >= *n,
                            "{name}: {}",
                            sim.counts.pair_collisions
                        )
                    }
                }
            }
            Outcome {
                result: "ok".into(),
                events: sim.counts.pair_collisions + sim.counts.wall_collisions,
                seconds,
            }
        }
        (Err(e), Expect::Err(_, words)) => {
            let msg = e.to_string();
            for w in *words {
                assert!(msg.contains(w), "{name}: `{w}` missing from: {msg}");
            }
            Outcome {
                result: format!("error: {}", msg.chars().take(70).collect::<String>()),
                events: 0,
                seconds,
            }
        }
        (Ok(_), Expect::Err(_, words)) => {
            panic!("{name}: finished, expected an error with {words:?}")
        }
        (Err(e), Expect::Ok(_)) => panic!("{name}: failed: {e}"),
    }
}

#[test]
fn every_stress_scene_finishes_correctly_or_stops_with_a_clear_error() {
    use Check::*;
    let ok = |c: &'static [Check]| Expect::Ok(c);
    // a run that stops (exit code 1), bad input (exit code 2)
    let err = |w: &'static [&'static str]| Expect::Err(1, w);
    let bad = |w: &'static [&'static str]| Expect::Err(2, w);
    let one = "1.0";
    let cases: Vec<(&str, &str, String, Expect)> = vec![
        ("stiff_drag", "none", NONE.into(), ok(&[AtRest])),
        ("stiff_drag", "dsmc_ntc", table(DSMC, one), ok(&[AtRest])),
        ("stiff_drag", "dem_exact", table(DEM, one), err(&["shorten dt below"])),
        ("stiff_drag", "dem_probe", table(PROBE, one), err(&["shorten dt below"])),
        ("mach25", "none", format!("{NONE}\nfactor = 20000"), ok(&[])),
        ("mach25", "dsmc_ntc", "type = \"dsmc_ntc\"\nfactor = 20000\ncell_size = \"2 mm\"\nsampler = { type = \"bird\" }\nmodel = { type = \"hard_sphere\", restitution = 0.5 }".into(), ok(&[SomePairs(1)])),
        ("mach25", "dem_probe", "type = \"dem_probe\"\nfactor = 20000\nmodel = { type = \"hard_sphere\", restitution = 0.5 }".into(), ok(&[SomePairs(1)])),
        ("mach25", "trajectories", "type = \"trajectories\"\ngrid = [40, 40]".into(), ok(&[])),
        ("dense", "dem_exact", table(DEM, one), ok(&[Energy, Momentum, SomePairs(10_000)])),
        ("dense", "dem_probe F=8", table(PROBE, one), bad(&["above random close packing", "lower volume_fraction or the probe factor"])),
        ("dense", "none", NONE.into(), ok(&[Energy, Momentum])),
        ("dense", "dem_probe F=2", table(&PROBE.replace("factor = 8", "factor = 2"), one), ok(&[Energy, Momentum])),
        ("dense", "dsmc_ntc", table(DSMC, one), ok(&[Energy, Momentum])),
        ("inelastic_collapse", "dem_exact", "type = \"dem_exact\"\nmax_events = 200\nmodel = { type = \"hard_sphere\", restitution = 0.0 }".into(), err(&["a particle with more than max_events = 200 collisions in step 0", "inelastic collapse", "`tc`"])),
        ("inelastic_collapse", "dem_exact tc", "type = \"dem_exact\"\ntc = \"1 ns\"\nmodel = { type = \"hard_sphere\", restitution = 0.0 }".into(), ok(&[Momentum, Dissipates])),
        ("inelastic_collapse", "dsmc_ntc", table(DSMC, "0.0"), ok(&[Momentum, Dissipates])),
        ("inelastic_collapse", "dem_probe tc", "type = \"dem_probe\"\nfactor = 2\ntc = \"1 ns\"\nmodel = { type = \"hard_sphere\", restitution = 0.0 }".into(), ok(&[Momentum, Dissipates])),
        ("inelastic_collapse", "none", NONE.into(), ok(&[Momentum, Energy])),
        ("grazing", "dem_exact", table(DEM, one), ok(&[Pairs(0)])),
        ("grazing", "none", NONE.into(), ok(&[])),
        ("grazing", "dsmc_ntc", table(DSMC, one), ok(&[])),
        ("grazing", "dem_probe", table(PROBE, one), ok(&[])),
        ("coincident", "dem_exact", table(DEM, "0.5"), ok(&[Momentum, Pairs(1)])),
        ("coincident", "dsmc_ntc", table(DSMC, "0.5"), ok(&[Momentum])),
        ("coincident", "none", NONE.into(), ok(&[Momentum, Energy])),
        ("coincident", "dem_probe", table(PROBE, "0.5"), ok(&[Momentum])),
        ("huge_probe", "dem_probe", "type = \"dem_probe\"\nfactor = 1e4\nmodel = { type = \"hard_sphere\", restitution = 0.5 }".into(), err(&["contact distance", "lower the factor below"])),
        ("huge_probe", "dem_probe F=1000", "type = \"dem_probe\"\nfactor = 1000\nmodel = { type = \"hard_sphere\", restitution = 0.5 }".into(), ok(&[Momentum, Dissipates])),
        ("huge_probe", "none", NONE.into(), ok(&[Momentum, Energy])),
        ("huge_probe", "dem_exact", table(DEM, "0.5"), ok(&[Momentum, Dissipates])),
        ("huge_probe", "dsmc_ntc F=1000", "type = \"dsmc_ntc\"\nfactor = 1000\ncell_size = \"0.1 mm\"\nsampler = { type = \"bird\" }\nmodel = { type = \"hard_sphere\", restitution = 0.5 }".into(), ok(&[Momentum, Dissipates])),
        ("inside_obstacle", "dem_exact", table(DEM, one), bad(&["line 3 of inside.csv", "inside the obstacle", "move it"])),
        ("inside_obstacle", "dsmc_ntc", table(DSMC, one), bad(&["line 3 of inside.csv", "inside the obstacle"])),
        ("inside_obstacle", "none", NONE.into(), bad(&["line 3 of inside.csv", "inside the obstacle"])),
        ("inside_obstacle", "dem_probe", table(PROBE, one), bad(&["line 3 of inside.csv", "inside the obstacle"])),
        ("polydisperse", "dem_exact", table(DEM, one), ok(&[Energy, Momentum, SomePairs(1)])),
        ("polydisperse", "dsmc_ntc", table(DSMC, one), ok(&[Energy, Momentum, SomePairs(1)])),
        ("polydisperse", "dem_probe", table(PROBE, one), ok(&[Energy, Momentum])),
        ("polydisperse", "none", NONE.into(), ok(&[Energy, Momentum])),
        ("huge_dt", "dem_exact", table(DEM, one), err(&["shorten dt below"])),
        ("huge_dt", "dsmc_ntc", table(DSMC, one), ok(&[Energy, Momentum])),
        ("huge_dt", "none", NONE.into(), ok(&[Energy, Momentum])),
        ("huge_dt", "dem_probe", table(PROBE, one), err(&["shorten dt below"])),
        ("crowded_cell", "dsmc_ntc", "type = \"dsmc_ntc\"\ncells = [1, 1, 1]\nsampler = { type = \"bird\" }\nmodel = { type = \"hard_sphere\", restitution = 1.0 }".into(), ok(&[Energy, Momentum, SomePairs(1000)])),
        ("crowded_cell", "dem_exact", table(DEM, one), ok(&[Energy, Momentum])),
        ("crowded_cell", "dem_probe", table(PROBE, one), ok(&[Energy, Momentum])),
        ("crowded_cell", "none", NONE.into(), ok(&[Energy, Momentum])),
    ];
    // every scene of cases/stress is in the table
    let mut scenes: Vec<String> = std::fs::read_dir(root("cases/stress"))
        .unwrap()
        .filter_map(|e| {
            let n = e.unwrap().file_name().to_string_lossy().into_owned();
            n.strip_suffix(".toml").map(String::from)
        })
        .collect();
    scenes.sort();
    // every scene of cases/stress is run with every method it admits
    for s in &scenes {
        let mut methods = vec!["none", "dem_exact", "dem_probe", "dsmc_ntc"];
        if s == "mach25" {
            // the inflow scene: full-scale DEM of it (F = 1, millions of particles in the
            // box) is the size of the full-scale reference, not a stress scene
            methods = vec!["none", "dem_probe", "dsmc_ntc", "trajectories"];
        }
        for m in methods {
            assert!(
                cases
                    .iter()
                    .any(|c| c.0 == s && c.1.split(' ').next() == Some(m)),
                "stress scene {s} is not run with {m}"
            );
        }
    }
    println!("| scene | method | result | events | time (s) |\n|---|---|---|---|---|");
    for (scene, label, collisions, expect) in &cases {
        let o = run(scene, label, collisions, expect);
        println!(
            "| {scene} | {label} | {} | {} | {:.3} |",
            o.result, o.events, o.seconds
        );
    }
}
