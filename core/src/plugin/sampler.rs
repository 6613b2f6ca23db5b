//! The collision normal of a DSMC pair (the paper's three variants of n_ij, and more).

use crate::build::{BuildCtx, ParamError};
use crate::math::Vec3;
use crate::rng::Stream;
use std::fmt;

/// A pair picked for a DSMC collision.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairGeometry {
    /// Separation r_j - r_i of the centres (m), minimum image.
    pub dr: Vec3,
    /// Relative velocity v_j - v_i (m/s).
    pub g: Vec3,
}

/// Samples unit collision normals n (from i to j: the pair collides if n.g < 0).
pub trait NormalSampler: Send + Sync + fmt::Debug {
    /// A unit normal for each pair into `out`, drawing from `rng`.
    fn sample(&self, pairs: &[PairGeometry], rng: &mut Stream, out: &mut [Vec3]);

    /// Whether the normals depend on the separation `dr`. A sampler that returns false
    /// (the normal depends on `g` and the random stream only) is given `dr = 0`, so that
    /// the engine need not load the positions of the pairs it tries; the default, true,
    /// is always safe.
    fn uses_separation(&self) -> bool {
        true
    }
}

/// Config of a [`NormalSampler`] (`sampler` of `dsmc_ntc`).
#[typetag::serde(tag = "type")]
pub trait NormalSamplerConfig: fmt::Debug + Send + Sync {
    /// Builds the sampler.
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn NormalSampler>, ParamError>;
}
super::plugin_kind!(NormalSamplerConfig, NormalSampler);
