//! NTC DSMC: conservation per step, the collision frequency against `dem_exact` and
//! kinetic theory for every sampler, thread-count independence, and the paper's
//! comparison of angle histograms and dissipation (figures 3 and 4).

mod common;
use common::boxes::PeriodicBox;
use common::{comparable, dusty_out, scratch, simulation, summary, write_case};
use proptest::prelude::*;

const SAMPLERS: [&str; 3] = ["centers", "isotropic", "bird"];

/// The periodic box of `common::boxes` (edge `size`, diameter `d`, volume fraction `phi`,
/// speed `v`, `steps` of `dt`, one output at the end).
fn case(size: f64, d: f64, phi: f64, v: f64, dt: f64, steps: u64, collisions: &str) -> String {
    let b = PeriodicBox {
        size,
        diameter: d,
        phi,
        speed: v,
        dt,
        steps,
        every: steps,
    };
    b.case(collisions, "")
}

proptest! {
    #![proptest_config(common::prop_config(16))]

    /// Every step conserves linear momentum to 1e-12 of sum m |v|, and energy for e = 1,
    /// f = 0, whatever the sampler, cells, remainder rule and friction.
    #[test]
    fn steps_conserve_momentum_and_elastic_ones_energy(
        k in 0usize..3,
        e in prop_oneof![Just(1.0), 0.0f64..1.0],
        f in prop_oneof![Just(0.0), 0.0f64..0.5],
        cells in 2u32..8,
        random in any::<bool>(),
        seed in 0u64..1000,
    ) {
        let det = format!(
            "type = \"dsmc_ntc\"\nsampler = {{ type = \"{}\" }}\nmodel = {{ type = \"hard_sphere\", restitution = {e}, friction = {f} }}\ncells = [{cells}, {cells}, {cells}]\nremainder = \"{}\"\nsort_every = 3",
            SAMPLERS[k],
            if random { "random" } else { "carry" }
        );
        let text = case(1e-3, 2e-5, 0.02, 1.0, 2e-5, 1, &det)
            .replace("[run]\n", &format!("[run]\nseed = {seed}\n"));
        let dir = scratch(&format!("dsmc_cons_{seed}_{k}"));
        let path = write_case(&dir, "case.toml", &text);
        let mut sim = simulation(&path, &dir.join("out"));
        let m = sim.scene.species.get(0).mass;
        let scale = |s: &dusty::sim::Simulation| s.particles.vel.iter().map(|v| m * v.norm()).sum::<f64>();
        for _ in 0..20 {
            let p0 = sim.particles.totals(&sim.scene.species);
            let s0 = scale(&sim);
            sim.scene.steps += 1;
            sim.step().unwrap();
            let p1 = sim.particles.totals(&sim.scene.species);
            prop_assert!((p1.momentum - p0.momentum).norm() <= 1e-12 * s0);
            if e == 1.0 && f == 0.0 {
                prop_assert!((p1.kinetic_energy - p0.kinetic_energy).abs() <= 1e-12 * p0.kinetic_energy);
            } else {
                prop_assert!(p1.kinetic_energy <= p0.kinetic_energy * (1.0 + 1e-12));
            }
        }
        prop_assert!(sim.counts.pair_collisions > 0);
    }
}

/// Collisions per particle per second in the low-density box of `tests/dem_physics.rs`
/// (3e5 particles of 10 um at volume fraction 1e-3, a quarter of a mean free time), and
/// kinetic theory's: n pi d^2 <g> with <g> = 4 v / 3 for equal speeds in isotropic
/// directions (DSMC has no excluded volume: chi = 1).
fn frequency(detector: &str, name: &str) -> (f64, f64, u64) {
    let (d, v, phi, size) = (1e-5, 100.0, 1e-3, 5.4e-3);
    let n = phi * 6.0 / (std::f64::consts::PI * d * d * d);
    let nu = n * std::f64::consts::PI * d * d * 4.0 * v / 3.0;
    let dt = 0.5 * d / v;
    let steps = (0.25 / nu / dt).round() as u64;
    let t = steps as f64 * dt;
    let det = format!("{detector}\nmodel = {{ type = \"hard_sphere\", restitution = 1.0 }}");
    let dir = scratch(name);
    let path = write_case(&dir, "case.toml", &case(size, d, phi, v, dt, steps, &det));
    let mut sim = simulation(&path, &dir.join("out"));
    while !sim.done() {
        sim.step().unwrap();
    }
    let c = sim.counts.pair_collisions;
    let n_comp = sim.particles.len() as f64;
    let n_real = n_comp * sim.particles.weight;
    let measured = 2.0 * c as f64 * sim.particles.weight / n_real / t;
    let theory = (n_real / size.powi(3)) * std::f64::consts::PI * d * d * 4.0 * v / 3.0;
    (measured, theory, c)
}

