//! `shock_layer`: an analytic approximation of the supersonic flow around a sphere.
//!
//! The stream runs along +x at Mach M; the sphere of radius R sits at `center`.
//!
//! 1. The bow shock is Billig's correlation (Billig 1967; Anderson, *Hypersonic and
//!    High-Temperature Gas Dynamics*, eqs. 5.36-5.38): standoff Delta/R = 0.143 exp(3.24/M^2),
//!    shock radius at the axis R_c/R = 1.143 exp(0.54/(M - 1)^1.2), and the hyperbola
//!    x(y) = R + Delta - R_c cot^2(beta) [sqrt(1 + y^2 tan^2(beta) / R_c^2) - 1],
//!    beta = asin(1/M), x measured from the centre towards the stream, y from the axis.
//! 2. Upstream of it the gas is the free stream. Just behind it the state follows from the
//!    oblique-shock (Rankine-Hugoniot) relations for the local shock inclination: the normal
//!    Mach number M sin(sigma) sets the jumps, the tangential velocity is kept.
//! 3. Between shock and body, along the ray from the centre through a point, with
//!    xi = (|P - c| - R) / (rho_s - R) in [0, 1] the fraction of the way from body (0) to
//!    shock (1): the velocity is u = xi u_s + (1 - xi) u_t, where u_s is the post-shock
//!    velocity of that ray and u_t its part tangent to the sphere at P (so the flow cannot
//!    enter the body, stops at the stagnation point, and turns along the surface; on the
//!    stagnation line the velocity falls linearly to zero, as in constant-density
//!    shock-layer theory). Total enthalpy is conserved, T = T_0 - |u|^2 / (2 c_p), and the
//!    pressure follows isentropically from the post-shock total pressure p_0s of the ray,
//!    p = p_0s (T/T_0)^(gamma/(gamma - 1)); so the state is continuous from the shock to
//!    the body, with the Rayleigh pitot pressure at the stagnation point.
//!
//! Limits: no boundary layer, no entropy layer, no wake. Points downstream of the sphere's
//! equatorial plane take the state of the equatorial ray at their distance from the
//! centre (a rough continuation); points inside the body take the stagnation state.
//! The post-shock states are tabulated over 4097 rays, equally spaced in tan(theta / 2)
//! from 0 to 1 (theta from 0 to 90 degrees, at most 0.028 degrees apart; a sample then
//! needs no `acos`), and interpolated linearly in tan(theta / 2).

use super::{FreeStreamKeys, default_gamma, default_gas_constant, default_prandtl};
use dusty_core::Vec3;
use dusty_core::air;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{GasField, GasFieldConfig, GasState};
use dusty_core::units::{Density, Length, Pressure, Ratio, SpecificHeat, Temperature};
use serde::{Deserialize, Serialize};

/// Config of `shock_layer`.
///
/// ```toml
/// [gas]
/// type = "shock_layer"
/// altitude = "10 km"
/// mach = 6.0
/// radius = "3 cm"        # the sphere's
/// center = [0, 0, 0]
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShockLayerConfig {
    /// Geopotential altitude in the ISA (m), instead of temperature and pressure.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub altitude: Option<Length>,
    /// Free-stream temperature (K).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature: Option<Temperature>,
    /// Free-stream pressure (Pa).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure: Option<Pressure>,
    /// Free-stream density (kg/m^3), instead of pressure.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density: Option<Density>,
    /// Free-stream Mach number, above 1.
    pub mach: Ratio,
    /// The sphere's radius R (m).
    pub radius: Length,
    /// The sphere's centre (m).
    #[serde(default)]
    pub center: [Length; 3],
    /// Ratio of specific heats.
    #[serde(default = "default_gamma")]
    pub gamma: Ratio,
    /// Specific gas constant (J/(kg K)).
    #[serde(default = "default_gas_constant")]
    pub gas_constant: SpecificHeat,
    /// Prandtl number.
    #[serde(default = "default_prandtl")]
    pub prandtl: Ratio,
}

