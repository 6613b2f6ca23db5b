//! Particles in a uniform gas with Stokes drag against the exact solution
//! v(t) = u + (v0 - u) e^{-t/tau}, x(t) = x0 + u t + (v0 - u) tau (1 - e^{-t/tau}),
//! tau = rho_p d^2 / (18 mu), also far into the stiff range (tau much below dt).

mod common;
use common::boxes::PeriodicBox;
use common::{scratch, simulation, write_case};
use dusty::Vec3;

/// A box of 200 diameters with volume fraction 1e-4 (1528 particles at 50 m/s) in a
/// uniform gas, without collisions.
fn case(dt: f64, steps: u64, diameter: f64) -> String {
    let b = PeriodicBox {
        size: 200.0 * diameter,
        diameter,
        phi: 1e-4,
        speed: 50.0,
        dt,
        steps,
        every: steps,
    };
    let gas = "[gas]\ntype = \"uniform\"\ntemperature = 300.0\npressure = 1e5\n\
               velocity = [20.0, -5.0, 0.0]\nviscosity = 1.8e-5";
    b.case("type = \"none\"", gas)
}

/// Runs the case and compares every particle with the exact solution; returns the
/// largest relative velocity error.
fn max_velocity_error(dt: f64, steps: u64, d: f64, name: &str) -> f64 {
    let dir = scratch(name);
    let path = write_case(&dir, "case.toml", &case(dt, steps, d));
    let mut sim = simulation(&path, &dir.join("out"));
    let u = Vec3::new(20.0, -5.0, 0.0);
    let tau = 3987.0 * d * d / (18.0 * 1.8e-5);
    let x0 = sim.particles.pos.clone();
    let v0 = sim.particles.vel.clone();
    while !sim.done() {
        sim.step().unwrap();
    }
    let t = sim.time();
    let period = 200.0 * d;
    let mut worst: f64 = 0.0;
    for i in 0..sim.particles.len() {
        assert_eq!(
            sim.particles.id.get(i),
            i as u64,
            "no particle is lost or reordered"
        );
        let v = u + (v0[i] - u) * (-t / tau).exp();
        let x = x0[i] + u * t + (v0[i] - u) * tau * -(-t / tau).exp_m1();
        worst = worst.max((sim.particles.vel[i] - v).norm() / v.norm());
        let mut dx = sim.particles.pos[i] - x;
        for k in 0..3 {
            dx[k] -= period * (dx[k] / period).round();
        }
        assert!(
            dx.norm() < 1e-12 * (1.0 + x.norm()) + 1e-15,
            "position of {i}: {dx:?}"
        );
    }
    worst
}

#[test]
fn stokes_relaxation_matches_the_exponential_solution() {
    // 10 um: tau = 1.23 ms; 400 steps of 1 us.
    let e = max_velocity_error(1e-6, 400, 10e-6, "drag_smooth");
    assert!(e < 1e-12, "relative velocity error {e}");
}

#[test]
fn stiff_particles_relax_without_overshoot() {
    // 1 um: tau = 1.23e-5 s, a thousandth of the 1.23e-2 s step; to 1e-6 relative.
    let e = max_velocity_error(1.23e-2, 20, 1e-6, "drag_stiff");
    assert!(e < 1e-6, "relative velocity error {e}");
    // 0.1 um: tau = 1.23e-7 s, a thousandth of the 1.23e-4 s step.
    let e = max_velocity_error(1.23e-4, 20, 0.1e-6, "drag_stiff_small");
    assert!(e < 1e-9, "relative velocity error {e}");
}

/// Rubinow-Keller lift: over one step the lift acceleration a_L = (3/4) (rho_g / rho_p)
/// (Omega_rel x w), Omega_rel = -omega_p in a gas at rest, w = u - v, acts as a constant
/// acceleration, so the velocity differs from the lift-free step by exactly
/// dt phi1(k dt) a_L; for backspin (omega along +z, motion along +x) it points up (+y).
#[test]
fn the_lift_on_a_spinning_particle_is_the_rubinow_keller_force() {
    let d = 10e-6;
    let dt = 1e-6;
    let run = |lift: bool| {
        let dir = scratch(if lift { "lift_on" } else { "lift_off" });
        let text = case(dt, 1, d)
            .replace("velocity = [20.0, -5.0, 0.0]", "velocity = [0.0, 0.0, 0.0]")
            + &format!("[forces]\nrotation = true\nlift = {lift}\n");
        let path = write_case(&dir, "case.toml", &text);
        let mut sim = simulation(&path, &dir.join("out"));
        for i in 0..sim.particles.len() {
            sim.particles.vel[i] = Vec3::new(50.0, 0.0, 0.0);
            sim.particles.omega[i] = Vec3::new(0.0, 0.0, 1e4);
        }
        sim.step().unwrap();
        sim.particles.vel[0]
    };
    let (with, without) = (run(true), run(false));
    let rho_g = 1e5 / (287.05 * 300.0);
    let k = 18.0 * 1.8e-5 / (3987.0 * d * d);
    let phi1 = -(-k * dt).exp_m1() / (k * dt);
    let a = 0.75 * rho_g / 3987.0 * Vec3::new(0.0, 0.0, -1e4).cross(&Vec3::new(-50.0, 0.0, 0.0));
    let want = dt * phi1 * a;
    assert!(want.y > 0.0);
    let got = with - without;
    assert!(
        (got - want).norm() < 1e-6 * want.norm(),
        "{got:?} vs {want:?}"
    );
}