#[test]
fn collision_frequency_matches_dem_exact_and_kinetic_theory_for_every_sampler() {
    let (dem, theory, c) = frequency("type = \"dem_exact\"", "dsmc_freq_dem");
    println!("dem_exact: {c} collisions, {dem:.1} /s; kinetic theory (chi = 1) {theory:.1} /s");
    for s in SAMPLERS {
        // cells of 220 um: about 20 particles each
        let det =
            format!("type = \"dsmc_ntc\"\nsampler = {{ type = \"{s}\" }}\ncell_size = 2.2e-4");
        let (f, th, c) = frequency(&det, &format!("dsmc_freq_{s}"));
        println!(
            "dsmc_ntc {s}: {c} collisions, {f:.1} /s ({:+.2} % from dem_exact, {:+.2} % from theory)",
            100.0 * (f / dem - 1.0),
            100.0 * (f / th - 1.0)
        );
        assert!((f / dem - 1.0).abs() < 0.03, "{s}: {f} vs dem_exact {dem}");
        assert!(
            (f / th - 1.0).abs() < 0.02,
            "{s}: {f} vs kinetic theory {th}"
        );
    }
    // the paper's literal procedure (an unoriented normal) discards half the accepted pairs
    let det = "type = \"dsmc_ntc\"\nsampler = { type = \"isotropic\", orient = false }\ncell_size = 2.2e-4";
    let (f, th, _) = frequency(det, "dsmc_freq_literal");
    assert!(
        (f / th - 0.5).abs() < 0.02,
        "unoriented isotropic: {f} vs half of {th}"
    );
}

/// Runs `file` on one and on two threads and asserts that `outputs` and the summary are
/// the same, byte for byte.
fn same_on_one_and_two_threads(file: &str, d: &std::path::Path, outputs: &[&str]) {
    let (one, two) = (d.join("t1"), d.join("t2"));
    for (dir, t) in [(&one, "1"), (&two, "2")] {
        let out = dusty_out(&["run", file, "--out", dir.to_str().unwrap(), "--threads", t]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    for f in outputs {
        assert_eq!(
            std::fs::read(one.join(f)).unwrap(),
            std::fs::read(two.join(f)).unwrap(),
            "{f}"
        );
    }
    assert_eq!(comparable(summary(&one)), comparable(summary(&two)));
}

#[test]
fn thread_count_does_not_change_a_single_bit() {
    let d = scratch("dsmc_threads");
    same_on_one_and_two_threads(
        "cases/box_dsmc_bird_inelastic.toml",
        &d,
        &["energy.csv", "collision_angles.csv"],
    );
}

/// Without a diagnostic that keeps pair events, two threads reorder the positions while
/// the trials run, on the store as it was before the reordering (one thread reorders
/// first): the same bits all the same.
#[test]
fn thread_count_does_not_change_a_single_bit_with_the_reordering_beside_the_trials() {
    let d = scratch("dsmc_threads_beside");
    let text = std::fs::read_to_string("cases/box_dsmc_bird_inelastic.toml").unwrap()
        + "\n[[diagnostics]]\ntype = \"energy\"\n";
    let file = write_case(&d, "case.toml", &text);
    same_on_one_and_two_threads(file.to_str().unwrap(), &d, &["energy.csv"]);
    assert!(!d.join("t1/collision_angles.csv").exists());
}

/// The kept pair events are the same on one thread (the store reordered before the trials)
/// and on two (reordered beside them, the events' places, ids and positions filled in
/// from the reordered store): bit for bit, and each names the particle at its place at
/// the step's end, with the midpoint of the two centres.
#[test]
fn pair_events_are_the_same_with_the_reordering_beside_the_trials() {
    let d = scratch("dsmc_events_beside");
    let text = std::fs::read_to_string("cases/box_dsmc_bird_inelastic.toml")
        .unwrap()
        .replace("steps = 400", "steps = 60");
    let path = write_case(&d, "case.toml", &text);
    let l = 1.5e-3;
    let events = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut sim = simulation(&path, &d.join(format!("out{threads}")));
            let mut all = Vec::new();
            while !sim.done() {
                sim.step().unwrap();
                let p = &sim.particles;
                for e in &sim.log().pairs {
                    assert_eq!(p.id.get(e.i), e.id_i);
                    assert_eq!(p.id.get(e.j), e.id_j);
                    let mut dr = p.pos[e.j] - p.pos[e.i];
                    let mut off = e.position - p.pos[e.i];
                    for k in 0..3 {
                        dr[k] -= l * (dr[k] / l).round();
                        off[k] -= l * (off[k] / l).round();
                    }
                    assert!((off - 0.5 * dr).norm() < 1e-12 * l, "{e:?}");
                    all.push((e.i, e.j, e.id_i, e.id_j, e.position, e.cos_angle.to_bits()));
                }
            }
            all
        })
    };
    let (one, two) = (events(1), events(2));
    assert!(one.len() > 1000, "{} events", one.len());
    assert!(one == two, "the events differ");
}

