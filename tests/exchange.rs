//! The particles' exchange with the gas over a step (`dusty::exchange`), against what
//! drag gives in closed form, per particle and gathered on rings (`Deposit`). In a uniform gas at rest with Stokes drag (no body force)
//! the exponential integrator is exact and dv/dt = -k v with k = 18 mu / (rho_p d^2), so
//! the drag impulse of a particle over any flight is -m k (x1 - x0): over a step it is
//! -m k times the particle's displacement, whatever collisions, wall hits and reflections
//! happened along the way (the position is continuous through them). The gas receives
//! F m k (x1 - x0) from each computational particle of weight F. A collision's impulse
//! is of the order of m times the speed, a hundred times the drag's impulse here, so a
//! kick left out of the balance shows at once.
//!
//! The energy is checked in total: what the gas receives, plus what the collisions
//! dissipated, is what the particles lost.

mod common;
use common::boxes::PeriodicBox;
use common::{scratch, simulation, write_case};
use dusty::Vec3;
use dusty::exchange::{Deposit, RingGrid};
use std::collections::HashMap;

const D: f64 = 1e-5; // particle diameter (m)
const RHO_P: f64 = 3987.0; // particle density (kg/m^3)
const MU: f64 = 1.8e-5; // gas viscosity (Pa s)
/// The step (s) and the drag rate times it.
const DT: f64 = 1e-5;
/// The fill's speed (m/s).
const SPEED: f64 = 1.0;
/// What the closed form allows of the DEM and of wall hits, relative to the drag impulse of
/// a step at the fill's speed: both place a particle at an event on its path polynomial
/// r(s) = r0 + v0 s + r2 s^2 (docs/theory.md section 12), off the exact curve by up to
/// about (k dt)^2 / 40 of a step's travel, at each of its events, so the closed form's
/// displacement is off by as much; the velocities, from which the exchange is taken, are
/// the integrator's. A kick left out would be off by about 1 / (k dt) = 120.
const DEM_TOL: f64 = 10.0 * (18.0 * MU / (RHO_P * D * D) * DT) * (18.0 * MU / (RHO_P * D * D) * DT);
/// DSMC without a body moves particles only by the integrator (its collisions change
/// velocities at the step's end): the closed form holds to rounding.
const DSMC_TOL: f64 = 1e-8;

/// The gas at rest, Stokes drag, and `more` (tables appended).
fn still_gas(more: &str) -> String {
    format!(
        "[gas]\ntype = \"uniform\"\ntemperature = 300.0\npressure = 1e5\n\
         velocity = [0.0, 0.0, 0.0]\nviscosity = {MU:e}\n\n[forces]\ndrag = {{ type = \"stokes\" }}\n\n{more}"
    )
}

/// The Stokes drag rate k = 18 mu / (rho_p d^2) (1/s).
fn stokes_rate() -> f64 {
    18.0 * MU / (RHO_P * D * D)
}

/// Per id: position and specific kinetic energy |v|^2 / 2.
fn states(sim: &dusty::sim::Simulation) -> HashMap<u64, (Vec3, f64)> {
    let p = &sim.particles;
    (0..p.len())
        .map(|i| (p.id.get(i), (p.pos[i], 0.5 * p.vel[i].norm_squared())))
        .collect()
}

/// Runs `steps` steps of the case and checks every particle's momentum exchange against
/// F m k (x1 - x0) (minimum image across a periodic box of edge `period`) and the energy
/// in total. Returns the collisions and wall hits seen.
fn check(text: &str, name: &str, steps: u64, period: Option<f64>, tol: f64) -> (u64, u64) {
    let dir = scratch(name);
    let path = write_case(&dir, "case.toml", text);
    let mut sim = simulation(&path, &dir.join("out"));
    sim.measure_exchange().unwrap();
    let mass = RHO_P * std::f64::consts::PI * D.powi(3) / 6.0;
    let k = stokes_rate();
    let (mut pairs, mut walls) = (0, 0);
    // rings about the x axis through the box's centre, where the exchanges are gathered
    let grid = RingGrid {
        center: Vec3::from_element(2e-4),
        x: [-2e-4, 2e-4],
        r_max: 2e-4,
        n: [4, 3],
    };
    let mut deposit = Deposit::new(grid.clone());
    let mut want_cells = vec![[0.0; 3]; grid.cells()];
    for step in 0..steps {
        let before = states(&sim);
        sim.step().unwrap();
        let after = states(&sim);
        let f = sim.particles.weight;
        let ex = sim.exchange().expect("measured");
        assert!(!ex.is_empty());
        let (mut lost, mut given) = (0.0, 0.0);
        for x in ex {
            let (x0, e0) = before[&x.id];
            let Some(&(x1, e1)) = after.get(&x.id) else {
                // left through a face: its end is not known here, its deposit taken as is
                if let Some(c) = grid.cell_of(&x.position) {
                    let d = x.position - grid.center;
                    want_cells[c][0] += x.momentum.x;
                    want_cells[c][1] += (x.momentum.y * d.y + x.momentum.z * d.z) / d.y.hypot(d.z);
                }
                continue;
            };
            let mut dx = x1 - x0;
            if let Some(l) = period {
                dx = dx.map(|c| c - l * (c / l).round());
            }
            let want = f * mass * k * dx;
            // the drag impulse of a particle at the fill's speed over a step
            let scale = f * mass * k * DT * SPEED;
            assert!(
                (x.momentum - want).norm() <= tol * scale,
                "{name} step {step}, particle {}: momentum {:?}, drag gives {:?}",
                x.id,
                x.momentum,
                want
            );
            lost -= f * mass * (e1 - e0);
            given += x.energy;
            if let Some(c) = grid.cell_of(&x.position) {
                let d = x.position - grid.center;
                let r = d.y.hypot(d.z);
                want_cells[c][0] += want.x;
                want_cells[c][1] += (want.y * d.y + want.z * d.z) / r;
            }
        }
        deposit.add(ex, sim.scene.dt);
        let dissipated = sim.log().step.dissipated_pairs + sim.log().step.dissipated_walls;
        assert!(
            (given + dissipated - lost).abs() <= 1e-9 * lost.abs(),
            "{name} step {step}: the gas got {given:e} J, collisions dissipated {dissipated:e} J, \
             the particles lost {lost:e} J"
        );
        pairs += sim.log().step.pair_collisions;
        walls += sim.log().step.wall_collisions;
    }
    // cell by cell, what the deposit holds is what drag took from the particles there,
    // and its rates are those sums over the time and the rings' volumes
    let scale = want_cells.iter().map(|w| w[0].abs()).fold(0.0, f64::max);
    assert!(scale > 0.0);
    let rates = deposit.rates();
    for (c, (got, want)) in deposit.sums.iter().zip(&want_cells).enumerate() {
        for k in 0..2 {
            assert!(
                (got[k] - want[k]).abs() <= tol * scale,
                "{name}: cell {c} momentum {k}: {} deposited, drag took {}",
                got[k],
                want[k]
            );
        }
        let v = grid.volume(c / grid.n[0]);
        let t = steps as f64 * sim.scene.dt;
        assert!((rates[c][0] * v * t - got[0]).abs() <= 1e-12 * scale);
    }
    (pairs, walls)
}

