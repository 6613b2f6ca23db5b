//! `isotropic`: n uniform on the unit sphere, cos chi = 2 beta - 1, eps = 2 pi alpha with
//! alpha, beta uniform on [0, 1] (the paper's second variant).

use super::{oriented, yes};
use dusty_core::Vec3;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::math::unit_from_uniform;
use dusty_core::plugin::{NormalSampler, NormalSamplerConfig, PairGeometry};
use dusty_core::rng::Stream;
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// Config of `isotropic`.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IsotropicConfig {
    /// Orient n so that the pair approaches along it (see the module docs of `samplers`).
    #[serde(default = "yes")]
    pub orient: bool,
}

#[typetag::serde(name = "isotropic")]
impl NormalSamplerConfig for IsotropicConfig {
    fn build(&self, _ctx: &BuildCtx) -> Result<Box<dyn NormalSampler>, ParamError> {
        Ok(Box::new(Isotropic {
            orient: self.orient,
        }))
    }
}
dusty_core::register_plugin!(
    NormalSampler,
    "isotropic",
    "n uniform on the sphere (paper variant 2)"
);

/// The isotropic sampler.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Isotropic {
    /// Orient towards approach.
    pub orient: bool,
}

impl NormalSampler for Isotropic {
    fn sample(&self, pairs: &[PairGeometry], rng: &mut Stream, out: &mut [Vec3]) {
        for (p, n) in pairs.iter().zip(out.iter_mut()) {
            let u = unit_from_uniform(rng.random(), rng.random());
            *n = if self.orient { oriented(u, &p.g) } else { u };
        }
    }

    fn uses_separation(&self) -> bool {
        false
    }
}
