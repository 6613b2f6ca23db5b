//! `dem_exact` against a brute-force reference: all pairs tested after every event and
//! in tiny time windows (so short that the minimum image at a window's start is the image
//! of every contact in it), no cell list. On random small systems in a periodic box both
//! must find the same collisions, in the same order, at the same times, with the same
//! states after them. Hard-sphere gases are chaotic: a rounding difference of 1e-16 grows
//! by about (free path / diameter) at each collision along a chain, so the comparison allows
//! 1e-7 of the run time and 1e-6 of the speeds after chains of several collisions, and
//! 1e-12 where a chain has one or two links (`first_collisions_agree_to_rounding`).
//!
//! Every comparison runs dusty twice: on one thread, and on three threads with the events
//! in speculative batches from two particles on (`set_speculative_batches_from`, the
//! parallel path of docs/theory.md section 13). The two must be the same bits, and the
//! batches must have kept events where the system is large enough to hold particles apart.

mod common;
use common::boxes::PeriodicBox;
use common::{scratch, write_case};
use dusty::Vec3;
use dusty::event_loop::linear_eps;
use dusty::plugin::{CollisionModel, Impact};
use dusty::plugins::models::HardSphere;
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};

const D: f64 = 1e-4; // particle diameter (m)

struct System {
    l: f64,
    pos: Vec<Vec3>,
    vel: Vec<Vec3>,
}

/// Random non-overlapping positions (at least 1 % of a diameter apart), random velocities.
fn system(n: usize, seed: u64, speed_spread: f64) -> System {
    system_in(1e-3, n, seed, speed_spread)
}

fn system_in(l: f64, n: usize, seed: u64, speed_spread: f64) -> System {
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut pos: Vec<Vec3> = Vec::new();
    while pos.len() < n {
        let p = Vec3::from_fn(|_, _| rng.random_range(0.0..l));
        if pos.iter().all(|q| min_image(p - q, l).norm() > 1.01 * D) {
            pos.push(p);
        }
    }
    let vel = (0..n)
        .map(|_| {
            let s = 1.0 + speed_spread * rng.random_range(0.0..1.0);
            Vec3::from_fn(|_, _| rng.random_range(-1.0..1.0)) * s
        })
        .collect();
    System { l, pos, vel }
}

fn min_image(mut d: Vec3, l: f64) -> Vec3 {
    for k in 0..3 {
        d[k] -= l * (d[k] / l).round();
    }
    d
}

/// (time, lower id, higher id)
type Collision = (f64, u64, u64);

/// The brute-force reference: returns the collisions and the final velocities.
fn reference(sys: &System, e: f64, t_end: f64) -> (Vec<Collision>, Vec<Vec3>) {
    let model = HardSphere::new(e, 0.0);
    let mass = 1.0;
    let (mut pos, mut vel) = (sys.pos.clone(), sys.vel.clone());
    let n = pos.len();
    let mut t = 0.0;
    let mut out = Vec::new();
    while t < t_end {
        // a window in which no pair moves by more than a fifth of the box
        let vmax = vel.iter().map(|v| v.norm()).fold(0.0, f64::max);
        let window = (0.2 * sys.l / (2.0 * vmax)).min(t_end - t);
        let mut best: Option<(f64, usize, usize)> = None;
        for i in 0..n {
            for j in i + 1..n {
                let a0 = min_image(pos[j] - pos[i], sys.l);
                // dusty's approach-speed floor: a pair left touching by a near-plastic
                // collision approaches at a rounding error (1e-17 m/s) that no collision
                // can undo, and would be collided forever
                let v_eps = 1e-10 * (vel[i].abs().max() + vel[j].abs().max());
                if let Some(s) = linear_eps(a0, vel[j] - vel[i], D, window, v_eps) {
                    if best.is_none_or(|b| s < b.0) {
                        best = Some((s, i, j));
                    }
                }
            }
        }
        let Some((s, i, j)) = best else {
            for k in 0..n {
                pos[k] += window * vel[k];
            }
            t = if window >= t_end - t {
                t_end
            } else {
                t + window
            };
            continue;
        };
        for k in 0..n {
            pos[k] += s * vel[k];
        }
        t += s;
        let nrm = min_image(pos[j] - pos[i], sys.l).normalize();
        let mut im = [Impact {
            n: nrm,
            v1: vel[i],
            v2: vel[j],
            m1: mass,
            m2: mass,
            a1: 0.5 * D,
            a2: 0.5 * D,
            ..Default::default()
        }];
        model.collide(&mut im);
        vel[i] = im[0].v1;
        vel[j] = im[0].v2;
        out.push((t, i as u64, j as u64));
        assert!(
            out.len() < 1000 * n,
            "the reference is stuck: {} collisions of {n} particles by t = {t:e}, last {:?}",
            out.len(),
            &out[out.len() - 4..]
        );
    }
    (out, vel)
}

