//! Event-driven DEM throughput: the elastic hard-sphere gas in a periodic box at volume
//! fractions 0.05 and 0.26, with 1e4, 1e5 and 1e6 particles, on one thread.
//!
//! `cargo bench --bench dem` (`-- --quick` stops at 1e5 particles; `-- --sizes 1e5 --phi
//! 0.05 --travel 0.5` for chosen rows; `-- --threads 2` on two threads, where the first
//! pass of each step runs on both and collisions a second are no longer per core;
//! `-- --threads 2 --batches` with the events in speculative batches). For
//! each case: the
//! step dt (as the mean travel per step over the diameter), collisions per second, ns per
//! collision, bytes per particle at the step's peak (store, paths, DEM working memory and the
//! reordering's ring and side table), and the cost
//! growth per collision from 1e4 particles. Medians of 5 timed runs of a few steps, after
//! warm-up steps that let the velocities relax from equal speeds.
//!
//! `-- --regions` times nothing: it records a few steps' events and schedules them over
//! decompositions of the box into regions under the dependences between regions
//! (`dusty::event_loop::regions`, docs/theory.md section 13).

mod common;
use common::{list_arg, median, reset_peak, resident};

use dusty::sim::Simulation;
use std::time::Instant;

fn build(phi: f64, n: f64, travel: f64, steps: u64) -> Simulation {
    let (d, v) = (1e-5, 100.0);
    let vol = n * std::f64::consts::PI * d * d * d / 6.0 / phi;
    let l = vol.cbrt();
    let dt = travel * d / v;
    let b = common::boxes::PeriodicBox {
        size: l,
        diameter: d,
        phi,
        speed: v,
        dt,
        steps,
        every: 1_000_000,
    };
    let collisions = "type = \"dem_exact\"\nmodel = { type = \"hard_sphere\", restitution = 1.0 }";
    let text = b.case(collisions, "[[diagnostics]]\ntype = \"energy\"");
    common::simulation(&text, "dem")
}

fn main() {
    dusty::init();
    let quick = std::env::args().any(|a| a == "--quick");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    // one thread unless asked: the figures are per core (with more, the first
    // pass of each step runs on all of them; the events on one)
    let threads = list_arg("--threads").map_or(1, |t| (t[0] as usize).max(1));
    // the event phase in speculative batches on several threads (off by default)
    let batches = std::env::args().any(|a| a == "--batches");
    dusty::event_loop::set_speculative_batches(batches);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    println!(
        "dem: elastic periodic box, {threads} thread(s) ({cores} cores on the machine){}; medians of 5",
        if batches {
            ", events in speculative batches"
        } else {
            ""
        }
    );
    println!(
        "{:>6} {:>9} {:>7} {:>12} {:>10} {:>10} {:>8} {:>7}",
        "phi", "particles", "travel", "coll/step", "coll/s", "ns/coll", "B/part", "growth"
    );
    let sizes = list_arg("--sizes").unwrap_or(if quick {
        vec![1e4, 1e5]
    } else {
        vec![1e4, 1e5, 1e6]
    });
    let mut cases = vec![(0.05, 1.0), (0.26, 0.15)];
    if let Some(phi) = list_arg("--phi") {
        cases.retain(|c| phi.contains(&c.0));
    }
    if let Some(t) = list_arg("--travel") {
        cases = cases.iter().map(|c| (c.0, t[0])).collect();
    }
    if std::env::args().any(|a| a == "--regions") {
        for (phi, travel) in cases {
            for &n in &sizes {
                pool.install(|| regions(phi, n, travel));
            }
        }
        return;
    }
    for (phi, travel) in cases {
        let mut base = 0.0;
        for &n in &sizes {
            pool.install(|| {
                let warm = 10;
                let timed = if n >= 1e6 { 3 } else { 10 };
                // resident memory: the set-up's peak, then the stepping's peak and what is
                // held, beside the engine's own count
                reset_peak();
                let (before, _) = resident();
                let mut sim = build(phi, n, travel, warm + 5 * timed);
                let (_, setup_peak) = resident();
                reset_peak();
                for _ in 0..warm {
                    sim.step().unwrap();
                }
                let mut per = Vec::new();
                let mut cps = Vec::new();
                let mut coll_per_step = Vec::new();
                for _ in 0..5 {
                    let c0 = sim.counts.pair_collisions;
                    let t = Instant::now();
                    for _ in 0..timed {
                        sim.step().unwrap();
                    }
                    let s = t.elapsed().as_secs_f64();
                    let c = (sim.counts.pair_collisions - c0) as f64;
                    per.push(s / c);
                    cps.push(c / s);
                    coll_per_step.push(c / timed as f64);
                }
                let (held, step_peak) = resident();
                let np = sim.particles.len() as f64;
                println!(
                    "{:>6} {:>9} resident bytes a particle: set-up peak {:.1}, stepping peak {:.1}, held {:.1}",
                    phi,
                    sim.particles.len(),
                    (setup_peak - before) / np,
                    (step_peak - before) / np,
                    (held - before) / np
                );
                let ns = median(per) * 1e9;
                if base == 0.0 {
                    base = ns;
                }
                println!(
                    "{:>6} {:>9} {:>7} {:>12.0} {:>10.3e} {:>10.1} {:>8.0} {:>7.2}",
                    phi,
                    sim.particles.len(),
                    travel,
                    median(coll_per_step),
                    median(cps),
                    ns,
                    sim.peak_bytes() as f64 / sim.particles.len() as f64,
                    ns / base
                );
            });
        }
    }
}

