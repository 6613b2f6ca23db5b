//! The DEM as a whole: no overlaps at step ends, conservation over whole runs, the
//! collision frequency of kinetic theory, probe particles, and inelastic collapse.

mod common;
use common::boxes::PeriodicBox;
use common::{scratch, simulation, write_case};
use dusty::Vec3;
use dusty::sim::Simulation;
use proptest::prelude::*;

/// The periodic box of `common::boxes` (edge `size`, diameter `d`, volume fraction `phi`,
/// `speed`, `steps` of `dt`, one output at the end), `extra` tables appended.
fn case(
    (size, d, phi, speed): (f64, f64, f64, f64),
    (dt, steps): (f64, u64),
    collisions: &str,
    extra: &str,
) -> String {
    let b = PeriodicBox {
        size,
        diameter: d,
        phi,
        speed,
        dt,
        steps,
        every: steps,
    };
    b.case(collisions, extra)
}

fn run(text: &str, name: &str) -> Simulation {
    let dir = scratch(name);
    let path = write_case(&dir, "case.toml", text);
    let mut sim = simulation(&path, &dir.join("out"));
    while !sim.done() {
        sim.step().unwrap();
    }
    sim
}

/// The largest overlap of any pair, as a fraction of the contact distance `dc`.
fn worst_overlap(sim: &Simulation, l: f64, dc: f64) -> f64 {
    let p = &sim.particles.pos;
    let mut worst: f64 = 0.0;
    for i in 0..p.len() {
        for j in 0..i {
            let mut d = p[i] - p[j];
            for k in 0..3 {
                d[k] -= l * (d[k] / l).round();
            }
            worst = worst.max((dc - d.norm()) / dc);
        }
    }
    worst
}

proptest! {
    #![proptest_config(common::prop_config(24))]

    /// Dense random systems, elastic to perfectly inelastic, with friction, probe factors
    /// and curved paths (a uniform gas with Stokes drag): after every step no pair overlaps
    /// by more than 1e-9 of its contact distance, and without gas the momentum stays.
    #[test]
    fn no_overlap_at_any_step_end_and_momentum_is_kept(
        phi in 0.02f64..0.25,
        e in prop_oneof![Just(1.0), Just(0.5), Just(0.0), 0.0f64..1.0],
        f in prop_oneof![Just(0.0), 0.0f64..0.5],
        factor in prop_oneof![Just(1.0), 1.0f64..4.0],
        gas in any::<bool>(),
        seed in 0u64..1000,
    ) {
        let (l, d) = (1e-3, 1e-4);
        let model = format!("model = {{ type = \"hard_sphere\", restitution = {e}, friction = {f} }}\ntc = 1e-8");
        let det = if factor == 1.0 {
            format!("type = \"dem_exact\"\n{model}")
        } else {
            format!("type = \"dem_probe\"\nfactor = {factor}\n{model}")
        };
        let gas_table = if gas {
            "[gas]\ntype = \"uniform\"\ntemperature = 300.0\npressure = 1e5\nvelocity = [3.0, -1.0, 0.5]\nviscosity = 1e-2\n"
        } else { "" };
        let phi = phi / factor.sqrt(); // keep the probes' packing below 0.25
        let text = case((l, d, phi, 1.0), (2e-5, 1), &det, gas_table)
            .replace("[run]\n", &format!("[run]\nseed = {seed}\n"));
        let dir = scratch(&format!("dem_overlap_{seed}"));
        let path = write_case(&dir, "case.toml", &text);
        let mut sim = simulation(&path, &dir.join("out"));
        let p0 = sim.particles.totals(&sim.scene.species).momentum;
        let dc = d * factor.sqrt();
        for _ in 0..30 {
            sim.scene.steps += 1;
            sim.step().unwrap();
            let w = worst_overlap(&sim, l, dc);
            prop_assert!(w <= 1e-9, "overlap {w} of the contact distance after step {}", sim.step);
        }
        prop_assert!(sim.counts.pair_collisions > 0);
        if !gas {
            let p1 = sim.particles.totals(&sim.scene.species).momentum;
            let m = sim.scene.species.get(0).mass * sim.particles.weight;
            let scale = m * sim.particles.len() as f64 * 1.0;
            prop_assert!((p1 - p0).norm() <= 1e-12 * scale, "momentum {:?} -> {:?}", p0, p1);
        }
    }
}

