//! The sphere scene: exact wall contact times, no particle inside the body for any
//! method, inflow, and the impact statistics that ballistic particles must give.

mod common;
use common::{
    SPHERE_BOX_AND_PARTICLES, SPHERE_OBSTACLE, SPHERE_SHOCK_LAYER, scratch, simulation, write_case,
};
use dusty::Vec3;
use dusty::plugin::{Obstacle, Segment};
use dusty::plugins::obstacles::SphereObstacle;
use proptest::prelude::*;

const R: f64 = 0.03;

/// The contact time of a straight path with the inflated sphere, from the impact
/// parameter: s = (-(a0.e) - sqrt(D^2 - b^2)) / |v| with b = |a0 x e|, e = v / |v|.
fn analytic(r0: Vec3, v: Vec3, d: f64) -> Option<f64> {
    let e = v.normalize();
    let along = -r0.dot(&e);
    let b2 = r0.cross(&e).norm_squared();
    if along <= 0.0 || b2 >= d * d {
        return None;
    }
    Some((along - (d * d - b2).sqrt()) / v.norm())
}

proptest! {
    #![proptest_config(common::prop_config(5000))]

    #[test]
    fn straight_contact_times_are_exact(
        x in -0.2f64..-0.04, y in -0.05f64..0.05, z in -0.05f64..0.05,
        speed in 10.0f64..3000.0, a in 1e-7f64..1e-4,
        dir in (0.0f64..0.3, 0.0f64..1.0),
    ) {
        let sphere = SphereObstacle { center: Vec3::zeros(), radius: R };
        let r0 = Vec3::new(x, y, z);
        // aimed roughly at the sphere
        let v = speed * (-r0.normalize() + 0.3 * dusty::math::unit_from_uniform(dir.0, dir.1)).normalize();
        let got = sphere.first_hit(&Segment::linear(r0, v), a, 1.0).map(|h| h.s);
        let want = analytic(r0, v, R + a);
        match (got, want) {
            (Some(g), Some(w)) => prop_assert!((g - w).abs() <= 1e-12 * w, "{} vs {}", g, w),
            (None, None) => {}
            _ => {
                // only tangent paths may disagree, at the last bits of the impact parameter
                let e = v.normalize();
                let b = r0.cross(&e).norm();
                prop_assert!((b - (R + a)).abs() < 1e-12 * R, "{:?} vs {:?}", got, want);
            }
        }
    }

    #[test]
    fn grazing_contacts_are_exact(off in 1e-7f64..1e-3, x in -0.2f64..-0.05, speed in 100.0f64..2000.0) {
        // impact parameter D (1 - off): a hit close to tangency (off = 1e-7 is 3 nm from it)
        let sphere = SphereObstacle { center: Vec3::zeros(), radius: R };
        let a = 5e-6;
        let d = R + a;
        let r0 = Vec3::new(x, d * (1.0 - off), 0.0);
        let v = Vec3::new(speed, 0.0, 0.0);
        let hit = sphere.first_hit(&Segment::linear(r0, v), a, 1.0).unwrap();
        let w = analytic(r0, v, d).unwrap();
        prop_assert!((hit.s - w).abs() <= 1e-12 * w, "{} vs {}", hit.s, w);
        prop_assert!(((hit.center - sphere.center).norm() - d).abs() < 1e-12 * d);
        // tangent (to the last bits) and beyond: no hit
        let miss = Vec3::new(x, d * (1.0 + 1e-13), 0.0);
        prop_assert!(sphere.first_hit(&Segment::linear(miss, v), a, 1.0).is_none());
    }

    #[test]
    fn curved_contact_times_match_a_fine_bisection(
        x in -0.1f64..-0.04, y in -0.03f64..0.03, g in -1e7f64..1e7,
    ) {
        let sphere = SphereObstacle { center: Vec3::zeros(), radius: R };
        let a = 5e-6;
        let seg = Segment { r0: Vec3::new(x, y, 0.0), r1: Vec3::new(1500.0, 0.0, 0.0), r2: Vec3::new(0.0, g, 0.0) };
        let f = |s: f64| (seg.position(s) - sphere.center).norm() - (R + a);
        let s_max = 1e-4;
        match sphere.first_hit(&seg, a, s_max) {
            Some(h) => {
                prop_assert!(f(h.s).abs() < 1e-13, "distance at the hit {}", f(h.s));
                // nothing earlier: sampled finely, the path stays outside before the hit
                for k in 0..2000 {
                    let s = h.s * k as f64 / 2000.0;
                    prop_assert!(f(s) > -1e-13, "inside at {} before the hit at {}", s, h.s);
                }
            }
            None => {
                for k in 0..=4000 {
                    let s = s_max * k as f64 / 4000.0;
                    prop_assert!(f(s) > -1e-9, "missed a hit near {}", s);
                }
            }
        }
    }
}

