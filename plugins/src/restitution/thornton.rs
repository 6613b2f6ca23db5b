//! `thornton`: restitution of elastic-perfectly plastic spheres (Thornton 1997, J. Appl.
//! Mech. 64:383, eq. 37). Impacts below the yield velocity V_y are elastic (e = 1); above,
//! with r = V_y / V,
//!
//! e = sqrt(6 sqrt(3) / 5) sqrt(1 - r^2 / 6) [ r / (r + 2 sqrt(6/5 - r^2 / 5)) ]^(1/4),
//!
//! continuous at V = V_y (e = 1) and falling as V^(-1/4) for V >> V_y (Johnson's scaling).

use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{RestitutionLaw, RestitutionLawConfig};
use dusty_core::units::Speed;
use serde::{Deserialize, Serialize};

/// Config of `thornton`: `restitution = { type = "thornton", yield_velocity = "0.5 m/s" }`.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThorntonConfig {
    /// Normal impact speed at which plastic yield starts, V_y (m/s).
    pub yield_velocity: Speed,
}

#[typetag::serde(name = "thornton")]
impl RestitutionLawConfig for ThorntonConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn RestitutionLaw>, ParamError> {
        Ok(Box::new(Thornton {
            yield_velocity: ctx.positive("yield_velocity", self.yield_velocity.si())?,
        }))
    }
}
dusty_core::register_plugin!(
    RestitutionLaw,
    "thornton",
    "elastic-plastic spheres: e = 1 below the yield velocity, ~V^-1/4 above"
);

/// Thornton's law with yield velocity V_y (m/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thornton {
    /// V_y (m/s).
    pub yield_velocity: f64,
}

/// e at normal impact speed `v` for yield velocity `vy`.
///
/// ```
/// use dusty_plugins::restitution::thornton;
/// assert_eq!(thornton(0.5, 1.0), 1.0);
/// assert!((thornton(1.0, 1.0) - 1.0).abs() < 1e-12);
/// // far above yield: e ~ 1.4416 (r / 2.1909)^(1/4)
/// let e = thornton(1e4, 1.0);
/// assert!((e - 1.4416 * (1e-4f64 / 2.1909).powf(0.25)).abs() < 1e-4);
/// ```
pub fn thornton(v: f64, vy: f64) -> f64 {
    if v <= vy {
        return 1.0;
    }
    let r = vy / v;
    let a = (6.0 * 3f64.sqrt() / 5.0).sqrt();
    let b = (1.0 - r * r / 6.0).sqrt();
    let c = (r / (r + 2.0 * (6.0 / 5.0 - r * r / 5.0).sqrt())).powf(0.25);
    (a * b * c).min(1.0)
}

impl RestitutionLaw for Thornton {
    fn restitution(&self, speeds: &[f64], out: &mut [f64]) {
        for (e, &v) in out.iter_mut().zip(speeds) {
            *e = thornton(v, self.yield_velocity);
        }
    }
}