#[test]
fn elastic_runs_conserve_energy_and_inelastic_ones_lose_what_they_report() {
    let (l, d) = (1e-3, 2e-5);
    let base = |e: f64| {
        case(
            (l, d, 0.1, 1.0),
            (2e-6, 40),
            &format!(
                "type = \"dem_exact\"\nmodel = {{ type = \"hard_sphere\", restitution = {e} }}"
            ),
            "",
        )
    };
    let sim = run(&base(1.0), "dem_energy_elastic");
    let e1 = sim.particles.totals(&sim.scene.species).kinetic_energy;
    assert!(
        sim.counts.pair_collisions > 10_000,
        "{}",
        sim.counts.pair_collisions
    );
    assert!(
        (e1 - sim.initial.kinetic_energy).abs()
            <= 1e-12 * sim.initial.kinetic_energy * (sim.counts.pair_collisions as f64).sqrt()
    );
    let sim = run(&base(0.5), "dem_energy_inelastic");
    let e1 = sim.particles.totals(&sim.scene.species).kinetic_energy;
    let lost = sim.initial.kinetic_energy - e1;
    assert!(
        lost > 0.3 * sim.initial.kinetic_energy,
        "cooling: lost {lost}"
    );
    assert!((lost - sim.counts.dissipated_pairs).abs() <= 1e-10 * sim.initial.kinetic_energy);
}

/// Kinetic theory for the initial state: equal speeds v, isotropic directions. Two velocities
/// at angle theta (cos theta uniform on [-1, 1]) have |v_i - v_j| = v sqrt(2 (1 - cos theta)),
/// so <g> = (v / sqrt(2)) int_{-1}^{1} sqrt(1 - c) dc / 2 * 2 = 4 v / 3. Collisions per unit
/// volume and time: (1/2) n^2 pi d^2 <g> chi, with Enskog's chi from Carnahan-Starling,
/// chi = (1 - phi/2) / (1 - phi)^3. Over a quarter of a mean free time the velocities are
/// still close to the initial ones (the Maxwellian <g> is 2.3 % lower; at most a quarter of
/// the pairs have relaxed, so the bias is below 0.6 %).
fn kinetic_theory_collisions(
    n_real: f64,
    volume: f64,
    d: f64,
    v: f64,
    phi_contact: f64,
    t: f64,
) -> f64 {
    let n = n_real / volume;
    let chi = (1.0 - 0.5 * phi_contact) / (1.0 - phi_contact).powi(3);
    0.5 * n_real * n * std::f64::consts::PI * d * d * (4.0 * v / 3.0) * chi * t
}

/// Runs the low-density box for a quarter of the mean free time; returns (collisions per
/// real particle per second, kinetic theory's, computational collisions).
fn frequency(detector: &str, factor: f64, size: f64, name: &str) -> (f64, f64, u64) {
    let (d, v, phi) = (1e-5, 100.0, 1e-3);
    let n = phi * 6.0 / (std::f64::consts::PI * d * d * d);
    let tau = 1.0 / (n * std::f64::consts::PI * d * d * 4.0 * v / 3.0);
    let dt = 0.5 * d / v;
    let steps = (0.25 * tau / dt).round() as u64;
    let t = steps as f64 * dt;
    let det = format!("{detector}\nmodel = {{ type = \"hard_sphere\", restitution = 1.0 }}");
    let sim = run(&case((size, d, phi, v), (dt, steps), &det, ""), name);
    let n_comp = sim.particles.len() as f64;
    let n_real = n_comp * factor;
    let c = sim.counts.pair_collisions;
    let measured = 2.0 * c as f64 / n_comp / t;
    let theory = 2.0
        * kinetic_theory_collisions(n_real, size.powi(3), d, v, phi * factor.sqrt(), t)
        / n_real
        / t;
    (measured, theory, c)
}