fn sphere_case(collisions: &str, gas: &str, steps: u64, extra: &str) -> String {
    format!(
        r#"
[run]
dt = "0.1 us"
steps = {steps}

{SPHERE_BOX_AND_PARTICLES}
{gas}

[collisions]
{collisions}

{SPHERE_OBSTACLE}
[output]
every = {steps}

{extra}
"#
    )
}

const SHOCK: &str = SPHERE_SHOCK_LAYER;

#[test]
fn no_particle_is_ever_inside_the_body() {
    let methods = [
        "type = \"none\"\nfactor = 20000",
        "type = \"dem_probe\"\nfactor = 20000\nmodel = { type = \"hard_sphere\", restitution = 0.5 }",
        "type = \"dsmc_ntc\"\nfactor = 20000\nsampler = { type = \"bird\" }\nmodel = { type = \"hard_sphere\", restitution = 0.5 }\ncell_size = \"4 mm\"",
    ];
    for (k, m) in methods.iter().enumerate() {
        let dir = scratch(&format!("sphere_inside_{k}"));
        let path = write_case(&dir, "case.toml", &sphere_case(m, SHOCK, 400, ""));
        let mut sim = simulation(&path, &dir.join("out"));
        let a = 5e-6;
        let mut worst = f64::INFINITY;
        while !sim.done() {
            sim.step().unwrap();
            for p in &sim.particles.pos {
                worst = worst.min(p.norm() - (R + a));
            }
        }
        assert!(
            sim.counts.wall_collisions > 1000,
            "{m}: {} hits",
            sim.counts.wall_collisions
        );
        assert!(worst >= -1e-12 * R, "{m}: a particle {worst:e} m inside");
    }
}

#[test]
fn inflow_enters_at_the_exact_mean_rate_without_a_gap() {
    // No obstacle, no gas: a box fed through x_min at 100 m/s; after 40 steps the particles
    // fill x_min..x_min + 40 v dt uniformly, and their number is rate * t within one.
    let text = r#"
[run]
dt = "1 us"
steps = 40

[domain]
type = "box"
min = [0, 0, 0]
max = [0.01, 0.002, 0.002]
faces = { x_min = "inflow", x_max = "outflow", y = "periodic", z = "periodic" }

[particles]
material = { density = 3987.0, heat_capacity = 753.0 }
diameter = "10 um"
inflow = { volume_fraction = 1e-3, velocity = [100.0, 0, 0] }
"#;
    let dir = scratch("sphere_inflow");
    let path = write_case(&dir, "case.toml", text);
    let mut sim = simulation(&path, &dir.join("out"));
    while !sim.done() {
        sim.step().unwrap();
    }
    let vp = std::f64::consts::PI * 1e-15 / 6.0;
    let rate = 1e-3 / vp * 100.0 * 0.002 * 0.002; // per second
    let want = rate * 40e-6;
    let n = sim.particles.len() as f64;
    assert!((n - want).abs() <= 1.0, "{n} particles, expected {want}");
    // uniform in x over the 4 mm filled: 8 slices, chi-square with 7 dof below 24.3
    let mut bins = [0.0; 8];
    for p in &sim.particles.pos {
        assert!(p.x >= 0.0 && p.x <= 4e-3 + 1e-12, "{}", p.x);
        bins[((p.x / 0.5e-3) as usize).min(7)] += 1.0;
    }
    let e = n / 8.0;
    let chi2: f64 = bins.iter().map(|b| (b - e) * (b - e) / e).sum();
    assert!(chi2 < 24.3, "{bins:?}");
}