/// dusty's `dem_exact` on the same system, in `steps` steps: on one thread and on three
/// with speculative batches, which must agree bit for bit. Returns the collisions and the
/// final velocities.
fn dusty_run(
    sys: &System,
    e: f64,
    t_end: f64,
    steps: u64,
    name: &str,
) -> (Vec<Collision>, Vec<Vec3>) {
    dusty_run_batched(sys, e, t_end, steps, name).0
}

/// [`dusty_run`], also returning how many events the three-thread run kept from its
/// speculative batches.
fn dusty_run_batched(
    sys: &System,
    e: f64,
    t_end: f64,
    steps: u64,
    name: &str,
) -> ((Vec<Collision>, Vec<Vec3>), usize) {
    dusty::event_loop::set_speculative_batches_from(2);
    let on = |threads: usize, tag: &str| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| dusty_run_once(sys, e, t_end, steps, &format!("{name}_{tag}")))
    };
    let (one, none) = on(1, "t1");
    let (three, kept) = on(3, "t3");
    assert_eq!(none, 0, "one thread takes no batch");
    let bits = |r: &(Vec<Collision>, Vec<Vec3>)| {
        let c: Vec<_> = r.0.iter().map(|c| (c.0.to_bits(), c.1, c.2)).collect();
        let v: Vec<_> = r.1.iter().map(|v| v.map(f64::to_bits)).collect();
        (c, v)
    };
    assert!(
        bits(&one) == bits(&three),
        "one thread against three with speculative batches:\n{:?}\n{:?}",
        one.0,
        three.0
    );
    (one, kept)
}

/// One run of `dem_exact` on the system in the current thread pool; returns the
/// collisions, the final velocities and the events kept from speculative batches.
fn dusty_run_once(
    sys: &System,
    e: f64,
    t_end: f64,
    steps: u64,
    name: &str,
) -> ((Vec<Collision>, Vec<Vec3>), usize) {
    let n = sys.pos.len();
    let l = sys.l;
    let phi = n as f64 * std::f64::consts::PI * D.powi(3) / 6.0 / l.powi(3);
    let dt = t_end / steps as f64;
    // the box of `common::boxes` (its density is not the reference's unit mass: equal
    // spheres collide alike whatever their mass)
    let b = PeriodicBox {
        size: l,
        diameter: D,
        phi,
        speed: 1.0,
        dt,
        steps,
        every: 1_000_000,
    };
    let det =
        format!("type = \"dem_exact\"\nmodel = {{ type = \"hard_sphere\", restitution = {e:e} }}");
    let text = b.case(&det, "");
    let dir = scratch(name);
    let path = write_case(&dir, "case.toml", &text);
    let mut sim = common::simulation(&path, &dir.join("out"));
    assert_eq!(sim.particles.len(), n);
    for i in 0..n {
        sim.particles.pos[i] = sys.pos[i];
        sim.particles.vel[i] = sys.vel[i];
        assert_eq!(sim.particles.id.get(i), i as u64);
    }
    let mut out = Vec::new();
    let mut kept = 0;
    while !sim.done() {
        sim.step().unwrap();
        let det: &mut dyn std::any::Any = sim.scene.detector.as_mut();
        let dem: &mut dusty::event_loop::Dem = det.downcast_mut().expect("dem_exact");
        kept += dem.batch_counts()[2];
        let ids = &sim.particles.id;
        for ev in &sim.log().pairs {
            let (a, b) = (ids.get(ev.i), ids.get(ev.j));
            out.push((ev.time, a.min(b), a.max(b)));
        }
    }
    let mut vel = vec![Vec3::zeros(); n];
    for i in 0..n {
        vel[sim.particles.id.get(i) as usize] = sim.particles.vel[i];
    }
    ((out, vel), kept)
}