#[test]
fn collision_frequency_matches_kinetic_theory_and_probes_match_full_scale() {
    // 3e5 particles of 10 um at volume fraction 1e-3 in a 5.4 mm box.
    let (exact, theory, c) = frequency("type = \"dem_exact\"", 1.0, 5.4e-3, "dem_freq_exact");
    println!(
        "dem_exact: {c} collisions, {exact:.2} per particle per s, kinetic theory {theory:.2}"
    );
    assert!(c > 30_000, "{c}");
    assert!(
        (exact / theory - 1.0).abs() < 0.02,
        "dem_exact {exact} vs theory {theory}"
    );
    // F = 8: the same real density in a box 2x wider, 3e5 probe particles.
    let (probe, theory8, c8) = frequency(
        "type = \"dem_probe\"\nfactor = 8",
        8.0,
        10.8e-3,
        "dem_freq_probe",
    );
    println!(
        "dem_probe F=8: {c8} collisions, {probe:.2} per real particle per s, theory {theory8:.2}"
    );
    assert!(
        (probe / exact - 1.0).abs() < 0.03,
        "dem_probe {probe} vs dem_exact {exact}"
    );
    assert!(
        (probe / theory8 - 1.0).abs() < 0.02,
        "dem_probe {probe} vs theory {theory8}"
    );
}

/// Three particles in a line, the first moving onto two at rest, perfectly inelastic:
/// once the first pair moves together and hits the third, the middle one is hit from both
/// sides in an infinite sequence of collisions at one instant (inelastic collapse), with
/// relative speeds halving each time. `max_events` collisions per particle and step stop it.
fn collapse_case(tc: f64, name: &str) -> Result<Simulation, String> {
    let (l, d) = (1e-3, 1e-4);
    let phi = 3.0 * std::f64::consts::PI * d * d * d / 6.0 / (l * l * l);
    let det = format!(
        "type = \"dem_exact\"\nmodel = {{ type = \"hard_sphere\", restitution = 0.0 }}\ntc = {tc:e}\nmax_events = 5"
    );
    let text = case((l, d, phi, 1.0), (1e-5, 20), &det, "");
    let dir = scratch(name);
    let path = write_case(&dir, "case.toml", &text);
    let mut sim = simulation(&path, &dir.join("out"));
    let y = 0.5 * l;
    sim.particles.pos = vec![
        Vec3::new(0.2 * l, y, y),
        Vec3::new(0.2 * l + 1.05 * d, y, y),
        Vec3::new(0.2 * l + 2.1 * d, y, y),
    ];
    sim.particles.vel = vec![Vec3::new(1.0, 0.0, 0.0), Vec3::zeros(), Vec3::zeros()];
    while !sim.done() {
        sim.step().map_err(|e| e.message)?;
    }
    Ok(sim)
}

#[test]
fn inelastic_collapse_stops_with_an_error_naming_the_particles() {
    let e = collapse_case(0.0, "dem_collapse").unwrap_err();
    assert!(e.contains("inelastic collapse"), "{e}");
    assert!(
        e.contains("a particle with more than max_events = 5 collisions in step"),
        "{e}"
    );
    // the middle one, stopped at its sixth collision
    assert!(e.contains("most collisions: id 1 (6 collisions)"), "{e}");
    assert!(e.contains("`tc`"), "{e}");
}

/// Found by the run fuzzer: the polydisperse stress scene (1 um and 100 um particles)
/// with fine particles of 1e308 kg/m3. Elastic coarse particles pressed between fine ones
/// that do not yield bounce ever faster in the closing gap; one collided 19 million times
/// in the first step (54 s) before the step's total cap of max_events x N stopped it. Each
/// particle's own count is capped since (the collapse test above checks a particle stopped
/// at its own cap), and such a density is now refused at load: it lies outside the
/// physical range of materials.
#[test]
fn a_density_of_1e308_is_refused_at_load() {
    let text = std::fs::read_to_string(common::root("cases/stress/polydisperse.toml"))
        .unwrap()
        .replacen("density = \"3987 kg/m3\"", "density = \"1e308 kg/m3\"", 1);
    assert!(text.contains("1e308"));
    let dir = scratch("dem_pressed");
    let path = write_case(&dir, "case.toml", &text);
    let loaded = dusty::input::load(&path).unwrap();
    let e = dusty::runner::prepare(loaded, &Default::default(), true).unwrap_err();
    assert!(
        e.to_string().contains(
            "must lie in [0.1, 100000] kg/m3 (from aerogels to the densest metals), got 1e308"
        ),
        "{e}"
    );
}

