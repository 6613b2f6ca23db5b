//! Air as a perfect gas: the International Standard Atmosphere, Sutherland's viscosity,
//! the state relations and the normal-shock (Rankine-Hugoniot) jump.
//!
//! Values are those of docs/theory.md section 2: gamma = 1.4, R = 287.05 J/(kg K), Pr = 0.72.

use crate::math::Vec3;
use crate::plugin::GasState;

/// Ratio of specific heats of air.
pub const GAMMA: f64 = 1.4;
/// Specific gas constant of air (J/(kg K)).
pub const R_AIR: f64 = 287.05;
/// Prandtl number of air.
pub const PRANDTL: f64 = 0.72;
/// Standard gravity (m/s^2), for the barometric formula.
pub const G0: f64 = 9.80665;

/// Sutherland's law for air: mu = 1.458e-6 T^1.5 / (T + 110.4) (Pa s), T in K.
///
/// ```
/// // docs/theory.md: 1.457e-5 Pa s at 223.15 K
/// assert!((dusty_core::air::sutherland(223.15) - 1.457e-5).abs() < 1e-8);
/// ```
pub fn sutherland(t: f64) -> f64 {
    // T^1.5 as T sqrt(T): within an ulp of powf, at a fraction of its cost
    1.458e-6 * t * t.sqrt() / (t + 110.4)
}

/// The ISA layers up to 84.852 km geopotential: (base altitude m, base temperature K,
/// lapse rate K/m).
const LAYERS: [(f64, f64, f64); 7] = [
    (0.0, 288.15, -0.0065),
    (11_000.0, 216.65, 0.0),
    (20_000.0, 216.65, 0.001),
    (32_000.0, 228.65, 0.0028),
    (47_000.0, 270.65, 0.0),
    (51_000.0, 270.65, -0.0028),
    (71_000.0, 214.65, -0.002),
];

/// Highest geopotential altitude of the standard atmosphere (m).
pub const ISA_TOP: f64 = 84_852.0;

/// Temperature (K) and pressure (Pa) of the ISA at geopotential altitude `h` (m), from
/// -610 m to 84.852 km; `None` outside.
///
/// ```
/// let (t, p) = dusty_core::air::isa(10_000.0).unwrap();
/// assert!((t - 223.15).abs() < 1e-9);
/// assert!((p - 26436.0).abs() < 1.0); // docs/theory.md: 26436 Pa
/// ```
pub fn isa(h: f64) -> Option<(f64, f64)> {
    if !(-610.0..=ISA_TOP).contains(&h) {
        return None;
    }
    let mut p = 101_325.0;
    for (k, &(hb, tb, lapse)) in LAYERS.iter().enumerate() {
        let top = LAYERS.get(k + 1).map_or(ISA_TOP, |l| l.0);
        let dh = h.min(top) - hb;
        let (t, pt) = layer(tb, p, lapse, dh);
        if h <= top || k + 1 == LAYERS.len() {
            return Some((t, pt));
        }
        p = layer(tb, p, lapse, top - hb).1;
    }
    None
}

/// Temperature and pressure `dh` above the base of a layer.
fn layer(tb: f64, pb: f64, lapse: f64, dh: f64) -> (f64, f64) {
    if lapse == 0.0 {
        (tb, pb * (-G0 * dh / (R_AIR * tb)).exp())
    } else {
        let t = tb + lapse * dh;
        (t, pb * (t / tb).powf(-G0 / (lapse * R_AIR)))
    }
}

/// The full state of air at temperature `t` (K), pressure `p` (Pa), velocity `u` (m/s).
///
/// ```
/// let g = dusty_core::air::state(223.15, 26436.0, nalgebra::Vector3::zeros());
/// assert!((g.density - 0.41271).abs() < 1e-5);
/// assert!((g.sound_speed - 299.46).abs() < 0.01);
/// ```
pub fn state(t: f64, p: f64, u: Vec3) -> GasState {
    perfect_gas(t, p, u, GAMMA, R_AIR, PRANDTL, sutherland(t))
}

