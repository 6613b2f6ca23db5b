//! The plane normal shock in a dusty gas: two-way coupling against the equilibrium
//! two-phase jump, an analytic check independent of dusty's exchange, deposit and solver.
//!
//! # The equilibrium jump
//!
//! A Mach 6 stream of air at 10 km carries particles at its velocity u1 and temperature T1
//! with mass loading eta = rho_p / rho (rho_p the particles' mass per unit volume, their
//! own volume neglected, as dusty's gas does). Across a shock the gas jumps at once (the
//! particles are too heavy to follow); behind it the particles relax to the gas by drag
//! and heat, and far enough behind, gas and particles move at one velocity u2 and one
//! temperature T2. Between the stream ahead and that state the mixture conserves, per
//! unit area and time, the mass of each phase, the momentum and the energy:
//!
//! - gas mass: rho1 u1 = rho2 u2 = m; particle mass: eta1 rho1 u1 = eta2 rho2 u2, so that
//!   with the same velocity on both sides eta2 = eta1 = eta;
//! - momentum: (1 + eta) m u1 + p1 = (1 + eta) m u2 + p2;
//! - energy: (c_p + eta c_s) T1 + (1 + eta) u1^2 / 2 = (c_p + eta c_s) T2 + (1 + eta) u2^2 / 2
//!   (per unit gas mass; c_p = gamma R / (gamma - 1) of the gas, c_s the particles' heat
//!   capacity, the particles' internal energy c_s T).
//!
//! With p = rho R T = m R T / u and C = c_p + eta c_s, eliminating T from the momentum
//! and energy equations leaves for u the quadratic
//! (1 + eta) (1 - R / (2 C)) m u^2 - P u + m R H / C = 0, P = (1 + eta) m u1 + p1,
//! H = C T1 + (1 + eta) u1^2 / 2, whose two roots are u1 (no shock) and u2, so that
//! u2 = R H / (C (1 + eta) (1 - R / (2 C)) u1); then T2 = (H - (1 + eta) u2^2 / 2) / C,
//! rho2 = m / u2, p2 = rho2 R T2. This is Rankine-Hugoniot for a perfect gas of density
//! (1 + eta) rho, gas constant R / (1 + eta) and specific heats
//! (c_p + eta c_s) / (1 + eta), (c_v + eta c_s) / (1 + eta), the dusty gas of Marble
//! (Annu. Rev. Fluid Mech. 2, 1970), with gamma_m = (c_p + eta c_s) / (c_v + eta c_s); at
//! eta = 0 it is the gas's own jump.
//!
//! # The case
//!
//! `euler_hll` with `normal_shock = true`: a duct 6 cm long of radius 2 mm on 240 x 2 cells
//! with the shock at its inlet, the gas solved from the free stream's fluxes and the
//! particles' sources; a 10 degree `sector` of it with Al2O3 particles of 1 um (they relax
//! over a few mm) entering at the inlet, drag and heat, and one discrete trajectory a ring
//! of equal area (8 rings: 2 in the inner cell row, 6 in the outer, in proportion to the
//! rows' areas, so both rows see the same loading). The coupled iteration runs until the
//! sources change by less than 1e-4. At the duct's end the gas must be the equilibrium
//! state: nothing in dusty knows it, the gas only carries the fluxes the particles give it.

mod common;
use common::{run_case, scratch, write_case};

/// Air as dusty's gas takes it, and the particles' material.
const GAMMA: f64 = 1.4;
const R: f64 = dusty::air::R_AIR;
const RHO_S: f64 = 3987.0;
const C_S: f64 = 753.0;

/// The free stream: density (kg/m^3), velocity (m/s), pressure (Pa), temperature (K).
fn free_stream() -> (f64, f64, f64, f64) {
    let (t, p) = dusty::air::isa(10_000.0).unwrap();
    (p / (R * t), 6.0 * (GAMMA * R * t).sqrt(), p, t)
}