/// The paper's first experiment with e = 0.5, run with every method from the case files:
/// the angle histograms (figure 3) and the dissipated energy (figure 4) after the same
/// time. Bird's sampler reproduces the full-scale DEM (hard-sphere angle density sin 2 chi,
/// mean 45 degrees); the line of centres and the isotropic normal give density sin chi
/// (mean 57.3 degrees) and less dissipation, as the paper found.
#[test]
fn paper_figures_3_and_4_dem_against_the_three_samplers() {
    let methods = [
        ("dem_exact", "cases/box_dem_inelastic.toml"),
        ("dsmc centers", "cases/box_dsmc_centers_inelastic.toml"),
        ("dsmc isotropic", "cases/box_dsmc_isotropic_inelastic.toml"),
        ("dsmc bird", "cases/box_dsmc_bird_inelastic.toml"),
    ];
    let dir = scratch("dsmc_figures");
    let mut rows = Vec::new();
    for (name, file) in methods {
        let out_dir = dir.join(name.replace(' ', "_"));
        let out = dusty_out(&["run", file, "--out", out_dir.to_str().unwrap()]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let s = summary(&out_dir);
        let hist: Vec<f64> = std::fs::read_to_string(out_dir.join("collision_angles.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(3).unwrap().parse().unwrap())
            .collect();
        let diss =
            s["dissipated_pairs"].as_f64().unwrap() / s["kinetic_energy_initial"].as_f64().unwrap();
        rows.push((name, hist, diss, s["pair_collisions"].as_u64().unwrap()));
    }
    println!(
        "\nangle (deg) | {}",
        rows.iter()
            .map(|r| format!("{:>14}", r.0))
            .collect::<Vec<_>>()
            .join(" ")
    );
    for b in 0..18 {
        let line: Vec<String> = rows.iter().map(|r| format!("{:>14.4}", r.1[b])).collect();
        println!("{:>4}-{:<6} | {}", 5 * b, 5 * b + 5, line.join(" "));
    }
    let mean = |h: &[f64]| {
        h.iter()
            .enumerate()
            .map(|(b, f)| (5.0 * b as f64 + 2.5) * f)
            .sum::<f64>()
    };
    println!(
        "mean angle  | {}",
        rows.iter()
            .map(|r| format!("{:>14.2}", mean(&r.1)))
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!(
        "dissipated  | {}",
        rows.iter()
            .map(|r| format!("{:>14.4}", r.2))
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!(
        "collisions  | {}",
        rows.iter()
            .map(|r| format!("{:>14}", r.3))
            .collect::<Vec<_>>()
            .join(" ")
    );
    let l1 = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f64>();
    let dem = &rows[0].1;
    // the sin(2 chi) and sin(chi) laws, bin by bin
    let sin2: Vec<f64> = (0..18)
        .map(|b| {
            let (a, c) = (
                (5.0 * b as f64).to_radians(),
                (5.0 * b as f64 + 5.0).to_radians(),
            );
            0.5 * ((2.0 * a).cos() - (2.0 * c).cos())
        })
        .collect();
    let sin1: Vec<f64> = (0..18)
        .map(|b| {
            let (a, c) = (
                (5.0 * b as f64).to_radians(),
                (5.0 * b as f64 + 5.0).to_radians(),
            );
            a.cos() - c.cos()
        })
        .collect();
    assert!(l1(dem, &sin2) < 0.03, "DEM follows sin 2 chi");
    assert!(l1(&rows[3].1, dem) < 0.03, "bird follows the DEM");
    for r in &rows[1..3] {
        assert!(l1(&r.1, &sin1) < 0.03, "{} follows sin chi", r.0);
        assert!(l1(&r.1, dem) > 0.2, "{} differs from the DEM", r.0);
        assert!(
            r.2 < 0.95 * rows[0].2,
            "{} dissipates less than the DEM",
            r.0
        );
    }
    assert!(
        (rows[3].2 / rows[0].2 - 1.0).abs() < 0.02,
        "bird dissipates as the DEM does"
    );
}

/// Regression: cells cut by the obstacle counted their whole volume, so pairs next to the
/// wall collided too rarely. A sphere of R = 1.6 mm in the middle of the 5.4 mm periodic
/// box, with cells of 1.08 mm (5 per axis) and elastic walls: the frequency per particle
/// must be kinetic theory's at the density of the fluid volume, n = N / (L^3 - 4/3 pi R^3),
/// as for DSMC without a body (-0.09 %; with whole cell volumes it was -4.5 %).
#[test]
fn cells_cut_by_the_body_collide_at_the_density_of_their_fluid_part() {
    let (d, v, phi, size, r): (f64, f64, f64, f64, f64) = (1e-5, 100.0, 1e-3, 5.4e-3, 1.6e-3);
    let n = phi * 6.0 / (std::f64::consts::PI * d * d * d);
    let nu = n * std::f64::consts::PI * d * d * 4.0 * v / 3.0;
    let dt = 0.5 * d / v;
    let steps = (0.25 / nu / dt).round() as u64;
    let det = "type = \"dsmc_ntc\"\nsampler = { type = \"bird\" }\ncell_size = 1.08e-3\nmodel = { type = \"hard_sphere\", restitution = 1.0 }";
    let obstacle = format!(
        "[obstacle]\ntype = \"sphere\"\nradius = {r:e}\ncenter = [{c:e}, {c:e}, {c:e}]\nwall = {{ type = \"restitution\", normal = 1.0, tangential = 1.0 }}\n",
        c = size / 2.0
    );
    let dir = scratch("dsmc_cut_cells");
    let path = write_case(
        &dir,
        "case.toml",
        &(case(size, d, phi, v, dt, steps, det) + &obstacle),
    );
    let mut sim = simulation(&path, &dir.join("out"));
    while !sim.done() {
        sim.step().unwrap();
    }
    let t = steps as f64 * dt;
    let c = sim.counts.pair_collisions;
    let n_real = sim.particles.len() as f64 * sim.particles.weight;
    let measured = 2.0 * c as f64 * sim.particles.weight / n_real / t;
    let fluid = size.powi(3) - 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let theory = n_real / fluid * std::f64::consts::PI * d * d * 4.0 * v / 3.0;
    println!(
        "{c} collisions, {measured:.1} /s against {theory:.1} /s ({:+.2} %); {} wall hits",
        100.0 * (measured / theory - 1.0),
        sim.counts.wall_collisions
    );
    assert!(sim.counts.wall_collisions > 1000);
    assert!(
        (measured / theory - 1.0).abs() < 0.02,
        "{measured} vs {theory}"
    );
}

/// The reordering of the store by cell never takes more than 5 bytes a particle beyond
/// what the run holds (the budget of `dsmc_ntc`), from the first sort of a store filled at
/// random (by cycles, with no memory) to the later ones (a ring per field): a small store,
/// whose particles cross a larger share of it between reorderings, is reordered sooner
/// than every `sort_every` = 8 steps. Every particle is kept and energy is conserved.
#[test]
fn reordering_the_store_stays_within_its_memory_budget() {
    // 3e4 particles of 10 um at volume fraction 0.004, 11^3 cells of about 20, moving
    // about 0.4 of a cell a step
    let (d, phi, v) = (1e-5, 0.004, 100.0);
    let n_dens = phi * 6.0 / (std::f64::consts::PI * d * d * d);
    let size = (3e4 / n_dens).cbrt();
    let dt = 0.4 * size / 11.0 / v;
    let det = "type = \"dsmc_ntc\"\nsampler = { type = \"bird\" }\nmodel = { type = \"hard_sphere\", restitution = 1.0 }\ncells = [11, 11, 11]\nsort_every = 8";
    let dir = scratch("dsmc_reorder_budget");
    let path = write_case(&dir, "case.toml", &case(size, d, phi, v, dt, 40, det));
    let mut sim = simulation(&path, &dir.join("out"));
    let n = sim.particles.len();
    assert!((29_000..31_000).contains(&n), "{n}");
    let e0 = sim.particles.totals(&sim.scene.species).kinetic_energy;
    let (mut since, mut early, mut reorders) = (0u64, 0, 0);
    while !sim.done() {
        sim.step().unwrap();
        let extra = sim.peak_bytes() - sim.memory_bytes();
        assert!(
            extra as f64 <= 5.0 * n as f64,
            "step {}: {extra} bytes beyond the held {}",
            sim.scene.steps,
            sim.memory_bytes()
        );
        let now = sim.scene.detector.save_state()["since_sort"]
            .as_u64()
            .unwrap();
        if now == 0 {
            reorders += 1;
            if since + 1 < 8 {
                early += 1;
            }
        }
        since = now;
    }
    assert!(
        reorders >= 5 && early >= 3,
        "{reorders} reorderings, {early} early"
    );
    let mut ids = sim.particles.id.to_vec();
    ids.sort_unstable();
    assert!(ids.iter().enumerate().all(|(k, &i)| i == k as u64));
    let e1 = sim.particles.totals(&sim.scene.species).kinetic_energy;
    assert!((e1 - e0).abs() <= 1e-12 * e0, "{e0} -> {e1}");
    assert!(sim.counts.pair_collisions > 0);
}

/// A step far too long for the cells' collision rate stops with an error naming the cell
/// and its expected attempts, 0.5 (N_c - 1) F (sigma g)_max dt / V_c a particle, with
/// (sigma g)_max = pi d^2 2 v at the first step (equal speeds v); it looped through them
/// (at dt = 1e300 s, forever). With `max_attempts` raised, the same step runs.
#[test]
fn a_step_far_too_long_for_the_cells_stops_with_an_error_naming_the_cell() {
    let (size, d, v, dt) = (3e-4, 1e-5, 100.0, 0.05);
    let run = |extra: &str| {
        let det = format!(
            "type = \"dsmc_ntc\"\nsampler = {{ type = \"bird\" }}\nmodel = {{ type = \"hard_sphere\", restitution = 1.0 }}\ncells = [2, 2, 2]\n{extra}"
        );
        let dir = scratch(&format!("dsmc_attempts{}", extra.len()));
        let path = write_case(&dir, "case.toml", &case(size, d, 5e-3, v, dt, 1, &det));
        let mut sim = simulation(&path, &dir.join("out"));
        let e0 = sim.particles.totals(&sim.scene.species).kinetic_energy;
        sim.step().map(|()| {
            let e1 = sim.particles.totals(&sim.scene.species).kinetic_energy;
            (sim.counts.pair_collisions, e0, e1)
        })
    };
    let msg = run("").unwrap_err().to_string();
    for w in [
        "dsmc_ntc: cell [",
        "] of [2, 2, 2] asks for ",
        "collision attempts in step 0 (t = 0e0 s) for its ",
        "more than max_attempts = 1000 a particle",
        "shorten dt, or raise max_attempts",
    ] {
        assert!(msg.contains(w), "`{w}` missing from: {msg}");
    }
    let num = |after: &str, before: &str| -> f64 {
        let s = &msg[msg.find(after).unwrap() + after.len()..];
        s[..s.find(before).unwrap()].parse().unwrap()
    };
    let attempts = num("asks for ", " collision");
    let nc = num("for its ", " particles");
    let cell = (size / 2.0f64).powi(3);
    let expected = 0.5 * (nc - 1.0) * std::f64::consts::PI * d * d * 2.0 * v * dt / cell;
    // the carried fraction adds less than one attempt
    assert!(
        (attempts / nc - expected).abs() <= expected * 1e-3 + 1.0 / nc,
        "{} attempts a particle, expected {expected}",
        attempts / nc
    );
    assert!(attempts / nc > 1000.0);
    let (pairs, e0, e1) = run("max_attempts = 1e5").unwrap();
    assert!(pairs > 0);
    assert!((e1 / e0 - 1.0).abs() < 1e-12, "{e0} -> {e1}");
}

/// The plug points get a cell's attempts in batches whose pairs share no particle, so
/// each attempt still sees the velocities left by the earlier collisions of its cell:
/// batches of one attempt (Bird's one-by-one loop) and of the default 64 give the same
/// bits, in a box dense enough for many attempts a cell, with friction (spins) and
/// several collisions of one particle in a step.
#[test]
fn batches_of_one_attempt_give_the_same_bits_as_batches_of_sixty_four() {
    let run = |batch: u32| {
        let det = format!(
            "type = \"dsmc_ntc\"\nsampler = {{ type = \"bird\" }}\nmodel = {{ type = \"hard_sphere\", restitution = 0.7, friction = 0.3 }}\ncells = [3, 3, 3]\nbatch = {batch}"
        );
        let text = case(1e-3, 2e-5, 0.02, 1.0, 2e-5, 10, &det);
        let dir = scratch(&format!("dsmc_batch_{batch}"));
        let path = write_case(&dir, "case.toml", &text);
        let mut sim = simulation(&path, &dir.join("out"));
        let mut events = 0;
        while !sim.done() {
            sim.step().unwrap();
            events += sim.log().step.pair_collisions;
        }
        let p = &sim.particles;
        let bits = |v: &[dusty::Vec3]| -> Vec<[u64; 3]> {
            v.iter()
                .map(|v| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()])
                .collect()
        };
        (
            bits(&p.vel),
            bits(&p.omega),
            events,
            sim.counts.pair_collisions,
        )
    };
    let one = run(1);
    let many = run(64);
    assert!(!one.1.is_empty(), "spins are tracked");
    // many collisions a cell: most batches of 64 are cut by a shared particle
    assert!(one.3 > 1000, "{} collisions", one.3);
    assert_eq!(one, many);
}

/// The acceptance is a plug point by type: an acceptance of half NTC's probability,
/// given to the engine with `Dsmc::with_plug_points`, collides about half as often as NTC
/// in the same dense box over a few steps (the gas has not yet relaxed: the rate is set by
/// the acceptance alone).
#[test]
fn a_plugged_acceptance_of_half_the_probability_halves_the_collisions() {
    use dusty::ntc::{Acceptance, CellSpec, Dsmc, Remainder, UniformPairs};
    use dusty::rng::Stream;
    use rand::RngExt;
    #[derive(Debug)]
    struct Half;
    impl Acceptance for Half {
        fn test(&self, sg: &[f64], sg_max: &mut f64, rng: &mut Stream, ok: &mut [bool]) {
            for (&s, ok) in sg.iter().zip(ok) {
                *sg_max = sg_max.max(s);
                *ok = rng.random::<f64>() * *sg_max < 0.5 * s;
            }
        }
    }
    let run = |half: bool| {
        let det = "type = \"dsmc_ntc\"\nsampler = { type = \"bird\" }\nmodel = { type = \"hard_sphere\", restitution = 1.0 }\ncells = [3, 3, 3]";
        let text = case(1e-3, 2e-5, 0.02, 1.0, 2e-5, 3, det);
        let dir = scratch(&format!("dsmc_half_{half}"));
        let path = write_case(&dir, "case.toml", &text);
        let mut sim = simulation(&path, &dir.join("out"));
        if half {
            let plugs = (
                Box::new(dusty::plugins::cross_sections::HardSphereCrossSection) as _,
                Box::new(dusty::plugins::samplers::Bird) as _,
                Box::new(dusty::plugins::models::HardSphere::new(1.0, 0.0)) as _,
            );
            let engine = Dsmc::new(1.0, Remainder::Carry, 8, CellSpec::Count([3, 3, 3]), plugs);
            sim.scene.detector = Box::new(engine.with_plug_points(UniformPairs, Half));
        }
        while !sim.done() {
            sim.step().unwrap();
        }
        sim.counts.pair_collisions as f64
    };
    let (ntc, half) = (run(false), run(true));
    assert!(ntc > 1000.0, "{ntc}");
    let ratio = half / ntc;
    assert!((ratio - 0.5).abs() < 0.08, "ratio {ratio} ({half} / {ntc})");
}