/// Ballistic particles (the gas moving with them: no drag) on a sphere: a band
/// [t1, t2] of polar angle receives the flux n V cos(theta) over its area, so
/// intensity = (cos t1 + cos t2) / 2, and every particle arrives at speed V with normal
/// component V cos(theta): normal_velocity = (2/3) (c1^3 - c2^3) / (c1^2 - c2^2), and
/// energy_flux = intensity (derived). Checked within 4 standard errors of the samples.
/// Every impact is a first impact.
#[test]
fn ballistic_particles_give_the_ballistic_impact_statistics() {
    let gas = "[gas]\ntype = \"uniform\"\naltitude = \"10 km\"\nvelocity = [\"1796.8 m/s\", 0, 0]";
    // the first particles reach the equator (x = 0, 4 cm from the inflow) after 22 us
    let extra = "[[diagnostics]]\ntype = \"surface\"\nstart = \"24 us\"\nbands = 9";
    let dir = scratch("sphere_ballistic");
    let path = write_case(
        &dir,
        "case.toml",
        &sphere_case("type = \"none\"\nfactor = 400", gas, 420, extra),
    );
    let out = dir.join("out");
    common::run_case(&path, &out);
    let text = std::fs::read_to_string(out.join("surface.csv")).unwrap();
    for line in text.lines().skip(1) {
        let f: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let (c1, c2) = (f[0].to_radians().cos(), f[1].to_radians().cos());
        let count = f[3];
        let intensity = 0.5 * (c1 + c2);
        let vn = 2.0 / 3.0 * (c1.powi(3) - c2.powi(3)) / (c1 * c1 - c2 * c2);
        let tol = 4.0 / count.sqrt();
        assert!(count > 500.0, "{line}");
        assert!(
            (f[4] / intensity - 1.0).abs() < tol,
            "intensity {line}: want {intensity}"
        );
        // the mean of cos(theta) over the band's impacts: spread about (c1 - c2) / sqrt(12)
        let tol_vn = 4.0 * (c1 - c2) / (12.0 * count).sqrt() + 1e-9;
        assert!(
            (f[5] - vn).abs() < tol_vn,
            "normal velocity {line}: want {vn}"
        );
        assert!((f[6] / f[4] - 1.0).abs() < 1e-6, "energy flux {line}");
        // straight paths off a convex body never return: every impact is a first one
        assert_eq!(
            (f[8], f[9], f[10], f[11]),
            (f[3], f[4], f[5], f[6]),
            "{line}"
        );
        assert_eq!((f[12], f[13], f[14], f[15]), (0.0, 0.0, 0.0, 0.0), "{line}");
    }
}

#[test]
fn the_shock_layer_slows_particles_before_the_stagnation_point() {
    let extra = "[[diagnostics]]\ntype = \"surface\"\nstart = \"12 us\"\nbands = 18";
    let dir = scratch("sphere_shock");
    let path = write_case(
        &dir,
        "case.toml",
        &sphere_case("type = \"none\"\nfactor = 2000", SHOCK, 300, extra),
    );
    let out = dir.join("out");
    common::run_case(&path, &out);
    let text = std::fs::read_to_string(out.join("surface.csv")).unwrap();
    let first: Vec<f64> = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    // mean normal impact speed in the first band (0-5 degrees) over V_inf
    println!(
        "stagnation band: normal speed / V_inf = {:.4} ({} impacts)",
        first[5], first[3]
    );
    assert!(first[5] > 0.75 && first[5] < 0.9, "{}", first[5]);
}

