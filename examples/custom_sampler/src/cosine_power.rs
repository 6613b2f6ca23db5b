//! `sampler = { type = "cosine_power", power = p }`: u = cos chi, chi the angle of n to the
//! approach direction -g, has density (p + 1) u^p on [0, 1] (u = beta^(1/(p + 1))), the
//! azimuth uniform: p = 0 folds an isotropic n onto the approach side, p = 1 is `bird`.
use dusty::build::{BuildCtx, ParamError};
use dusty::plugin::{NormalSampler, NormalSamplerConfig, PairGeometry};
use dusty::{Vec3, rng::Stream, typetag, units::Ratio};
use rand::RngExt;
/// Config: `power`, p >= 0.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CosinePowerConfig {
    power: Ratio,
}
#[typetag::serde(name = "cosine_power")]
impl NormalSamplerConfig for CosinePowerConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn NormalSampler>, ParamError> {
        let p = ctx.non_negative("power", self.power.si())?;
        Ok(Box::new(CosinePower(p)))
    }
}
dusty::register_plugin!(NormalSampler, "cosine_power", "cos chi ~ cos^p chi");
/// The sampler: `.0` = p.
#[derive(Debug)]
pub struct CosinePower(pub f64);
impl NormalSampler for CosinePower {
    fn sample(&self, pairs: &[PairGeometry], rng: &mut Stream, out: &mut [Vec3]) {
        for (p, n) in pairs.iter().zip(out) {
            let axis = (-p.g).try_normalize(0.0).unwrap_or_else(Vec3::x);
            let (j, k) = dusty::plugins::samplers::normal_pair(&axis);
            let u = rng.random::<f64>().powf(1.0 / (self.0 + 1.0));
            let s = (1.0 - u * u).max(0.0).sqrt();
            let e = std::f64::consts::TAU * rng.random::<f64>();
            *n = axis * u + j * (s * e.cos()) + k * (s * e.sin());
        }
    }
    fn uses_separation(&self) -> bool {
        false // n depends on g only: DSMC need not load the positions
    }
}
