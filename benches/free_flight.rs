//! Throughput of the collisionless step: particle-steps per second per core, without gas
//! and in a uniform gas with Stokes drag, and bytes per particle.
//!
//! `cargo bench --bench free_flight` (add `-- --quick` for a short run). Each figure is
//! the median of 7 repeats; the machine's core count is printed with it.

mod common;
use common::median;

use dusty::sim::Simulation;
use std::time::Instant;

fn case(gas: &str, size_mm: f64, steps: u64) -> String {
    format!(
        r#"
[run]
dt = 1e-7
steps = {steps}

[domain]
type = "periodic_box"
size = ["{size_mm} mm", "{size_mm} mm", "{size_mm} mm"]

[particles]
material = {{ density = 3987.0, heat_capacity = 753.0 }}
diameter = "10 um"
fill = {{ volume_fraction = 1e-3, speed = 100.0 }}

{gas}
"#
    )
}

fn build(text: &str) -> Simulation {
    common::simulation(text, "free-flight")
}

fn bytes_per_particle(sim: &Simulation) -> f64 {
    let p = &sim.particles;
    let b = p.pos.capacity() * 24
        + p.vel.capacity() * 24
        + p.omega.capacity() * 24
        + p.temp.capacity() * 8
        + p.species.capacity() * 2
        + p.id.bytes();
    b as f64 / p.len() as f64
}

fn main() {
    dusty::init();
    let quick = std::env::args().any(|a| a == "--quick");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = rayon::current_num_threads();
    println!("free_flight: {cores} cores, {threads} rayon threads; median of 7 repeats");
    println!(
        "{:<28} {:>10} {:>14} {:>16} {:>10}",
        "scene", "particles", "ns/particle-step", "steps/s/core", "B/particle"
    );
    let gases = [
        ("vacuum", ""),
        (
            "uniform gas, Stokes drag",
            "[gas]\ntype = \"uniform\"\naltitude = \"10 km\"\nmach = 6.0\n",
        ),
    ];
    let sizes: &[f64] = if quick { &[3.0] } else { &[3.0, 6.5] };
    for (name, gas) in gases {
        for &size in sizes {
            let steps = 20;
            let mut times = Vec::new();
            let mut n = 0;
            let mut bpp = 0.0;
            for _ in 0..7 {
                let mut sim = build(&case(gas, size, steps));
                n = sim.particles.len();
                bpp = bytes_per_particle(&sim);
                let t = Instant::now();
                while !sim.done() {
                    sim.step().unwrap();
                }
                times.push(t.elapsed().as_secs_f64());
            }
            let per = median(times) / (n as f64 * steps as f64);
            println!(
                "{:<28} {:>10} {:>14.2} {:>16.3e} {:>10.1}",
                name,
                n,
                per * 1e9,
                1.0 / (per * threads as f64),
                bpp
            );
        }
    }
}
