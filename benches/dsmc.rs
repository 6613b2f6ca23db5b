//! NTC DSMC throughput: the elastic hard-sphere gas in a periodic box, 20 particles per
//! cell, about 0.15 collision attempts per particle and step, 1e5, 1e6 and 4e6 particles,
//! on one and two threads: particle-steps per second per core, collisions per second,
//! bytes per particle (held between steps, and `peak B`: with the transient rings and side
//! table of the reorderings of the store, one field a thread), the 2-thread speed-up, and the
//! per-particle cost against 1e5.
//!
//! The gas: 10 um spheres at volume fraction 0.004, so that the mean free path is 3 cells
//! (Bird's guideline: cells no larger than a third of it) and a particle moves about 0.4
//! of a cell per step.
//!
//! `cargo bench --bench dsmc` (`-- --quick`: 1e5 and 1e6 only; `-- --sizes 1e6,4e6
//! --threads 1` for chosen rows; `--sort-every K`, `--reorder-memory B` override the
//! engine's defaults). Medians of 7 timed blocks per thread count (8 steps at
//! 1e6 particles and above, 16 at 5e5, 64 at 1e5), the blocks of one and two threads
//! taken in turn on the same run. `speedup` is the ratio of the medians; `quickest`, of
//! the quickest blocks: the speed-up the code has where nothing else shares the machine
//! (the second core of this one is shared with other tenants, and its slow spells hit
//! only the two-thread blocks).

mod common;
use common::{list_arg, median, reset_peak, resident};

use dusty::sim::Simulation;
use std::time::Instant;

fn build(n: f64, steps: u64) -> Simulation {
    // 10 um particles at volume fraction 0.004 (n = 7.6e12 m^-3); cells of 20 particles
    let (d, v, phi) = (1e-5, 100.0, 0.004);
    let n_dens = phi * 6.0 / (std::f64::consts::PI * d * d * d);
    let cells_per_axis = (n / 20.0).cbrt().round();
    let w = (20.0 / n_dens).cbrt();
    let l = cells_per_axis * w;
    // attempts per particle = 0.5 (N_c - 1) (sigma g)_max dt / V_c with (sigma g)_max about
    // pi d^2 * 2.6 v once the velocities have relaxed
    let sgmax = std::f64::consts::PI * d * d * 2.6 * v;
    let dt = 0.15 * w * w * w / (0.5 * 19.0 * sgmax);
    let c = cells_per_axis as u32;
    // `--sort-every K` overrides the engine's default
    let sort_every =
        list_arg("--sort-every").map_or(String::new(), |k| format!("sort_every = {}", k[0]));
    // `--reorder-memory B` (bytes a particle) likewise
    let reorder = list_arg("--reorder-memory")
        .map_or(String::new(), |b| format!("reorder_memory = {:e}", b[0]));
    let b = common::boxes::PeriodicBox {
        size: l,
        diameter: d,
        phi,
        speed: v,
        dt,
        steps,
        every: 1_000_000,
    };
    let collisions = format!(
        "type = \"dsmc_ntc\"\nsampler = {{ type = \"bird\" }}\n\
         model = {{ type = \"hard_sphere\", restitution = 1.0 }}\ncells = [{c}, {c}, {c}]\n\
         {sort_every}\n{reorder}"
    );
    let text = b.case(&collisions, "[[diagnostics]]\ntype = \"energy\"");
    common::simulation(&text, "dsmc")
}

/// Timed blocks per thread count (the figures are their medians).
const REPS: usize = 7;