#[test]
fn the_tc_model_resolves_inelastic_collapse_and_keeps_momentum() {
    let sim = collapse_case(1e-6, "dem_collapse_tc").unwrap();
    let p = sim.particles.totals(&sim.scene.species).momentum;
    let m = sim.scene.species.get(0).mass;
    assert!((p - Vec3::new(m, 0.0, 0.0)).norm() < 1e-12 * m, "{p:?}");
    assert!(sim.counts.pair_collisions >= 3);
    assert!(sim.counts.pair_collisions < 100);
}

/// [`case`] in a closed box of reflecting faces, `size` a side, particles of 10 um colliding
/// elastically, `extra` tables appended.
fn reflecting_box(size: f64, phi: f64, speed: f64, dt: f64, steps: u64, extra: &str) -> String {
    let elastic = "type = \"dem_exact\"\nmodel = { type = \"hard_sphere\", restitution = 1.0 }";
    let text = case((size, 1e-5, phi, speed), (dt, steps), elastic, extra);
    let periodic = format!("type = \"periodic_box\"\nsize = [{size:e}, {size:e}, {size:e}]");
    assert!(text.contains(&periodic));
    text.replace(
        &periodic,
        &format!(
            "type = \"box\"\nmin = [0.0, 0.0, 0.0]\nmax = [{size:e}, {size:e}, {size:e}]\n\
             faces = {{ x = \"reflect\", y = \"reflect\", z = \"reflect\" }}"
        ),
    )
}

/// Was wrong: the DEM took reflecting faces only at the step end (mirroring the end
/// position), so a particle reflected mid-step flew on outside the box for the rest of the
/// step and missed the partner its reflected path meets. A at x = 50 um flies at -10 m/s
/// to the face x = 0 (t = 5 us), comes back and touches B, at rest at x = 150 um, when
/// its centre is at 140 um (t = 19 us): head-on and elastic, A stops there and B leaves
/// at 10 m/s, at x = 210 um when the 25 us step ends.
#[test]
fn a_particle_reflected_at_a_face_mid_step_meets_its_partner_in_the_same_step() {
    let phi = 2.0 * std::f64::consts::PI * 1e-15 / 6.0 / 1e-9;
    let text = reflecting_box(1e-3, phi, 1.0, 25e-6, 1, "");
    let dir = scratch("dem_reflect_pair");
    let path = write_case(&dir, "case.toml", &text);
    let mut sim = simulation(&path, &dir.join("out"));
    assert_eq!(sim.particles.len(), 2);
    let y = 500e-6;
    sim.particles.pos[0] = Vec3::new(50e-6, y, y);
    sim.particles.vel[0] = Vec3::new(-10.0, 0.0, 0.0);
    sim.particles.pos[1] = Vec3::new(150e-6, y, y);
    sim.particles.vel[1] = Vec3::zeros();
    let (a, b) = (sim.particles.id.get(0), sim.particles.id.get(1));
    sim.step().unwrap();
    let pairs = &sim.log().pairs;
    assert_eq!(pairs.len(), 1, "{pairs:?}");
    assert!(
        (pairs[0].time - 19e-6).abs() < 1e-12 * 19e-6,
        "{}",
        pairs[0].time
    );
    let at = |id: u64| (0..2).find(|&i| sim.particles.id.get(i) == id).unwrap();
    let (ia, ib) = (at(a), at(b));
    let close = |x: Vec3, y: Vec3, s: f64| (x - y).norm() <= 1e-12 * s;
    assert!(
        close(sim.particles.vel[ia], Vec3::zeros(), 10.0),
        "{:?}",
        sim.particles.vel[ia]
    );
    assert!(close(
        sim.particles.vel[ib],
        Vec3::new(10.0, 0.0, 0.0),
        10.0
    ));
    assert!(close(sim.particles.pos[ia], Vec3::new(140e-6, y, y), 1e-3));
    assert!(close(sim.particles.pos[ib], Vec3::new(210e-6, y, y), 1e-3));
}

