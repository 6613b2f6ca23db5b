//! A scene pays only for what it contains: counted work in `summary.json`.

mod common;
use common::{scratch, simulation, write_case};

const BOX: &str = r#"
[run]
dt = 1e-7
steps = 50

[domain]
type = "periodic_box"
size = [0.0015, 0.0015, 0.0015]

[particles]
material = { density = 3987.0, heat_capacity = 753.0 }
diameter = 10e-6
fill = { volume_fraction = 1e-3, speed = 100.0 }
"#;

#[test]
fn no_gas_means_no_gas_sampling_no_drag_and_no_cell_list() {
    let d = scratch("work_no_gas");
    let case = write_case(&d, "case.toml", BOX);
    let mut sim = simulation(&case, &d.join("out"));
    while !sim.done() {
        sim.step().unwrap();
    }
    let w = sim.work.counts();
    assert_eq!(w.gas_samples, 0);
    assert_eq!(w.drag_evaluations, 0);
    assert_eq!(w.cell_list_builds, 0);
    assert_eq!(w.pair_tests, 0);
    assert_eq!(w.wall_queries, 0);
    // ... but the particles were advanced: the counters count.
    assert_eq!(w.particle_advances, 50 * sim.particles.len() as u64);
}

#[test]
fn a_gas_is_sampled_and_a_uniform_one_only_once_per_batch() {
    let d = scratch("work_gas");
    let text = format!("{BOX}\n[gas]\ntype = \"uniform\"\naltitude = \"10 km\"\nmach = 1.0\n");
    let case = write_case(&d, "case.toml", &text);
    let mut sim = simulation(&case, &d.join("out"));
    let n = sim.particles.len();
    assert!(
        n > dusty::math::CHUNK,
        "the test wants several chunks, has {n}"
    );
    while !sim.done() {
        sim.step().unwrap();
    }
    let w = sim.work.counts();
    let chunks = n.div_ceil(dusty::math::CHUNK) as u64;
    assert_eq!(w.gas_samples, 50 * chunks);
    // Stokes drag needs no evaluation of a drag law.
    assert_eq!(w.drag_evaluations, 0);
    assert_eq!(w.cell_list_builds, 0);
}