/// The event loop behind the simulation's detector.
fn engine(sim: &mut Simulation) -> &mut dusty::event_loop::Dem {
    let det: &mut dyn std::any::Any = sim.scene.detector.as_mut();
    det.downcast_mut().expect("dem_exact runs the event loop")
}

/// The decompositions of the study: regions per axis.
const BLOCKS: [[usize; 3]; 9] = [
    [1, 1, 1],
    [2, 1, 1],
    [2, 2, 1],
    [2, 2, 2],
    [4, 1, 1],
    [4, 2, 2],
    [16, 1, 1],
    [4, 4, 4],
    [8, 4, 4],
];

/// `--regions`: records the events of a few steps after the warm-up and schedules them
/// under the dependences of `dusty::event_loop::regions` for several decompositions:
/// the events that wait on another region (boundary), belong to two (shared) or have a
/// big particle, the busiest region's events over the mean, the speed-up of the event
/// phase on 2, 16 and 64 threads and on one thread a region (no cost for the waiting
/// itself), and the whole step's speed-up on 2 threads if all but the events halved.
fn regions(phi: f64, n: f64, travel: f64) {
    use dusty::event_loop::regions::schedule;
    let (warm, recorded) = (10, if n >= 1e6 { 2 } else { 5 });
    let mut sim = build(phi, n, travel, warm + recorded);
    for _ in 0..warm {
        sim.step().unwrap();
    }
    engine(&mut sim).record_events();
    for _ in 0..recorded {
        sim.step().unwrap();
    }
    let steps = engine(&mut sim).take_events();
    let (before, events): (f64, f64) = steps
        .iter()
        .fold((0.0, 0.0), |(a, b), s| (a + s.seconds[0], b + s.seconds[1]));
    let f = events / (before + events);
    let s0 = &steps[0];
    let cells = std::array::from_fn::<_, 3, _>(|k| (s0.length[k] / s0.cell[k]).round());
    println!(
        "phi {phi}, {} particles, {recorded} steps: grid {:?} cells, events {:.0} % of the step on one thread",
        sim.particles.len(),
        cells,
        100.0 * f
    );
    println!(
        "{:>8} {:>7} {:>9} {:>8} {:>7} {:>7} {:>7} | {:>6} {:>6} {:>6} {:>6} | {:>7}",
        "blocks",
        "regions",
        "events",
        "boundary",
        "shared",
        "big",
        "busiest",
        "x2",
        "x16",
        "x64",
        "xR",
        "step x2"
    );
    for b in BLOCKS {
        let r = b.iter().product::<usize>();
        if (0..3).any(|k| cells[k] < 3.0 * b[k] as f64) {
            continue;
        }
        let at = |threads: usize| schedule(&steps, b, threads);
        let s = at(r);
        let pct = |x: usize| 100.0 * x as f64 / s.events.max(1) as f64;
        let fair = s.events as f64 / r as f64;
        let x = |p: usize| {
            if p <= r {
                format!("{:.2}", at(p).speed_up())
            } else {
                "-".into()
            }
        };
        let two = if r >= 2 { at(2).speed_up() } else { 1.0 };
        let step = 1.0 / ((1.0 - f) / 2.0 + f / two);
        println!(
            "{:>8} {r:>7} {:>9} {:>7.1}% {:>6.1}% {:>6.1}% {:>7.2} | {:>6} {:>6} {:>6} {:>6.2} | {:>7.2}",
            format!("{}x{}x{}", b[0], b[1], b[2]),
            s.events,
            pct(s.boundary),
            pct(s.shared),
            pct(s.big),
            s.busiest as f64 / fair,
            x(2),
            x(16),
            x(64),
            s.speed_up(),
            step
        );
    }
    speculative(&steps, f);
}

/// The speculative batches of `dusty::event_loop::batches` on the recorded `steps`
/// (`f`: the event phase's share of a step on one thread): the event phase's speed-up on
/// 2, 16 and 64 threads for batches of at most 16, 64 and 256 events, with a hand-over of
/// 1 us a batch, the mean batch and what ends batches; and the measured shares of an event's
/// cost (update, predictions, queueing, popping).
fn speculative(steps: &[dusty::event_loop::regions::StepTrace], f: f64) {
    use dusty::event_loop::batches::batches;
    let (mut parts, mut phase) = ([0.0f64; 3], 0.0);
    for s in steps {
        for e in &s.events {
            for (part, cost) in parts.iter_mut().zip(e.cost) {
                *part += cost as f64;
            }
        }
        phase += s.seconds[1] * 1e9;
    }
    let pct = |x: f64| 100.0 * x / phase;
    println!(
        "speculative batches: an event's cost {:.0} % update, {:.0} % predictions, {:.0} % queueing, {:.0} % popping",
        pct(parts[0]),
        pct(parts[1]),
        pct(parts[2]),
        pct(phase - parts.iter().sum::<f64>())
    );
    println!(
        "{:>7} {:>7} {:>9} {:>9} {:>9} | {:>6} {:>6} {:>6} | {:>7}",
        "batch", "mean", "batches", "created", "conflict", "x2", "x16", "x64", "step x2"
    );
    for max in [16, 64, 256] {
        let at = |p: usize| batches(steps, p, max, 1000.0);
        let two = at(2);
        println!(
            "{max:>7} {:>7.1} {:>9} {:>9} {:>9} | {:>6.2} {:>6.2} {:>6.2} | {:>7.2}",
            two.mean_batch(),
            two.batches,
            two.ended_by_creation,
            two.ended_by_conflict,
            two.speed_up(),
            at(16).speed_up(),
            at(64).speed_up(),
            1.0 / ((1.0 - f) / 2.0 + f / two.speed_up())
        );
    }
}