#[typetag::serde(name = "shock_layer")]
impl GasFieldConfig for ShockLayerConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Option<Box<dyn GasField>>, ParamError> {
        let gas = super::gas_constants(ctx, self.gamma, self.gas_constant, self.prandtl)?;
        let mach = self.mach.si();
        if mach <= 1.05 {
            return Err(ctx.error(
                "mach",
                format!(
                    "must exceed 1.05 for a detached bow shock, got {}",
                    dusty_core::units::shown(mach)
                ),
            ));
        }
        let (t, p) = FreeStreamKeys {
            altitude: self.altitude,
            temperature: self.temperature,
            pressure: self.pressure,
            density: self.density,
        }
        .temperature_pressure(ctx, gas.r)?;
        let radius = ctx.positive("radius", self.radius.si())?;
        let center = Vec3::from_fn(|k, _| self.center[k].si());
        Ok(Some(Box::new(ShockLayer::new(
            t, p, mach, gas, radius, center,
        ))))
    }
}
dusty_core::register_plugin!(
    GasField,
    "shock_layer",
    "analytic flow around a sphere: Billig's bow shock, oblique-shock jumps, a smooth subsonic layer"
);

/// Post-shock conditions on one ray from the centre.
#[derive(Clone, Copy, Debug, Default)]
struct RayState {
    /// Distance from the centre to the shock along the ray (m).
    rho_s: f64,
    /// Post-shock velocity, axial and radial components (m/s).
    ux: f64,
    ur: f64,
    /// Post-shock total pressure (Pa).
    p0: f64,
}

/// The analytic shock-layer field.
#[derive(Clone, Debug)]
pub struct ShockLayer {
    free: GasState,
    center: Vec3,
    radius: f64,
    gamma: f64,
    r: f64,
    pr: f64,
    t0: f64,
    /// Billig's standoff Delta (m) and shock radius R_c (m).
    standoff: f64,
    rc: f64,
    /// tan^2(beta) and cot^2(beta) of the shock's asymptotic angle beta = asin(1/M), for
    /// [`ShockLayer::shock_x`] (two `tan` calls a gas sample otherwise).
    tan2: f64,
    cot2: f64,
    /// n where the isentropic exponent gamma / (gamma - 1) is n / 2 (gamma = 1.4: n = 7,
    /// gamma = 5/3: n = 5), for [`ShockLayer::isentropic`]; None for another gamma.
    half_power: Option<i32>,
    /// Constants of a sample: tan^2(beta) / R_c^2, R_c cot^2(beta), 1 / (2 c_p), 1 / T_0,
    /// sqrt(gamma R), c_p / Pr.
    tan2_rc2: f64,
    rc_cot2: f64,
    inv_2cp: f64,
    inv_t0: f64,
    sqrt_gamma_r: f64,
    cp_pr: f64,
    table: Vec<RayState>,
}

const TABLE: usize = 4097;

impl ShockLayer {
    /// The field for a free stream at `t` (K), `p` (Pa), Mach `mach` along +x, a perfect
    /// gas of constants `gas`, around a sphere of `radius` (m) at `center`.
    pub fn new(
        t: f64,
        p: f64,
        mach: f64,
        gas: super::PerfectGas,
        radius: f64,
        center: Vec3,
    ) -> Self {
        let super::PerfectGas {
            gamma,
            r,
            prandtl: pr,
        } = gas;
        let mut free = air::perfect_gas(t, p, Vec3::zeros(), gamma, r, pr, air::sutherland(t));
        free.velocity = Vec3::new(mach * free.sound_speed, 0.0, 0.0);
        let cp = gamma * r / (gamma - 1.0);
        let v = free.velocity.x;
        let t0 = t + v * v / (2.0 * cp);
        let standoff = radius * 0.143 * (3.24 / (mach * mach)).exp();
        let rc = radius * 1.143 * (0.54 / (mach - 1.0).powf(1.2)).exp();
        let beta = (1.0 / mach).asin();
        let mut s = Self {
            free,
            center,
            radius,
            gamma,
            r,
            pr,
            t0,
            standoff,
            rc,
            tan2: beta.tan().powi(2),
            cot2: 1.0 / beta.tan().powi(2),
            half_power: {
                let n = 2.0 * gamma / (gamma - 1.0);
                ((n - n.round()).abs() < 1e-9 && n.round() < 64.0).then_some(n.round() as i32)
            },
            tan2_rc2: beta.tan().powi(2) / (rc * rc),
            rc_cot2: rc / beta.tan().powi(2),
            inv_2cp: 1.0 / (2.0 * cp),
            inv_t0: 1.0 / t0,
            sqrt_gamma_r: (gamma * r).sqrt(),
            cp_pr: cp / pr,
            table: Vec::new(),
        };
        s.table = (0..TABLE)
            .map(|k| s.ray(2.0 * (k as f64 / (TABLE - 1) as f64).atan()))
            .collect();
        s
    }