/// Compares dusty with the reference; returns the events kept from speculative batches.
fn compare(sys: &System, e: f64, t_end: f64, steps: u64, tol: f64, name: &str) -> usize {
    let (want, vel_ref) = reference(sys, e, t_end);
    let ((got, vel), kept) = dusty_run_batched(sys, e, t_end, steps, name);
    let show = || format!("reference {want:?}\n dusty    {got:?}");
    assert_eq!(want.len(), got.len(), "number of collisions\n{}", show());
    for (w, g) in want.iter().zip(&got) {
        assert_eq!((w.1, w.2), (g.1, g.2), "pair order\n{}", show());
        assert!(
            (w.0 - g.0).abs() <= tol * t_end,
            "time {} vs {}\n{}",
            w.0,
            g.0,
            show()
        );
    }
    for (a, b) in vel_ref.iter().zip(&vel) {
        assert!(
            (a - b).norm() <= 10.0 * tol * (1.0 + a.norm()),
            "velocity {a:?} vs {b:?}"
        );
    }
    kept
}

proptest! {
    #![proptest_config(common::prop_config(48))]

    #[test]
    fn dem_exact_finds_the_reference_collisions(
        n in prop_oneof![2usize..40, 64usize..120],
        seed in any::<u64>(),
        // e >= 0.2: below about 0.07 three particles in a row undergo inelastic collapse
        // (collisions at times converging geometrically), whose count at the rounding
        // limit is not a property of the method; `dem_physics` tests collapse itself
        e in prop_oneof![Just(1.0), Just(0.5), 0.2f64..1.0],
        steps in 30u64..60,
        spread in prop_oneof![Just(0.0), Just(5.0)],
    ) {
        let sys = system(n, seed, spread);
        // about one collision per particle, so chains stay short (see the module docs)
        let t_end = 5e-4 * 20.0 / (n.max(20) as f64) / (1.0 + 0.5 * spread);
        compare(&sys, e, t_end, steps, 1e-7, &format!("dem_ref_{seed}_{n}_{steps}"));
    }
}

#[test]
fn a_dense_system_with_fast_outliers_and_many_steps() {
    // 100 particles at volume fraction 0.05, speeds spread over 1..6: the fastest tenth
    // are "big" in the broad phase, and some slow ones are promoted during a step.
    let sys = system(100, 12345, 5.0);
    compare(&sys, 1.0, 3e-4, 16, 1e-7, "dem_ref_dense");
}

#[test]
fn a_larger_box_with_many_cells() {
    // 400 particles in a box of 25 diameters: a grid of about 10 cells per axis.
    for seed in 0..3 {
        let sys = system_in(2.5e-3, 400, 77 + seed, 2.0);
        let kept = compare(&sys, 0.8, 3e-4, 12, 1e-7, &format!("dem_ref_large_{seed}"));
        // the parallel path was taken: events kept from batches of two or more
        assert!(
            kept > 0,
            "seed {seed}: no event kept from a speculative batch"
        );
    }
}

#[test]
fn first_collisions_agree_to_rounding() {
    // Short runs: each particle collides at most a couple of times.
    for seed in 0..20 {
        let sys = system(30, 1000 + seed, 0.0);
        compare(&sys, 0.7, 1e-4, 5, 1e-12, &format!("dem_ref_short_{seed}"));
    }
}

#[test]
fn a_near_plastic_pair_left_touching_is_not_collided_forever() {
    // Found by the property test on CI: with e = 0.0093 pair (3, 97) is left overlapping by
    // 3e-20 m and approaching at 3.5e-17 m/s, below what a velocity of 1 m/s can resolve;
    // a reference without the approach-speed floor collided it forever.
    let sys = system(105, 5203000863181279376, 0.0);
    let t_end = 5e-4 * 20.0 / 105.0;
    compare(
        &sys,
        9.268815577941458e-3,
        t_end,
        58,
        1e-7,
        "dem_ref_near_plastic",
    );
}

#[test]
fn a_head_on_pair_across_the_periodic_boundary() {
    // Two particles either side of the x faces, closing across them.
    let l = 1e-3;
    let sys = System {
        l,
        pos: vec![
            Vec3::new(0.05 * l, 0.5 * l, 0.5 * l),
            Vec3::new(0.9 * l, 0.5 * l, 0.5 * l),
        ],
        vel: vec![Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0)],
    };
    let (got, vel) = dusty_run(&sys, 1.0, 1e-4, 4, "dem_ref_across");
    // gap 0.15 L = 1.5e-4 m minus D = 0.5e-4 m at closing speed 2: t = 2.5e-5 s
    assert_eq!(got.len(), 1);
    assert!((got[0].0 - 2.5e-5).abs() < 1e-18, "{got:?}");
    assert_eq!(vel[0], Vec3::new(1.0, 0.0, 0.0));
    assert_eq!(vel[1], Vec3::new(-1.0, 0.0, 0.0));
}
