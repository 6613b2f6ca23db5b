//! Fuzzing of every reader of user input: case files (parsed, then resolved and built as
//! `dusty check` does), sweep files, STL and OBJ meshes, CSV and VTK gas fields, and
//! particle files; and of the run itself: small cases, mutated, built and stepped to
//! their end.
//! Each target starts from valid seed inputs and mutates them at random (byte flips,
//! insertions, deletions, splices of its own text, numbers swapped for extreme ones); any
//! input must give a value or an error, never a panic.
//!
//! Each target tries a fixed number of mutated inputs, the same ones on every machine
//! however busy or slow (`DUSTY_FUZZ_INPUTS` scales them, default 1), and then goes on
//! for whatever is left of `DUSTY_FUZZ_SECONDS` (default 2 s, counted from after the
//! seeds), so a fast machine tries more but a slow one never fewer; a long run:
//! `DUSTY_FUZZ_SECONDS=600 cargo test --release --test fuzz -- --nocapture --test-threads 1`.
//! Regressions found by fuzzing are named after what they found, at the end.

mod common;
use common::root;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

const EXTREMES: &[&str] = &[
    "0",
    "-0",
    "-1",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "inf",
    "-inf",
    "18446744073709551616",
    "\"\"",
    "\"1 um\"",
    "\"-3 mm\"",
    "\"1e999 m\"",
    "[]",
    "{}",
    "true",
    "4294967296",
    "0.64",
    "\"NaN K\"",
];

