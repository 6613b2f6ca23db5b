//! An out-of-tree dusty plugin crate. It adds, by name, to any binary that links it:
//!
//! - the normal sampler `cosine_power`: a family between `isotropic` (power 0) and
//!   `bird` (power 1);
//! - the restitution law `exponential_decay`: e falls from e0 at rest to e_min at high
//!   impact speed.
//!
//! A plugin is a config struct (what its case-file table deserializes into), the
//! `#[typetag::serde(name = ...)]` impl of the kind's config trait that builds the physics
//! object, and a `dusty::register_plugin!` line for `dusty plugins` and error messages.

use dusty::Vec3;
use dusty::build::{BuildCtx, ParamError};
use dusty::plugin::{
    NormalSampler, NormalSamplerConfig, PairGeometry, RestitutionLaw, RestitutionLawConfig,
};
use dusty::rng::Stream;
use dusty::typetag;
use dusty::units::{Ratio, Speed};
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// Config of `cosine_power`: `sampler = { type = "cosine_power", power = 0.5 }`.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CosinePowerConfig {
    /// p >= 0: cos chi has density proportional to cos^p chi on [0, 1].
    pub power: Ratio,
}

#[typetag::serde(name = "cosine_power")]
impl NormalSamplerConfig for CosinePowerConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn NormalSampler>, ParamError> {
        Ok(Box::new(CosinePower {
            power: ctx.non_negative("power", self.power.si())?,
        }))
    }
}
dusty::register_plugin!(
    NormalSampler,
    "cosine_power",
    "cos chi ~ density cos^p chi about the approach direction: isotropic (p = 0) to bird (p = 1)"
);

/// The sampler: chi is the angle between n and the approach direction (v_i - v_j);
/// u = cos chi has density (p + 1) u^p on [0, 1], so u = beta^(1/(p + 1)) for beta uniform;
/// the azimuth is uniform. p = 0 is an isotropic direction folded onto the approach
/// hemisphere, p = 1 is Bird's impact-parameter sampling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CosinePower {
    /// p.
    pub power: f64,
}

impl NormalSampler for CosinePower {
    fn sample(&self, pairs: &[PairGeometry], rng: &mut Stream, out: &mut [Vec3]) {
        for (p, n) in pairs.iter().zip(out.iter_mut()) {
            let gl = p.g.norm();
            let axis = if gl > 0.0 { -p.g / gl } else { Vec3::x() };
            let (j, k) = dusty::plugins::samplers::normal_pair(&axis);
            let u = rng.random::<f64>().powf(1.0 / (self.power + 1.0));
            let s = (1.0 - u * u).max(0.0).sqrt();
            let e = std::f64::consts::TAU * rng.random::<f64>();
            *n = axis * u + j * (s * e.cos()) + k * (s * e.sin());
        }
    }

    /// The normal depends on g only: DSMC need not load the pairs' positions.
    fn uses_separation(&self) -> bool {
        false
    }
}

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