/// A dense elastic gas in a closed box of 0.2 mm, a diameter of travel a step, 40 steps
/// (each particle crosses the box about once, some several times near its faces), on
/// straight paths and on curved ones (a gas with drag): after every step every centre is
/// inside the box and no pair overlaps by more than 1e-9 of the diameter; without gas the
/// kinetic energy stays to 1e-12.
#[test]
fn an_elastic_gas_in_a_reflecting_box_keeps_its_energy_and_stays_inside() {
    for gas in [false, true] {
        let gas_table = if gas {
            "[gas]\ntype = \"uniform\"\ntemperature = 300.0\npressure = 1e5\nvelocity = [30.0, -10.0, 5.0]\nviscosity = 1e-2\n"
        } else {
            ""
        };
        let text = reflecting_box(2e-4, 0.15, 100.0, 1e-7, 40, gas_table);
        let dir = scratch(&format!("dem_reflect_gas_{gas}"));
        let path = write_case(&dir, "case.toml", &text);
        let mut sim = simulation(&path, &dir.join("out"));
        let species = sim.scene.species.clone();
        let e0 = sim.particles.totals(&species).kinetic_energy;
        let (l, d) = (2e-4, 1e-5);
        while !sim.done() {
            sim.step().unwrap();
            for x in &sim.particles.pos {
                assert!(x.iter().all(|&c| (0.0..=l).contains(&c)), "{x:?} outside");
            }
            // no wrapping in a closed box: the plain distance
            let p = &sim.particles.pos;
            for i in 0..p.len() {
                for j in 0..i {
                    let w = (d - (p[i] - p[j]).norm()) / d;
                    assert!(w <= 1e-9, "overlap {w} after step {} (gas {gas})", sim.step);
                }
            }
        }
        assert!(sim.counts.pair_collisions > 5 * sim.particles.len() as u64);
        if !gas {
            let e1 = sim.particles.totals(&species).kinetic_energy;
            assert!((e1 - e0).abs() <= 1e-12 * e0, "{e0} -> {e1}");
        }
    }
}

/// What a run leaves, bit for bit: every pair and wall event of every step (Debug prints
/// an f64 as the shortest text that reads back to its bits) and every particle's end state,
/// with the particles at the end and the pair and wall collisions.
#[derive(PartialEq)]
struct Bits {
    particles: usize,
    pairs: u64,
    walls: u64,
    trace: Vec<String>,
}

impl std::fmt::Debug for Bits {
    /// The counts only (the trace runs to megabytes).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} particles, {} pair and {} wall collisions, {} lines",
            self.particles,
            self.pairs,
            self.walls,
            self.trace.len()
        )
    }
}

/// Runs the case `text` on 1, 2, 3 and 4 threads (more threads than this machine's cores
/// too), the events of the step in speculative batches on several threads, and checks that
/// each run leaves the bits of the one-thread run; returns them.
fn same_bits_on_one_to_four_threads(text: &str, name: &str) -> Bits {
    // (process-wide: any test of this file may then run them; the bits are the same)
    dusty::event_loop::set_speculative_batches(true);
    let dir = scratch(name);
    let path = write_case(&dir, "case.toml", text);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut sim = simulation(&path, &dir.join(format!("out{threads}")));
            let mut trace = Vec::new();
            while !sim.done() {
                sim.step().unwrap();
                let log = sim.log();
                trace.extend(log.pairs.iter().map(|e| format!("{e:?}")));
                trace.extend(log.walls.iter().map(|e| format!("{e:?}")));
            }
            let p = &sim.particles;
            for i in 0..p.len() {
                trace.push(format!("{} {:?} {:?}", p.id.get(i), p.pos[i], p.vel[i]));
            }
            Bits {
                particles: p.len(),
                pairs: sim.counts.pair_collisions,
                walls: sim.counts.wall_collisions,
                trace,
            }
        })
    };
    let one = run(1);
    for threads in 2..=4 {
        let other = run(threads);
        assert_eq!(
            (one.particles, one.pairs, one.walls),
            (other.particles, other.pairs, other.walls),
            "{name}: 1 and {threads} threads"
        );
        assert!(
            one == other,
            "{name}: the runs on 1 and {threads} threads differ"
        );
    }
    one
}