/// The equilibrium state behind the shock at mass loading `eta` (module doc): velocity
/// (m/s), temperature (K), density (kg/m^3), pressure (Pa).
fn equilibrium(eta: f64) -> [f64; 4] {
    let (rho1, u1, p1, t1) = free_stream();
    let m = rho1 * u1;
    let c = GAMMA * R / (GAMMA - 1.0) + eta * C_S;
    let h = c * t1 + (1.0 + eta) * u1 * u1 / 2.0;
    let u2 = R * h / (c * (1.0 + eta) * (1.0 - R / (2.0 * c)) * u1);
    let t2 = (h - (1.0 + eta) * u2 * u2 / 2.0) / c;
    let rho2 = m / u2;
    let p2 = rho2 * R * t2;
    // the momentum balance the elimination used
    let (before, after) = ((1.0 + eta) * m * u1 + p1, (1.0 + eta) * m * u2 + p2);
    assert!((before / after - 1.0).abs() < 1e-12);
    [u2, t2, rho2, p2]
}

/// The case at volume fraction `phi`.
fn case(phi: f64) -> String {
    format!(
        r#"
[run]
dt = "0.05 us"
steps = 9000
seed = 1

[domain]
type = "sector"
angle = "10 deg"
x = ["0 cm", "6 cm"]
radius = "2 mm"
faces = {{ x_min = "inflow", x_max = "outflow", outer = "reflect" }}

[particles]
material = {{ density = "{RHO_S} kg/m3", heat_capacity = "{C_S} J/(kg K)" }}
diameter = "1 um"
inflow = {{ volume_fraction = {phi:e} }}

[gas]
type = "euler_hll"
altitude = "10 km"
mach = 6.0
normal_shock = true
x = ["0 cm", "6 cm"]
r_max = "2 mm"
cells = [240, 2]

[forces]
drag = {{ type = "henderson" }}
heat = {{ type = "ranz_marshall" }}

[collisions]
type = "trajectories"
grid = [8, 1]

[coupling]
mode = "two_way"
relaxation = 0.5
tolerance = 1e-4
iterations = 40

[output]
every = 100000
"#
    )
}

/// The gas of the coupled run's last iteration: per cell x (m), u (m/s), rho (kg/m^3),
/// p (Pa).
fn gas(dir: &std::path::Path) -> Vec<[f64; 4]> {
    let text = std::fs::read_to_string(dir.join("gas.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "x_m,r_m,u_m_s,v_m_s,rho_kg_m3,p_Pa");
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[2], v[4], v[5]]
        })
        .collect()
}

#[test]
fn a_dusty_normal_shock_relaxes_to_the_equilibrium_two_phase_jump() {
    let (rho1, ..) = free_stream();
    let frozen = equilibrium(0.0);
    for eta in [0.1, 0.5, 1.0] {
        let dir = scratch(&format!("dusty_shock_{eta}"));
        let phi = eta * rho1 / RHO_S;
        let path = write_case(&dir, "case.toml", &case(phi));
        let out = dir.join("out");
        let report = run_case(&path, &out);
        assert!(
            report.warnings.is_empty(),
            "eta {eta}: {:?}",
            report.warnings
        );
        let summary: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
        assert_eq!(summary["coupling"]["converged"], true, "eta {eta}");
        let want = equilibrium(eta);
        let cells = gas(&out);
        // the last cell of each row (the duct's end: the particles relaxed long before)
        for last in [cells[239], cells[479]] {
            let t = last[3] / (last[2] * R);
            let got = [last[1], t, last[2], last[3]];
            println!(
                "eta {eta}: u {:.3} m/s (equilibrium {:.3}, gas alone {:.3}), T {:.2} K ({:.2}), \
                 rho {:.5} ({:.5}), p {:.1} Pa ({:.1})",
                got[0], want[0], frozen[0], got[1], want[1], got[2], want[2], got[3], want[3]
            );
            for k in 0..4 {
                assert!(
                    (got[k] / want[k] - 1.0).abs() < 1e-4,
                    "eta {eta}, quantity {k}: {} against the equilibrium {}",
                    got[k],
                    want[k]
                );
                // far from the gas's own jump: the loading matters
                assert!((got[k] / frozen[k] - 1.0).abs() > 0.02);
            }
        }
        // just behind the shock (the first cell, half a cell of sources in it) the gas is
        // nearer its own jump than the equilibrium
        let first = cells[0];
        assert!((first[1] - frozen[0]).abs() < (first[1] - want[0]).abs());
    }
}
