//! `restitution = { type = "exponential_decay", e0 = 0.9, e_min = 0.3, v0 = "20 m/s" }`:
//! e falls from e0 at rest to e_min at high normal impact speed.

use dusty::build::{BuildCtx, ParamError};
use dusty::plugin::{RestitutionLaw, RestitutionLawConfig};
use dusty::typetag;
use dusty::units::{Ratio, Speed};
use serde::{Deserialize, Serialize};

/// Config of `exponential_decay`:
/// `restitution = { type = "exponential_decay", e0 = 0.9, e_min = 0.3, v0 = "20 m/s" }`.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExponentialDecayConfig {
    /// e at zero impact speed, in [0, 1].
    pub e0: Ratio,
    /// e at high impact speed, in [0, e0].
    pub e_min: Ratio,
    /// The speed scale of the decay (m/s).
    pub v0: Speed,
}

#[typetag::serde(name = "exponential_decay")]
impl RestitutionLawConfig for ExponentialDecayConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn RestitutionLaw>, ParamError> {
        let e0 = ctx.within("e0", self.e0.si(), 0.0, 1.0)?;
        Ok(Box::new(ExponentialDecay {
            e0,
            e_min: ctx.within("e_min", self.e_min.si(), 0.0, e0)?,
            v0: ctx.positive("v0", self.v0.si())?,
        }))
    }
}
dusty::register_plugin!(
    RestitutionLaw,
    "exponential_decay",
    "e = e_min + (e0 - e_min) exp(-v_n / v0)"
);

/// e(v) = e_min + (e0 - e_min) exp(-v / v0), v the normal impact speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExponentialDecay {
    /// e at rest.
    pub e0: f64,
    /// e at high speed.
    pub e_min: f64,
    /// Speed scale (m/s).
    pub v0: f64,
}

impl RestitutionLaw for ExponentialDecay {
    fn restitution(&self, speeds: &[f64], out: &mut [f64]) {
        for (e, &v) in out.iter_mut().zip(speeds) {
            *e = self.e_min + (self.e0 - self.e_min) * (-v / self.v0).exp();
        }
    }
}
