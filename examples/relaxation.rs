//! Runs a case through the library API and prints how the particles' kinetic energy
//! relaxes in a uniform gas with Stokes drag, against the exact e^{-2t/tau}.
//!
//! `cargo run --release --example relaxation`

use dusty::sim::Simulation;

const CASE: &str = r#"
[run]
dt = "10 us"
steps = 200

[domain]
type = "periodic_box"
size = ["2 mm", "2 mm", "2 mm"]

[particles]
material = { density = "3987 kg/m3", heat_capacity = "753 J/(kg K)" }
diameter = "10 um"
fill = { volume_fraction = 1e-4, speed = "50 m/s" }

[gas]
type = "uniform"
temperature = "300 K"
pressure = "1 bar"
viscosity = "1.8e-5 Pa s"
"#;

fn main() {
    dusty::init();
    let dir = std::env::temp_dir().join("dusty-example-relaxation");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("case.toml");
    std::fs::write(&path, CASE).unwrap();
    let loaded = dusty::input::load(&path).unwrap();
    let opts = dusty::runner::RunOptions {
        out: Some(dir.join("out")),
        seed: None,
    };
    let prepared = dusty::runner::prepare(loaded, &opts, false).unwrap();
    let mut sim = Simulation::new(prepared.scene).unwrap();
    let tau = 3987.0 * 1e-10 / (18.0 * 1.8e-5);
    let e0 = sim.initial.kinetic_energy;
    println!("{} particles, tau = {:.4e} s", sim.particles.len(), tau);
    println!("{:>10} {:>14} {:>14}", "t (s)", "E/E0", "exact");
    while !sim.done() {
        sim.step().unwrap();
        if sim.step % 20 == 0 {
            let e = sim.particles.totals(&sim.scene.species).kinetic_energy;
            let t = sim.time();
            println!(
                "{:>10.2e} {:>14.8} {:>14.8}",
                t,
                e / e0,
                (-2.0 * t / tau).exp()
            );
        }
    }
}