/// The scale of every target's count of mutated inputs (`DUSTY_FUZZ_INPUTS`, default 1).
fn input_scale() -> f64 {
    std::env::var("DUSTY_FUZZ_INPUTS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1.0)
}

fn budget() -> Duration {
    let s: f64 = std::env::var("DUSTY_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2.0);
    Duration::from_secs_f64(s)
}

fn mutate(rng: &mut Xoshiro256PlusPlus, seed: &[u8]) -> Vec<u8> {
    let mut v = seed.to_vec();
    for _ in 0..rng.random_range(1..6) {
        let n = v.len().max(1);
        match rng.random_range(0..6) {
            0 if !v.is_empty() => {
                let k = rng.random_range(0..v.len());
                v[k] ^= 1 << rng.random_range(0..8);
            }
            1 => {
                let k = rng.random_range(0..=v.len());
                v.insert(k, rng.random());
            }
            2 if !v.is_empty() => {
                let k = rng.random_range(0..v.len());
                let len = rng.random_range(1..=16.min(v.len() - k));
                v.drain(k..k + len);
            }
            3 => {
                // splice a piece of the seed somewhere else
                let a = rng.random_range(0..n.min(seed.len().max(1)));
                let b = (a + rng.random_range(1..64)).min(seed.len());
                let k = rng.random_range(0..=v.len());
                let piece = seed.get(a..b).unwrap_or(&[]).to_vec();
                v.splice(k..k, piece);
            }
            _ => {
                // replace a number by an extreme value
                let text = String::from_utf8_lossy(&v).into_owned();
                let starts: Vec<usize> = text
                    .char_indices()
                    .filter(|&(i, c)| {
                        c.is_ascii_digit()
                            && (i == 0 || !text.as_bytes()[i - 1].is_ascii_alphanumeric())
                    })
                    .map(|(i, _)| i)
                    .collect();
                if starts.is_empty() {
                    continue;
                }
                let i = starts[rng.random_range(0..starts.len())];
                let end = text[i..]
                    .find(|c: char| {
                        !(c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '+')
                    })
                    .map_or(text.len(), |e| i + e);
                let x = EXTREMES[rng.random_range(0..EXTREMES.len())];
                v = format!("{}{x}{}", &text[..i], &text[end..]).into_bytes();
            }
        }
    }
    v
}

/// Runs `target` on the seeds, then on `min_inputs` mutations of them (times
/// [`input_scale`]) and on more for what is left of the time budget; panics with the input
/// that made it panic. The inputs are drawn from a stream keyed by the target's name, so
/// the first `min_inputs` are the same on every machine. Returns the number of mutated
/// inputs tried.
fn fuzz(name: &str, seeds: &[Vec<u8>], min_inputs: u64, target: &dyn Fn(&[u8])) -> u64 {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(name.len() as u64 * 7919);
    let mut n = 0u64;
    // the seeds themselves first, outside the budget
    for s in seeds {
        target(s);
    }
    let clock = Instant::now();
    let min_inputs = (min_inputs as f64 * input_scale()).ceil() as u64;
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let mut found = None;
    while n < min_inputs || clock.elapsed() < budget() {
        let s = &seeds[rng.random_range(0..seeds.len())];
        let input = mutate(&mut rng, s);
        n += 1;
        if catch_unwind(AssertUnwindSafe(|| target(&input))).is_err() {
            found = Some(input);
            break;
        }
    }
    std::panic::set_hook(hook);
    if let Some(input) = found {
        let path = std::env::temp_dir().join(format!("dusty_fuzz_{name}.bin"));
        std::fs::write(&path, &input).unwrap();
        // run again with the hook in place, to show the panic
        println!("{name}: panic on input saved to {}", path.display());
        target(&input);
    }
    println!(
        "fuzz {name}: {n} inputs in {:.1} s, no panic",
        clock.elapsed().as_secs_f64()
    );
    assert!(n >= min_inputs, "{name}: {n} of {min_inputs} inputs");
    n
}

fn read(rel: &str) -> Vec<u8> {
    std::fs::read(root(rel)).unwrap()
}

#[test]
fn case_files() {
    let mut seeds = Vec::new();
    for dir in ["cases", "tests/inputs/good", "tests/inputs/bad"] {
        for e in std::fs::read_dir(root(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                seeds.push(std::fs::read(&p).unwrap());
            }
        }
    }
    let dir = common::scratch("fuzz_case");
    // the files the cases name, beside them
    for f in ["tests/inputs/good/flow_axi.csv", "cases/stress/grazing.csv"] {
        let p = root(f);
        std::fs::copy(&p, dir.join(p.file_name().unwrap())).unwrap();
    }
    let case_dir = dir.clone();
    let n = fuzz("case_files", &seeds, 300, &move |bytes| {
        let Ok(text) = std::str::from_utf8(bytes) else {
            return;
        };
        let Ok(case) = dusty::input::parse(text, "fuzz.toml") else {
            return;
        };
        let loaded = dusty::input::LoadedCase {
            case,
            path: case_dir.join("fuzz.toml"),
            text: text.to_string(),
        };
        let _ = dusty::runner::prepare(loaded, &dusty::runner::RunOptions::default(), true);
    });
    assert!(n > 0);
}

/// Small cases run to their end (at most 40 steps, 20000 particles): the ready-made box
/// cases in a box of 0.3 mm (256 particles where they had 32000), and the sphere cases in a
/// slab of 6 mm by 2 cm by 2 cm before the body (14 particles a step at F = 1000, at the
/// body after about 11 steps), the wedges 6 mm long and 5 mm about the axis, and 20 x 20
/// discrete trajectories; every collision method,
/// wall, force and diagnostic they name is stepped with mutated parameters. The Euler
/// cases are left out (their gas solve takes seconds), and the sweeps (not run cases).
/// The stress scenes of `cases/stress` join them as they are.
#[test]
fn runs() {
    let mut seeds = Vec::new();
    for e in std::fs::read_dir(root("cases")).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if p.extension().is_none_or(|x| x != "toml")
            || name.contains("euler")
            || name.starts_with("sweep")
        {
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap();
        let small = if text.contains("periodic_box") {
            text.replace("\"1.5 mm\"", "\"0.3 mm\"")
        } else {
            text.replace(
                "min = [\"-4 cm\", \"-4 cm\", \"-4 cm\"]",
                "min = [\"-3.2 cm\", \"-1 cm\", \"-1 cm\"]",
            )
            .replace(
                "max = [\"2 cm\", \"4 cm\", \"4 cm\"]",
                "max = [\"-2.6 cm\", \"1 cm\", \"1 cm\"]",
            )
            // the wedges likewise: 6 mm before the body, 5 mm from the axis
            .replace(
                "x = [\"-4 cm\", \"2 cm\"]",
                "x = [\"-3.2 cm\", \"-2.6 cm\"]",
            )
            .replace("radius = \"4 cm\"", "radius = \"0.5 cm\"")
            .replace("grid = [200, 200]", "grid = [20, 20]")
            .replace("start = \"110 us\"", "start = \"1 us\"")
        };
        if small != text {
            seeds.push(small.into_bytes());
        }
    }
    assert!(seeds.len() >= 15, "{} seeds", seeds.len());
    let ready_made = seeds.len();
    // and the stress scenes as they are (20 steps or so), with the particle files they
    // name copied beside the case; three of them stop with an error by design
    let dir = common::scratch("fuzz_runs");
    let mut stops = Vec::new();
    for e in std::fs::read_dir(root("cases/stress")).unwrap() {
        let p = e.unwrap().path();
        match p.extension().and_then(|x| x.to_str()) {
            Some("toml") => {
                let name = p.file_stem().unwrap().to_string_lossy().into_owned();
                stops.push(["huge_dt", "huge_probe", "inside_obstacle"].contains(&name.as_str()));
                seeds.push(std::fs::read(&p).unwrap());
            }
            Some("csv") => {
                std::fs::copy(&p, dir.join(p.file_name().unwrap())).unwrap();
            }
            _ => {}
        }
    }
    assert!(stops.iter().filter(|&&s| !s).count() >= 8);
    // parsed, capped (40 steps, 20000 particles), built and run; None where it does not
    // parse
    let run = move |bytes: &[u8]| -> Option<Result<(), dusty::error::Error>> {
        let text = std::str::from_utf8(bytes).ok()?;
        let mut case = dusty::input::parse(text, "fuzz.toml").ok()?;
        case.run.steps = case.run.steps.min(40);
        case.run.max_particles = case.run.max_particles.min(20_000);
        let loaded = dusty::input::LoadedCase {
            case,
            path: dir.join("fuzz.toml"),
            text: text.to_string(),
        };
        let opts = dusty::runner::RunOptions {
            out: Some(dir.join("out")),
            seed: None,
        };
        Some(dusty::runner::prepare(loaded, &opts, false).and_then(|p| {
            let control = dusty::runner::RunControl {
                force: true,
                ..Default::default()
            };
            dusty::runner::run_with(p, &control, &mut |_, _| {}).map(|_| ())
        }))
    };
    // the seeds themselves run to their end (the mutations start from working scenes), or
    // stop with an error where they are made to
    for (k, s) in seeds.iter().enumerate() {
        let first = String::from_utf8_lossy(s)
            .lines()
            .next()
            .unwrap_or("")
            .to_string();
        let stops = k >= ready_made && stops[k - ready_made];
        match (run(s), stops) {
            (Some(Ok(())), false) | (Some(Err(_)), true) => {}
            (Some(Ok(())), true) => panic!("the seed `{first}` runs, but should stop"),
            (Some(Err(e)), false) => panic!("the seed `{first}` fails: {e}"),
            (None, _) => panic!("the seed `{first}` does not parse"),
        }
    }
    let n = fuzz("runs", &seeds, 40, &|bytes| {
        let _ = run(bytes);
    });
    assert!(n > 0);
}

/// Sweep files (`dusty check` on them: every run of the sweep resolved and built, none
/// run), with the ready-made cases they name beside them.
#[test]
fn sweep_files() {
    let dir = common::scratch("fuzz_sweeps");
    let mut seeds = Vec::new();
    for e in std::fs::read_dir(root("cases")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            std::fs::copy(&p, dir.join(p.file_name().unwrap())).unwrap();
            if p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("sweep")
            {
                seeds.push(std::fs::read(&p).unwrap());
            }
        }
    }
    assert!(seeds.len() >= 2);
    let file = dir.join("fuzz_sweep.toml");
    let n = fuzz("sweep_files", &seeds, 100, &|bytes| {
        std::fs::write(&file, bytes).unwrap();
        let _ = dusty::sweep::check(&file);
    });
    assert!(n > 0);
}

#[test]
fn meshes() {
    use dusty::plugins::obstacles::mesh_io::{parse_obj, parse_stl};
    let cube_obj = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\nf 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n".to_vec();
    let tet_stl = b"solid t\nfacet normal 0 0 -1\nouter loop\nvertex 0 0 0\nvertex 0 1 0\nvertex 1 0 0\nendloop\nendfacet\nfacet normal 0 -1 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 0 1\nendloop\nendfacet\nfacet normal -1 0 0\nouter loop\nvertex 0 0 0\nvertex 0 0 1\nvertex 0 1 0\nendloop\nendfacet\nfacet normal 1 1 1\nouter loop\nvertex 1 0 0\nvertex 0 1 0\nvertex 0 0 1\nendloop\nendfacet\nendsolid t\n".to_vec();
    // a binary STL of the same tetrahedron
    let mut bin = vec![0u8; 80];
    bin.extend(4u32.to_le_bytes());
    let tris = [
        [[0.0f32, 0., 0.], [0., 1., 0.], [1., 0., 0.]],
        [[0., 0., 0.], [1., 0., 0.], [0., 0., 1.]],
        [[0., 0., 0.], [0., 0., 1.], [0., 1., 0.]],
        [[1., 0., 0.], [0., 1., 0.], [0., 0., 1.]],
    ];
    for t in tris {
        bin.extend([0u8; 12]);
        for v in t {
            for c in v {
                bin.extend(c.to_le_bytes());
            }
        }
        bin.extend([0u8; 2]);
    }
    let n = fuzz("meshes", &[cube_obj, tet_stl, bin], 2000, &|bytes| {
        let _ = parse_obj(bytes);
        let _ = parse_stl(bytes);
    });
    assert!(n > 0);
}

#[test]
fn gas_fields() {
    use dusty::plugins::gas::grid_io::{Geometry, parse_csv, parse_vtk};
    let mut csv = String::from("x,r,u,v,rho,p,T\n");
    for i in 0..4 {
        for j in 0..3 {
            csv += &format!(
                "{},{},{},0,0.4,26000,223\n",
                i as f64 * 0.01,
                j as f64 * 0.01,
                1800 - 100 * i
            );
        }
    }
    let vtk = "# vtk DataFile Version 3.0\nflow\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nORIGIN 0 0 0\nSPACING 1 1 1\nPOINT_DATA 8\nSCALARS rho double 1\nLOOKUP_TABLE default\n1 1 1 1 1 1 1 1\nSCALARS p double 1\nLOOKUP_TABLE default\n1e5 1e5 1e5 1e5 1e5 1e5 1e5 1e5\nSCALARS T double 1\nLOOKUP_TABLE default\n300 300 300 300 300 300 300 300\nVECTORS velocity double\n1 0 0 1 0 0 1 0 0 1 0 0 1 0 0 1 0 0 1 0 0 1 0 0\n";
    let seeds = vec![
        csv.into_bytes(),
        vtk.as_bytes().to_vec(),
        read("tests/inputs/good/flow_axi.csv"),
    ];
    let n = fuzz("gas_fields", &seeds, 1000, &|bytes| {
        let text = String::from_utf8_lossy(bytes);
        for g in [Geometry::ThreeD, Geometry::Axisymmetric] {
            let _ = parse_csv(&text, g);
            let _ = parse_vtk(&text, g);
        }
    });
    assert!(n > 0);
}

#[test]
fn particle_files() {
    let seeds = vec![
        read("cases/stress/grazing.csv"),
        read("cases/stress/coincident.csv"),
    ];
    let n = fuzz("particle_files", &seeds, 2000, &|bytes| {
        let _ = dusty::input::parse_particles(&String::from_utf8_lossy(bytes), "fuzz.csv");
    });
    assert!(n > 0);
}

/// Found by `gas_fields`: a VTK header with DIMENSIONS 4096 x 4096 x 256 and a handful
/// of values made the reader allocate 32 GiB for the nodes and abort the process.
#[test]
fn a_vtk_header_promising_huge_dimensions_is_an_error_not_an_allocation() {
    use dusty::plugins::gas::grid_io::{Geometry, parse_vtk};
    let text = "# vtk DataFile Version 3.0\nflow\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 4096 4096 256\nORIGIN 0 0 0\nSPACING 1 1 1\nPOINT_DATA 8\n";
    let e = parse_vtk(text, Geometry::ThreeD).unwrap_err();
    assert!(e.contains("promise more nodes than the"), "{e}");
    let text = "# vtk DataFile Version 3.0\nflow\nASCII\nDATASET RECTILINEAR_GRID\nDIMENSIONS 2 1 1\nX_COORDINATES 99999999999 double\n0 1\n";
    let e = parse_vtk(text, Geometry::ThreeD).unwrap_err();
    assert!(e.contains("values"), "{e}");
}

/// Checkpoints: a real one (a small DEM box stopped after step 12 of 20, with the
/// concentration diagnostic), mutated and resumed. Half the inputs are mutated whole and
/// must be refused (the header's hash), never resumed; the other half are mutated in
/// their JSON body and sealed again with a correct hash, so that the checks behind it
/// (every array against the case) are what is fuzzed. None may panic.
#[test]
fn checkpoints() {
    use std::sync::atomic::{AtomicBool, Ordering};
    dusty::init();
    let dir = common::scratch("fuzz_checkpoints");
    // common::DEM_BOX made smaller: about 500 particles, 20 steps
    let case = common::DEM_BOX
        .replace("\"0.5 mm\"", "\"0.3 mm\"")
        .replace("steps = 100", "steps = 20")
        .replace("cells = [4, 4, 4]", "cells = [3, 3, 3]");
    assert!(case.contains("0.3 mm") && case.contains("steps = 20"));
    let path = common::write_case(&dir, "box.toml", &case);
    let out = dir.join("out");
    let prepared = common::prepared(&path, &out);
    let flag = AtomicBool::new(false);
    let control = dusty::runner::RunControl {
        stop: Some(&flag),
        ..Default::default()
    };
    let stopped = dusty::runner::run_with(prepared, &control, &mut |s, _| {
        if s == 12 {
            flag.store(true, Ordering::SeqCst);
        }
    });
    assert!(stopped.is_err());
    let good = std::fs::read(out.join("checkpoint.json")).unwrap();
    let nl = good.iter().position(|&b| b == b'\n').unwrap();
    let body = good[nl + 1..].to_vec();
    let case_toml = std::fs::read_to_string(out.join("case.toml")).unwrap();
    let resume = |bytes: &[u8]| -> Result<(), String> {
        let c = dusty::checkpoint::decode(bytes)?;
        c.check_origin(&case_toml)?;
        let loaded = dusty::input::load(&out.join("case.toml")).map_err(|e| e.to_string())?;
        let opts = dusty::runner::RunOptions::default();
        let prepared = dusty::runner::prepare(loaded, &opts, false).map_err(|e| e.to_string())?;
        let mut sim = dusty::sim::Simulation::new(prepared.scene).map_err(|e| e.to_string())?;
        sim.restore(&c)?;
        while !sim.done() {
            sim.step().map_err(|e| e.to_string())?;
        }
        Ok(())
    };
    resume(&good).expect("the real checkpoint resumes");
    let count = std::cell::Cell::new(0u64);
    let n = fuzz("checkpoints", std::slice::from_ref(&body), 60, &|bytes| {
        let k = count.get();
        count.set(k + 1);
        if k % 2 == 0 {
            // the whole file mutated: refused unless unchanged
            let mut whole = good[..nl + 1].to_vec();
            whole.extend_from_slice(bytes);
            let r = resume(&whole);
            assert!(
                bytes == body.as_slice() || r.is_err(),
                "a damaged checkpoint resumed"
            );
        } else {
            let _ = resume(&dusty::checkpoint::seal(bytes));
        }
    });
    assert!(n > 0);
}