/// The first pass of a step runs on several threads where the store holds at least 4096
/// particles, and its contacts and hits are queued in the order one thread finds them:
/// a run is the same bits on one thread and on two, three and four. A gas of 11423
/// particles in a closed box of 0.4 mm with a sphere of 0.1 mm radius at its centre (pair
/// contacts, face crossings and hits on the sphere all found in the parallel pass), 15
/// steps of a diameter of travel (81789 pair collisions, 1788 wall hits). (It caught a
/// parallel pass that left out the first chunk's wall hits: the same pairs, other wall
/// counts.)
#[test]
fn a_dem_run_is_the_same_bits_on_one_to_four_threads() {
    let extra = "[obstacle]\ntype = \"sphere\"\nradius = 1e-4\ncenter = [2e-4, 2e-4, 2e-4]\n\
                 wall = { type = \"restitution\", normal = 0.5, tangential = 1.0 }\n\n\
                 [[diagnostics]]\ntype = \"collision_angles\"\n";
    let text = reflecting_box(4e-4, 0.1, 10.0, 1e-6, 15, extra);
    let b = same_bits_on_one_to_four_threads(&text, "dem_threads");
    assert!(
        b.particles >= 4096,
        "{} particles: the parallel pass would not run",
        b.particles
    );
    assert!(b.pairs > 40000 && b.walls > 900, "{b:?}");
}

/// The periodic box at volume fractions 0.05 (elastic) and 0.26 (e = 0.5, the TC model
/// on): the same bits on one to four threads, with over 4096 particles (the parallel
/// first pass) and over one collision a particle.
#[test]
fn the_periodic_box_is_the_same_bits_on_one_to_four_threads() {
    let inelastic = "type = \"dem_exact\"\ntc = \"1 ns\"\n\
                     model = { type = \"hard_sphere\", restitution = 0.5 }";
    let elastic = "type = \"dem_exact\"\nmodel = { type = \"hard_sphere\", restitution = 1.0 }";
    for (phi, size, collisions, name) in [
        (0.05, 5e-4, elastic, "dem_threads_005"),
        (0.26, 3e-4, inelastic, "dem_threads_026"),
    ] {
        let text = case((size, 1e-5, phi, 100.0), (1e-7, 8), collisions, "");
        let b = same_bits_on_one_to_four_threads(&text, name);
        assert!(b.particles >= 4096, "{name}: {} particles", b.particles);
        assert!(b.pairs > b.particles as u64, "{name}: {b:?}");
    }
}

/// The ready-made dense stress case (phi 0.3, 4584 particles, 10 steps) and the sphere
/// scene of `sphere_m6_dem.toml` (probe DEM behind a Mach 6 shock layer, inflow, hits on
/// the body; 120 steps, the surface sampled from 6 us): the same bits on one to four
/// threads.
#[test]
fn the_dense_stress_case_and_the_sphere_scene_are_the_same_bits_on_one_to_four_threads() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases");
    let dense = std::fs::read_to_string(root.join("stress/dense.toml")).unwrap();
    let b = same_bits_on_one_to_four_threads(&dense, "dem_threads_dense");
    assert!(b.particles >= 4096 && b.pairs > b.particles as u64, "{b:?}");
    let sphere = std::fs::read_to_string(root.join("sphere_m6_dem.toml"))
        .unwrap()
        .replace("steps = 2000", "steps = 120")
        .replace("start = \"110 us\"", "start = \"6 us\"");
    assert!(sphere.contains("steps = 120") && sphere.contains("\"6 us\""));
    let b = same_bits_on_one_to_four_threads(&sphere, "dem_threads_sphere");
    assert!(
        b.particles >= 4096 && b.pairs > 100 && b.walls > 100,
        "{b:?}"
    );
}