fn main() {
    dusty::init();
    let quick = std::env::args().any(|a| a == "--quick");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "dsmc: elastic periodic box, 20 particles per cell, bird sampler ({cores} cores); medians of {REPS} alternating blocks"
    );
    println!(
        "{:>9} {:>7} {:>14} {:>16} {:>11} {:>11} {:>8} {:>7} {:>8} {:>9} {:>7}",
        "particles",
        "threads",
        "attempts/part",
        "part-steps/s/core",
        "coll/s",
        "ns/part-step",
        "B/part",
        "peak B",
        "speedup",
        "quickest",
        "growth"
    );
    let sizes = list_arg("--sizes").unwrap_or(if quick {
        vec![1e5, 1e6]
    } else {
        vec![1e5, 1e6, 4e6]
    });
    let thread_counts: Vec<usize> = list_arg("--threads")
        .map(|t| t.iter().map(|&x| x as usize).collect())
        .unwrap_or(vec![1, 2]);
    let pools: Vec<rayon::ThreadPool> = thread_counts
        .iter()
        .map(|&t| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .unwrap()
        })
        .collect();
    let mut base = 0.0;
    for &n in &sizes {
        // one run; timed blocks of whole reordering cycles (8 steps, up to 64 for the
        // shorter steps of smaller runs) alternate between the thread counts, so that a
        // slow spell of the shared machine hits them alike
        let warm = 8;
        let timed = 8 * (1e6 / n).round().clamp(1.0, 8.0) as usize;
        // resident memory: the set-up's peak, then the stepping's peak and what is held
        reset_peak();
        let (before, _) = resident();
        let mut sim = build(n, (warm + REPS * timed * pools.len()) as u64);
        let (_, setup_peak) = resident();
        reset_peak();
        pools[0].install(|| {
            for _ in 0..warm {
                sim.step().unwrap();
            }
        });
        let mut per = vec![Vec::new(); pools.len()];
        let mut cps = vec![Vec::new(); pools.len()];
        let mut att = vec![Vec::new(); pools.len()];
        // each block holds a reordering; its buffers depend on the thread count
        let mut peak = vec![0usize; pools.len()];
        for _ in 0..REPS {
            for (k, pool) in pools.iter().enumerate() {
                pool.install(|| {
                    let c0 = sim.counts.pair_collisions;
                    let a0 = sim.work.counts().pair_tests;
                    let t = Instant::now();
                    for _ in 0..timed {
                        sim.step().unwrap();
                    }
                    let s = t.elapsed().as_secs_f64();
                    let np = sim.particles.len() as f64 * timed as f64;
                    per[k].push(s / np);
                    cps[k].push((sim.counts.pair_collisions - c0) as f64 / s);
                    att[k].push((sim.work.counts().pair_tests - a0) as f64 / np);
                    peak[k] = peak[k].max(sim.peak_bytes());
                });
            }
        }
        let (held, step_peak) = resident();
        let np = sim.particles.len() as f64;
        println!(
            "{:>9} resident bytes a particle: set-up peak {:.1}, stepping peak {:.1}, held {:.1} (the store's own count {:.1})",
            sim.particles.len(),
            (setup_peak - before) / np,
            (step_peak - before) / np,
            (held - before) / np,
            sim.memory_bytes() as f64 / np
        );
        let (mut one_thread, mut one_quickest) = (f64::NAN, f64::NAN);
        for (k, &threads) in thread_counts.iter().enumerate() {
            let ns = median(per[k].clone()) * 1e9;
            let quickest = per[k].iter().copied().fold(f64::INFINITY, f64::min) * 1e9;
            if threads == 1 {
                one_thread = ns;
                one_quickest = quickest;
                if base == 0.0 {
                    base = ns;
                }
            }
            println!(
                "{:>9} {:>7} {:>14.3} {:>16.3e} {:>11.3e} {:>11.2} {:>8.1} {:>7.1} {:>8.2} {:>9.2} {:>7}",
                sim.particles.len(),
                threads,
                median(att[k].clone()),
                1e9 / (ns * threads as f64),
                median(cps[k].clone()),
                ns,
                sim.memory_bytes() as f64 / sim.particles.len() as f64,
                peak[k] as f64 / sim.particles.len() as f64,
                one_thread / ns,
                one_quickest / quickest,
                if threads == 1 {
                    format!("{:.2}", ns / base)
                } else {
                    "-".into()
                }
            );
        }
    }
}