/// A periodic box of 0.4 mm at volume fraction 0.05 (about 6000 particles of 10 um) at
/// 1 m/s, steps of 10 us (a diameter of travel, k dt = 0.008).
fn periodic(collisions: &str, more: &str) -> String {
    let b = PeriodicBox {
        size: 4e-4,
        diameter: D,
        phi: 0.05,
        speed: SPEED,
        dt: DT,
        steps: 10,
        every: 1000,
    };
    b.case(collisions, &still_gas(more))
}

#[test]
fn dem_exact_inelastic_exchanges_the_drag_impulse_of_each_particle() {
    let det = "type = \"dem_exact\"\nmodel = { type = \"hard_sphere\", restitution = 0.5 }";
    let (pairs, _) = check(
        &periodic(det, ""),
        "exchange_dem_exact",
        4,
        Some(4e-4),
        DEM_TOL,
    );
    assert!(pairs > 2000, "{pairs} collisions");
}

#[test]
fn dem_probe_and_dsmc_exchange_the_drag_impulse_of_each_particle() {
    let probe =
        "type = \"dem_probe\"\nfactor = 8\nmodel = { type = \"hard_sphere\", restitution = 0.7 }";
    let (pairs, _) = check(
        &periodic(probe, ""),
        "exchange_dem_probe",
        4,
        Some(4e-4),
        DEM_TOL,
    );
    assert!(pairs > 100, "{pairs} collisions");
    let dsmc = "type = \"dsmc_ntc\"\nfactor = 4\ncell_size = 5e-5\nsampler = { type = \"bird\" }\n\
                model = { type = \"hard_sphere\", restitution = 0.5 }";
    let (pairs, _) = check(
        &periodic(dsmc, ""),
        "exchange_dsmc",
        4,
        Some(4e-4),
        DSMC_TOL,
    );
    assert!(pairs > 100, "{pairs} collisions");
}

/// A sphere of 0.1 mm at the centre of the box of [`periodic`], whose wall keeps half the
/// normal speed.
const SPHERE: &str = "[obstacle]\ntype = \"sphere\"\nradius = 1e-4\ncenter = [2e-4, 2e-4, 2e-4]\n\
                      wall = { type = \"restitution\", normal = 0.5, tangential = 1.0 }\n";

/// The box of [`periodic`] closed by reflecting faces, with [`SPHERE`].
fn closed_box_with_a_sphere(collisions: &str) -> String {
    let text = periodic(collisions, SPHERE);
    let periodic = "type = \"periodic_box\"\nsize = [4e-4, 4e-4, 4e-4]";
    assert!(text.contains(periodic));
    let closed = "type = \"box\"\nmin = [0.0, 0.0, 0.0]\nmax = [4e-4, 4e-4, 4e-4]\n\
                  faces = { x = \"reflect\", y = \"reflect\", z = \"reflect\" }";
    text.replace(periodic, closed)
}

#[test]
fn wall_hits_and_reflecting_faces_keep_each_particles_drag_impulse() {
    // dem_exact bounces off the body and the reflecting faces in its own queue
    let det = "type = \"dem_exact\"\nmodel = { type = \"hard_sphere\", restitution = 0.5 }";
    let text = closed_box_with_a_sphere(det);
    let (pairs, walls) = check(&text, "exchange_dem_walls", 4, None, DEM_TOL);
    assert!(
        pairs > 1000 && walls > 20,
        "{pairs} collisions, {walls} wall hits"
    );
    // dsmc_ntc leaves the body to the wall stage of the advection, in the periodic box (a
    // reflecting face of DSMC mirrors the end position, a jump that the displacement of
    // the closed form does not see)
    let dsmc = "type = \"dsmc_ntc\"\nfactor = 4\ncell_size = 5e-5\nsampler = { type = \"bird\" }\n\
                model = { type = \"hard_sphere\", restitution = 0.5 }";
    let text = periodic(dsmc, SPHERE);
    let (pairs, walls) = check(&text, "exchange_dsmc_walls", 4, Some(4e-4), DEM_TOL);
    assert!(
        pairs > 100 && walls > 5,
        "{pairs} collisions, {walls} wall hits"
    );
}