/// What a pair event does is a plug point of the event loop (`Dem::with_plug_points`): an
/// action that swaps the velocities of the pair (equal masses: momentum and energy kept,
/// the pair recedes) only permutes the velocities, so their multiset stays the initial one
/// bit for bit over many mean free times, and with it the mean relative speed 4 v / 3 of
/// kinetic theory's rate (the elastic model relaxes towards the Maxwellian's, 2.3 % lower).
#[test]
fn a_plugged_event_action_that_swaps_velocities_keeps_them_and_the_kinetic_rate() {
    use dusty::event_loop::{Dem, DemParams, EventAction, FastestAsBig, PolynomialContact};
    use dusty::plugin::Impact;
    #[derive(Debug)]
    struct Swap;
    impl EventAction for Swap {
        fn pair(&self, impacts: &mut [Impact]) {
            for im in impacts {
                std::mem::swap(&mut im.v1, &mut im.v2);
                im.dissipated = 0.0;
            }
        }
        fn uses_spin(&self) -> bool {
            false
        }
    }
    let (size, d, phi, v) = (5.4e-3, 1e-4, 0.01, 1.0);
    let n = phi * 6.0 / (std::f64::consts::PI * d * d * d);
    let tau = 1.0 / (n * std::f64::consts::PI * d * d * 4.0 * v / 3.0);
    let dt = 0.05 * tau;
    let steps = 60; // three mean free times
    let det = "type = \"dem_exact\"\nmodel = { type = \"hard_sphere\", restitution = 1.0 }";
    let dir = scratch("dem_swap_action");
    let path = write_case(
        &dir,
        "case.toml",
        &case((size, d, phi, v), (dt, steps), det, ""),
    );
    let mut sim = simulation(&path, &dir.join("out"));
    let params = DemParams {
        factor: 1.0,
        tc: 0.0,
        max_events: 1000.0,
    };
    sim.scene.detector = Box::new(Dem::with_plug_points(
        params,
        PolynomialContact,
        FastestAsBig,
        Swap,
    ));
    let bits = |vel: &[Vec3]| {
        let mut b: Vec<[u64; 3]> = vel
            .iter()
            .map(|v| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()])
            .collect();
        b.sort_unstable();
        b
    };
    let before = bits(&sim.particles.vel);
    while !sim.done() {
        sim.step().unwrap();
    }
    assert_eq!(bits(&sim.particles.vel), before);
    let c = sim.counts.pair_collisions;
    let n_comp = sim.particles.len() as f64;
    let t = steps as f64 * dt;
    let theory = kinetic_theory_collisions(n_comp, size.powi(3), d, v, phi, t);
    println!("swap action: {c} collisions, kinetic theory {theory:.0}");
    assert!(c > 3000, "{c}");
    assert!(
        (c as f64 / theory - 1.0).abs() < 0.06,
        "{c} collisions, kinetic theory {theory:.0}"
    );
}

/// The broad phase's cell size is a plug point of the event loop, and it changes no
/// collision: with cells a quarter of the default's (most paths then longer than a cell,
/// kept in the coarse grid of big particles) the dense box has the same collisions and,
/// particle by particle, the same end velocities to rounding.
#[test]
fn a_plugged_cell_size_changes_no_collision() {
    use dusty::event_loop::{CellSizing, Collide, Dem, DemParams, FastestAsBig, PolynomialContact};
    #[derive(Debug)]
    struct Quarter;
    impl CellSizing for Quarter {
        fn cell_size(&self, extents: &mut [f64]) -> f64 {
            0.25 * FastestAsBig.cell_size(extents)
        }
    }
    let run = |quarter: bool| {
        let det = "type = \"dem_exact\"\nmodel = { type = \"hard_sphere\", restitution = 0.8 }";
        let text = case((1.2e-3, 1e-4, 0.15, 1.0), (2e-5, 16), det, "");
        let dir = scratch(&format!("dem_cell_size_{quarter}"));
        let path = write_case(&dir, "case.toml", &text);
        let mut sim = simulation(&path, &dir.join("out"));
        if quarter {
            let params = DemParams {
                factor: 1.0,
                tc: 0.0,
                max_events: 1000.0,
            };
            let model = Box::new(dusty::plugins::models::HardSphere::new(0.8, 0.0));
            sim.scene.detector = Box::new(Dem::with_plug_points(
                params,
                PolynomialContact,
                Quarter,
                Collide(model),
            ));
        }
        while !sim.done() {
            sim.step().unwrap();
        }
        let p = &sim.particles;
        let mut by_id: Vec<(u64, Vec3)> = (0..p.len()).map(|i| (p.id.get(i), p.vel[i])).collect();
        by_id.sort_by_key(|e| e.0);
        (sim.counts.pair_collisions, by_id)
    };
    let (c0, v0) = run(false);
    let (c1, v1) = run(true);
    assert!(c0 > 1000, "{c0}");
    assert_eq!(c0, c1);
    for ((i0, a), (i1, b)) in v0.iter().zip(&v1) {
        assert_eq!(i0, i1);
        assert!(
            (a - b).norm() <= 1e-9 * (1.0 + a.norm()),
            "{i0}: {a:?} vs {b:?}"
        );
    }
}