    /// The shock's distance upstream of the centre at distance `y` from the axis (m), and
    /// its slope d/dy.
    fn shock_x(&self, y: f64) -> (f64, f64) {
        let (cot2, tan2) = (self.cot2, self.tan2);
        let q = (1.0 + y * y * tan2 / (self.rc * self.rc)).sqrt();
        let x = self.radius + self.standoff - self.rc * cot2 * (q - 1.0);
        let dx = -self.rc * cot2 * (y * tan2 / (self.rc * self.rc)) / q;
        (x, dx)
    }

    /// The bow shock's standoff distance on the axis, Delta (m).
    pub fn standoff(&self) -> f64 {
        self.standoff
    }

    /// Post-shock state of the ray at angle `theta` from the stagnation direction (-x).
    fn ray(&self, theta: f64) -> RayState {
        // ray direction: axial -cos(theta), radial sin(theta); the shock point solves
        // rho cos(theta) = x_shock(rho sin(theta)) (bisection: g is decreasing)
        let (c, s) = (theta.cos(), theta.sin());
        let g = |rho: f64| rho * c - self.shock_x(rho * s).0;
        let (mut lo, mut hi) = (0.0, self.radius + self.standoff);
        while g(hi) < 0.0 {
            hi *= 2.0;
            if hi > 1e6 * self.radius {
                break;
            }
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if g(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let rho_s = 0.5 * (lo + hi);
        let (_, dxdy) = self.shock_x(rho_s * s);
        // shock tangent in the meridian plane (axial, radial), pointing away from the axis:
        // the shock's axial position is c_x - x(y), so d(axial)/dy = -dxdy >= 0
        let tangent = Vec3::new(-dxdy, 1.0, 0.0).normalize();
        let normal = Vec3::new(1.0, dxdy, 0.0).normalize(); // downstream
        let v = self.free.velocity.x;
        let (vn, vt) = (v * normal.x, v * tangent.x);
        let mn = vn / self.free.sound_speed;
        let (ux, ur, p2, t2) = if mn > 1.0 {
            let j = air::normal_shock(mn, self.gamma);
            let u = (vn / j.density_ratio) * normal + vt * tangent;
            (
                u.x,
                u.y,
                self.free.pressure * j.pressure_ratio,
                self.free.temperature * j.temperature_ratio,
            )
        } else {
            (v, 0.0, self.free.pressure, self.free.temperature)
        };
        let p0 = p2 * (self.t0 / t2).powf(self.gamma / (self.gamma - 1.0));
        RayState { rho_s, ux, ur, p0 }
    }

    /// The post-shock state of the ray at tan(theta / 2) = `half_tan` (clamped to [0, 1]),
    /// linear between the two rays about it.
    fn lookup(&self, half_tan: f64) -> RayState {
        const SCALE: f64 = (TABLE - 1) as f64;
        let x = half_tan.clamp(0.0, 1.0) * SCALE;
        let k = (x as usize).min(TABLE - 2);
        let f = x - k as f64;
        let (a, b) = (&self.table[k], &self.table[k + 1]);
        RayState {
            rho_s: a.rho_s + f * (b.rho_s - a.rho_s),
            ux: a.ux + f * (b.ux - a.ux),
            ur: a.ur + f * (b.ur - a.ur),
            p0: a.p0 + f * (b.p0 - a.p0),
        }
    }

    /// x^(gamma / (gamma - 1)) for x in (0, 1]: x^(n/2) as x^(n div 2) (times sqrt(x)
    /// for odd n) where the exponent is a half-integer n / 2 (within a few ulp of `powf`,
    /// at a sixth of its cost), else `powf`.
    #[inline]
    fn isentropic(&self, x: f64) -> f64 {
        match self.half_power {
            // gamma = 1.4 and 5/3 spelt out (powi with a run-time power is a loop)
            Some(7) => x * x * x * x.sqrt(),
            Some(5) => x * x * x.sqrt(),
            Some(n) if n % 2 == 1 => x.powi(n / 2) * x.sqrt(),
            Some(n) => x.powi(n / 2),
            None => x.powf(self.gamma / (self.gamma - 1.0)),
        }
    }

    /// The state at one point.
    pub fn at(&self, p: &Vec3) -> GasState {
        let d = p - self.center;
        let y2 = d.y * d.y + d.z * d.z;
        let y = y2.sqrt();
        // upstream of the shock: free stream (shock_x without its slope)
        let q = (1.0 + y2 * self.tan2_rc2).sqrt();
        if d.x < -(self.radius + self.standoff - self.rc_cot2 * (q - 1.0)) {
            return self.free;
        }
        let dist = (d.x * d.x + y2).sqrt();
        let inv = if dist > 0.0 { 1.0 / dist } else { 0.0 };
        // tan(theta / 2) = sin(theta) / (1 + cos(theta)) = y / (|d| - d_x), 1 from the
        // equator on (theta >= 90 degrees takes the equatorial ray)
        let half_tan = if d.x < 0.0 {
            y / (dist - d.x)
        } else if dist > 0.0 {
            1.0
        } else {
            0.0
        };
        let ray = self.lookup(half_tan);
        let er = if y > 0.0 {
            let iy = 1.0 / y;
            Vec3::new(0.0, d.y * iy, d.z * iy)
        } else {
            Vec3::zeros()
        };
        let u = if dist <= self.radius {
            Vec3::zeros()
        } else {
            let xi = ((dist - self.radius) / (ray.rho_s - self.radius)).clamp(0.0, 1.0);
            let us = Vec3::new(ray.ux, 0.0, 0.0) + ray.ur * er;
            let e = d * inv;
            let ut = us - us.dot(&e) * e;
            xi * us + (1.0 - xi) * ut
        };
        let t = (self.t0 - u.norm_squared() * self.inv_2cp).max(1e-3 * self.t0);
        let pres = ray.p0 * self.isentropic(t * self.inv_t0);
        // air::perfect_gas with air::sutherland, sharing sqrt(T)
        let st = t.sqrt();
        let mu = 1.458e-6 * t * st / (t + 110.4);
        GasState {
            velocity: u,
            density: pres / (self.r * t),
            temperature: t,
            pressure: pres,
            viscosity: mu,
            sound_speed: self.sqrt_gamma_r * st,
            conductivity: mu * self.cp_pr,
            gamma: self.gamma,
            prandtl: self.pr,
        }
    }
}

impl GasField for ShockLayer {
    fn sample(&self, points: &[Vec3], out: &mut [GasState]) {
        for (p, o) in points.iter().zip(out.iter_mut()) {
            *o = self.at(p);
        }
    }

    fn free_stream(&self) -> GasState {
        self.free
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m6() -> ShockLayer {
        let (t, p) = air::isa(10_000.0).unwrap();
        ShockLayer::new(t, p, 6.0, crate::gas::PerfectGas::AIR, 0.03, Vec3::zeros())
    }

    #[test]
    fn the_isentropic_power_is_powf_within_a_few_ulp() {
        for gamma in [1.4, 5.0 / 3.0, 1.3] {
            let mut f = m6();
            f.gamma = gamma;
            let n = 2.0 * gamma / (gamma - 1.0);
            f.half_power = ((n - n.round()).abs() < 1e-9).then_some(n.round() as i32);
            assert_eq!(f.half_power.is_some(), gamma != 1.3);
            for k in 1..=1000 {
                let x = k as f64 / 1000.0;
                // the half-integer itself within a few ulp; gamma / (gamma - 1) is it to
                // rounding (1.4 / 0.4 = 3.4999999999999996): within 1e-13 from x = 1e-3
                let e = f
                    .half_power
                    .map_or(gamma / (gamma - 1.0), |n| n as f64 / 2.0);
                let want = x.powf(e);
                assert!(
                    (f.isentropic(x) - want).abs() <= 8.0 * f64::EPSILON * want,
                    "{gamma} {x}"
                );
                let exact = x.powf(gamma / (gamma - 1.0));
                assert!(
                    (f.isentropic(x) - exact).abs() <= 1e-13 * exact,
                    "{gamma} {x}"
                );
            }
        }
    }

    /// The sample's arithmetic (reciprocals, one sqrt(T)) is the formulas of the module
    /// docs within 1e-13: the shock from `shock_x`, the state from `air::perfect_gas`
    /// and `air::sutherland`, over points in front of, inside and behind the layer.
    #[test]
    fn a_sample_is_the_perfect_gas_state_of_the_layer() {
        let f = m6();
        let mut inside = 0;
        for i in 0..60 {
            for j in 0..40 {
                let p = Vec3::new(
                    -0.04 + 0.001 * i as f64,
                    0.001 * j as f64,
                    0.0005 * j as f64,
                );
                let s = f.at(&p);
                let y = p.y.hypot(p.z);
                if p.x < -f.shock_x(y).0 {
                    assert_eq!(s, f.free_stream());
                    continue;
                }
                inside += 1;
                let t = s.temperature;
                let want = air::perfect_gas(
                    t,
                    s.pressure,
                    s.velocity,
                    1.4,
                    air::R_AIR,
                    0.72,
                    air::sutherland(t),
                );
                let close = |a: f64, b: f64| (a - b).abs() <= 1e-13 * b.abs();
                assert!(close(s.density, want.density), "{p:?}");
                assert!(close(s.viscosity, want.viscosity), "{p:?}");
                assert!(close(s.sound_speed, want.sound_speed), "{p:?}");
                assert!(close(s.conductivity, want.conductivity), "{p:?}");
                assert!(t <= f.t0 * (1.0 + 1e-15) && t >= 1e-3 * f.t0);
                // total enthalpy kept
                let h = t + s.velocity.norm_squared() / (2.0 * 1.4 * air::R_AIR / 0.4);
                assert!(close(h, f.t0) || t == 1e-3 * f.t0, "{p:?}");
            }
        }
        assert!(inside > 500, "{inside}");
    }

    /// Between two rays of the table (equally spaced in tan(theta / 2)) the interpolated
    /// post-shock state is the ray's own within 1e-6 of each quantity's scale.
    #[test]
    fn the_ray_table_interpolates_the_rays_within_1e_6() {
        let f = m6();
        let v = f.free.velocity.x;
        let p_max = f.table.iter().map(|r| r.p0).fold(0.0, f64::max);
        for k in (0..TABLE - 1).step_by(7) {
            let t = (k as f64 + 0.5) / (TABLE - 1) as f64;
            let (a, b) = (f.lookup(t), f.ray(2.0 * t.atan()));
            assert!((a.rho_s - b.rho_s).abs() < 1e-6 * f.radius, "{k}");
            assert!(
                (a.ux - b.ux).abs() < 1e-6 * v && (a.ur - b.ur).abs() < 1e-6 * v,
                "{k}"
            );
            assert!((a.p0 - b.p0).abs() < 1e-6 * p_max, "{k}");
        }
    }

    #[test]
    fn billig_standoff_and_normal_shock_on_the_axis() {
        let f = m6();
        // docs/theory.md: Delta = 4.69 mm
        assert!((f.standoff() - 4.69e-3).abs() < 0.01e-3, "{}", f.standoff());
        let behind = f.at(&Vec3::new(-0.03 - 4.68e-3, 0.0, 0.0));
        let ahead = f.at(&Vec3::new(-0.03 - 4.70e-3, 0.0, 0.0));
        assert_eq!(ahead, f.free_stream());
        // just behind the shock: Rankine-Hugoniot at M = 6 (docs/theory.md)
        assert!(
            (behind.velocity.x / 341.1 - 1.0).abs() < 0.01,
            "{:?}",
            behind.velocity
        );
        assert!((behind.temperature / (7.9406 * 223.15) - 1.0).abs() < 0.01);
        assert!((behind.density / (5.2683 * 0.41271) - 1.0).abs() < 0.01);
    }

    #[test]
    fn stagnation_point_has_pitot_pressure_and_no_velocity() {
        let f = m6();
        let s = f.at(&Vec3::new(-0.03 - 1e-12, 0.0, 0.0));
        assert!(s.velocity.norm() < 1e-6);
        // docs/theory.md: T0 = 1829.8 K, p0 = 1.2376 MPa
        assert!((s.temperature - 1829.8).abs() < 1.0, "{}", s.temperature);
        assert!((s.pressure / 1.2376e6 - 1.0).abs() < 2e-3, "{}", s.pressure);
    }

    #[test]
    fn the_flow_does_not_enter_the_body_and_turns_along_it() {
        let f = m6();
        for deg in [10.0f64, 30.0, 60.0, 85.0] {
            let th = deg.to_radians();
            let e = Vec3::new(-th.cos(), th.sin(), 0.0);
            let s = f.at(&(0.030_000_01 * e));
            assert!(
                s.velocity.dot(&e).abs() < 1e-3 * s.velocity.norm().max(1.0),
                "{deg}: {:?}",
                s.velocity
            );
            assert!(s.velocity.y > 0.0, "{deg}: flows away from the axis");
        }
    }

    #[test]
    fn the_state_is_continuous_inside_the_layer() {
        let f = m6();
        let mut last = f.at(&Vec3::new(-0.0301, 0.004, 0.0));
        for k in 1..100 {
            let p = Vec3::new(-0.0301 - 4.4e-3 * k as f64 / 100.0, 0.004, 0.0);
            let s = f.at(&p);
            assert!((s.velocity - last.velocity).norm() < 20.0, "{k}");
            assert!((s.temperature - last.temperature).abs() < 40.0, "{k}");
            last = s;
        }
    }
}