/// The state of a perfect gas with ratio of specific heats `gamma`, gas constant `r`
/// (J/(kg K)), Prandtl number `pr` and viscosity `mu` (Pa s): rho = p / (R T),
/// a = sqrt(gamma R T), k = mu c_p / Pr with c_p = gamma R / (gamma - 1).
pub fn perfect_gas(t: f64, p: f64, u: Vec3, gamma: f64, r: f64, pr: f64, mu: f64) -> GasState {
    let cp = gamma * r / (gamma - 1.0);
    GasState {
        velocity: u,
        density: p / (r * t),
        temperature: t,
        pressure: p,
        viscosity: mu,
        sound_speed: (gamma * r * t).sqrt(),
        conductivity: mu * cp / pr,
        gamma,
        prandtl: pr,
    }
}

/// Jumps across a normal shock in a perfect gas (Rankine-Hugoniot).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalShock {
    /// p2 / p1.
    pub pressure_ratio: f64,
    /// rho2 / rho1 = u1 / u2.
    pub density_ratio: f64,
    /// T2 / T1.
    pub temperature_ratio: f64,
    /// Mach number behind the shock.
    pub mach_after: f64,
}

/// The normal-shock jump at upstream Mach number `m1` >= 1.
///
/// ```
/// let s = dusty_core::air::normal_shock(6.0, 1.4);
/// assert!((s.pressure_ratio - 41.833).abs() < 1e-3);
/// assert!((s.density_ratio - 5.2683).abs() < 1e-4);
/// assert!((s.temperature_ratio - 7.9406).abs() < 1e-4);
/// assert!((s.mach_after - 0.40416).abs() < 1e-5);
/// ```
pub fn normal_shock(m1: f64, gamma: f64) -> NormalShock {
    let m2 = m1 * m1;
    let pressure_ratio = 1.0 + 2.0 * gamma / (gamma + 1.0) * (m2 - 1.0);
    let density_ratio = (gamma + 1.0) * m2 / ((gamma - 1.0) * m2 + 2.0);
    let mach_after = (((gamma - 1.0) * m2 + 2.0) / (2.0 * gamma * m2 - (gamma - 1.0))).sqrt();
    NormalShock {
        pressure_ratio,
        density_ratio,
        temperature_ratio: pressure_ratio / density_ratio,
        mach_after,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn isa_matches_standard_tables() {
        // US Standard Atmosphere 1976, geopotential altitudes.
        let cases = [
            (0.0, 288.15, 101_325.0),
            (11_000.0, 216.65, 22_632.0),
            (20_000.0, 216.65, 5_474.9),
            (32_000.0, 228.65, 868.02),
            (47_000.0, 270.65, 110.91),
        ];
        for (h, t, p) in cases {
            let (ti, pi) = isa(h).unwrap();
            assert!((ti - t).abs() < 1e-9, "T at {h}");
            assert!((pi - p).abs() / p < 2e-4, "p at {h}: {pi} vs {p}");
        }
        assert!(isa(90_000.0).is_none());
        assert!(isa(-1000.0).is_none());
    }

    #[test]
    fn isa_is_continuous_at_layer_tops() {
        for &(hb, ..) in &LAYERS[1..] {
            let (t0, p0) = isa(hb - 1e-6).unwrap();
            let (t1, p1) = isa(hb + 1e-6).unwrap();
            assert!((t0 - t1).abs() < 1e-6);
            assert!((p0 - p1).abs() / p0 < 1e-9);
        }
    }

    #[test]
    fn sphere_scene_free_stream_of_the_theory_manual() {
        let (t, p) = isa(10_000.0).unwrap();
        let g = state(t, p, Vec3::zeros());
        assert!((g.density - 0.41271).abs() < 2e-5);
        assert!((6.0 * g.sound_speed - 1796.8).abs() < 0.05);
        assert!((g.viscosity - 1.457e-5).abs() < 1e-8);
    }
}