/// The discrete trajectories method and an unsteady collisionless run of the same scene
/// (shock layer, Henderson drag) give the same surface statistics: band by band within
/// four standard errors of the unsteady counts plus the trajectories' own discretisation
/// (one tube in the band's count), where both have enough impacts. The unsteady run
/// samples the steady window of the ready-made cases, 110-200 us (after the reflected
/// particles have settled: `tests/steady_window.rs`); the trajectories run until every
/// one has left. So are their first and repeat impacts (repeats: a particle reflected
/// near the axis that the shock layer turns back onto the nose).
#[test]
fn trajectories_agree_with_the_unsteady_collisionless_run() {
    let read = |dir: &std::path::Path| -> Vec<Vec<f64>> {
        std::fs::read_to_string(dir.join("surface.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    let dir = scratch("sphere_dtm");
    let dtm = write_case(
        &dir,
        "dtm.toml",
        &sphere_case(
            "type = \"trajectories\"\ngrid = [160, 160]",
            SHOCK,
            3000,
            "[[diagnostics]]\ntype = \"surface\"\nbands = 9",
        ),
    );
    let unsteady = write_case(
        &dir,
        "unsteady.toml",
        &sphere_case(
            "type = \"none\"\nfactor = 2000",
            SHOCK,
            2000,
            "[[diagnostics]]\ntype = \"surface\"\nstart = \"110 us\"\nbands = 9",
        ),
    );
    let opts = |o: &str| dusty::runner::RunOptions {
        out: Some(dir.join(o)),
        seed: None,
    };
    let t = std::time::Instant::now();
    let rd = dusty::run(&dtm, &opts("dtm")).unwrap();
    let t_dtm = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    dusty::run(&unsteady, &opts("unsteady")).unwrap();
    let t_unsteady = t.elapsed().as_secs_f64();
    println!(
        "trajectories {t_dtm:.2} s ({} steps), unsteady {t_unsteady:.2} s",
        rd.summary["steps"]
    );

    let (a, b) = (read(&dir.join("dtm")), read(&dir.join("unsteady")));
    let mut compared = 0;
    for (x, y) in a.iter().zip(&b) {
        println!(
            "{}-{} deg: intensity {:.4} vs {:.4}, first {:.4} vs {:.4}, repeat {:.4} vs {:.4} ({} impacts)",
            x[0], x[1], x[4], y[4], x[9], y[9], x[13], y[13], y[3]
        );
        if y[3] < 300.0 || x[3] < 50.0 {
            continue;
        }
        compared += 1;
        let tol = 4.0 / y[3].sqrt() + 1.0 / x[3];
        assert!((x[4] / y[4] - 1.0).abs() < tol, "intensity {x:?} vs {y:?}");
        assert!(
            (x[5] / y[5] - 1.0).abs() < tol,
            "normal velocity {x:?} vs {y:?}"
        );
        assert!(
            (x[6] / y[6] - 1.0).abs() < tol,
            "energy flux {x:?} vs {y:?}"
        );
        let tol = 4.0 / y[8].sqrt() + 1.0 / x[8];
        assert!(
            (x[9] / y[9] - 1.0).abs() < tol,
            "first impacts {x:?} vs {y:?}"
        );
        // repeat impacts: within 4 standard errors of the unsteady run's count, in units
        // of the free-stream flux
        let err = 4.0 * y[13] / y[12].max(1.0).sqrt() + x[13] / x[12].max(1.0) + 1e-3;
        assert!((x[13] - y[13]).abs() < err, "repeat impacts {x:?} vs {y:?}");
    }
    assert!(compared >= 6, "{compared} bands compared");
}

/// A steady run cut short: trajectories still in flight after the last step would still
/// hit the body, so the run says so in `summary.json` (and on stderr), instead of
/// handing back surface statistics that silently lack them; run to its end, it says
/// nothing.
#[test]
fn a_steady_run_cut_short_warns_that_trajectories_were_still_in_flight() {
    let dir = scratch("sphere_dtm_short");
    for (steps, warned) in [(60, true), (2000, false)] {
        let path = write_case(
            &dir,
            "dtm.toml",
            &sphere_case("type = \"trajectories\"\ngrid = [20, 20]", SHOCK, steps, ""),
        );
        let out = dusty::run(
            &path,
            &dusty::runner::RunOptions {
                out: Some(dir.join(format!("out{steps}"))),
                seed: None,
            },
        )
        .unwrap();
        let w = out.summary["warnings"].as_array().unwrap();
        let flying = w
            .iter()
            .any(|s| s.as_str().unwrap().contains("still in flight"));
        assert_eq!(flying, warned, "{steps} steps: {w:?}");
        assert_eq!(
            out.warnings.len(),
            usize::from(warned),
            "{:?}",
            out.warnings
        );
        // `dusty run` shows it once, on stderr
        let cli = common::dusty_out(&[
            "run",
            path.to_str().unwrap(),
            "--out",
            dir.join(format!("cli{steps}")).to_str().unwrap(),
        ]);
        assert!(cli.status.success());
        let err = String::from_utf8_lossy(&cli.stderr);
        assert_eq!(
            err.matches("still in flight").count(),
            usize::from(warned),
            "{err}"
        );
    }
}

/// A window that starts while the body is still being reached (from t = 0: the first
/// particles hit after 5.8 us, the last band after 19 us) gets the warning, with the
/// midpoint to start from and the steps to run, on the terminal and in `summary.json`.
#[test]
fn a_sampling_window_in_the_transient_is_a_warning_with_the_step_to_take() {
    let dir = scratch("sphere_unsettled");
    let path = write_case(
        &dir,
        "case.toml",
        &sphere_case(
            "type = \"none\"\nfactor = 4000",
            SHOCK,
            300,
            "[[diagnostics]]\ntype = \"surface\"",
        ),
    );
    let out = dir.join("out");
    let o = common::dusty_out(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    let want = "warning: surface: the second half of the sampling window (15 us to 30 us) differs from the first (0 us to 15 us) beyond its noise";
    assert!(err.contains(want), "{err}");
    assert!(
        err.contains("impacts at ") && !err.contains("inf %"),
        "{err}"
    );
    assert!(
        err.contains("sample later, from start = \"15 us\"") && err.contains("[run] steps = 450"),
        "{err}"
    );
    let s = common::summary(&out);
    let w = s["warnings"].as_array().unwrap();
    assert!(
        w.iter()
            .any(|w| w.as_str().unwrap().starts_with(&want[9..])),
        "{w:?}"
    );
}
