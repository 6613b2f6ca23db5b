//! `centers`: n along the line of centres, n = (r_j - r_i) / |r_j - r_i| (minimum image),
//! the paper's first variant. In a homogeneous gas the positions inside a cell carry no
//! information about the velocities, so the angle between n and the relative velocity is
//! that of an isotropic n (density sin chi once oriented), not the hard-sphere sin 2 chi.

use super::{oriented, yes};
use dusty_core::Vec3;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::math::unit_from_uniform;
use dusty_core::plugin::{NormalSampler, NormalSamplerConfig, PairGeometry};
use dusty_core::rng::Stream;
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// Config of `centers`.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CentersConfig {
    /// Orient n so that the pair approaches along it (see the module docs of `samplers`).
    #[serde(default = "yes")]
    pub orient: bool,
}

#[typetag::serde(name = "centers")]
impl NormalSamplerConfig for CentersConfig {
    fn build(&self, _ctx: &BuildCtx) -> Result<Box<dyn NormalSampler>, ParamError> {
        Ok(Box::new(Centers {
            orient: self.orient,
        }))
    }
}
dusty_core::register_plugin!(
    NormalSampler,
    "centers",
    "n along the line of centres (paper variant 1)"
);

/// The line-of-centres sampler.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Centers {
    /// Orient towards approach.
    pub orient: bool,
}

impl NormalSampler for Centers {
    fn sample(&self, pairs: &[PairGeometry], rng: &mut Stream, out: &mut [Vec3]) {
        for (p, n) in pairs.iter().zip(out.iter_mut()) {
            let d = p.dr.norm();
            // coincident centres: no line, take a random one
            let u = if d > 0.0 {
                p.dr / d
            } else {
                unit_from_uniform(rng.random(), rng.random())
            };
            *n = if self.orient { oriented(u, &p.g) } else { u };
        }
    }
}
