//! `bird`: Bird's hard-sphere impact (Bird 1994, the paper's third variant). The impact
//! parameter b, the projection of the contact normal on the plane normal to the relative
//! velocity, is distributed on [0, r_i + r_j] with density proportional to b: with
//! cos chi = sqrt(beta), b = (r_i + r_j) sin chi and b^2 is uniform. n makes the angle chi
//! with the approach direction and has azimuth eps = 2 pi alpha about it:
//!
//! n = i'' cos chi + j'' sin chi cos eps + k'' sin chi sin eps, i'' = (v_i - v_j) / |v_i - v_j|.
//!
//! The paper writes i'' = (v_j - v_i) / |v_j - v_i|, for which n.(v_j - v_i) = |g| cos chi > 0
//! and no pair would ever pass its own approach test; the axis is the approach direction.
//! The angle between n and the relative velocity then has the hard-sphere density
//! sin 2 chi, as in the event-driven DEM.

use dusty_core::Vec3;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::math::unit_from_uniform;
use dusty_core::plugin::{NormalSampler, NormalSamplerConfig, PairGeometry};
use dusty_core::rng::Stream;
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// Config of `bird` (no parameters).
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BirdConfig {}

#[typetag::serde(name = "bird")]
impl NormalSamplerConfig for BirdConfig {
    fn build(&self, _ctx: &BuildCtx) -> Result<Box<dyn NormalSampler>, ParamError> {
        Ok(Box::new(Bird))
    }
}
dusty_core::register_plugin!(
    NormalSampler,
    "bird",
    "Bird's impact parameter around the relative velocity (paper variant 3, hard-sphere angles)"
);

/// Bird's sampler.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Bird;

/// (cos eps, sin eps) for eps uniform on [0, 2 pi): a point drawn uniformly in the unit
/// disc and scaled to the circle (no trigonometric call).
#[inline]
pub fn unit_circle(rng: &mut Stream) -> (f64, f64) {
    loop {
        let x: f64 = 2.0 * rng.random::<f64>() - 1.0;
        let y: f64 = 2.0 * rng.random::<f64>() - 1.0;
        let r2 = x * x + y * y;
        if r2 > 1e-12 && r2 <= 1.0 {
            let r = r2.sqrt();
            return (x / r, y / r);
        }
    }
}

/// An orthonormal pair (j'', k'') normal to the unit vector `a`.
#[inline]
pub fn normal_pair(a: &Vec3) -> (Vec3, Vec3) {
    // the axis least aligned with a, for a well-conditioned cross product
    let e = if a.x.abs() < 0.57 {
        Vec3::x()
    } else if a.y.abs() < 0.57 {
        Vec3::y()
    } else {
        Vec3::z()
    };
    let j = a.cross(&e).normalize();
    (j, a.cross(&j))
}

impl NormalSampler for Bird {
    fn sample(&self, pairs: &[PairGeometry], rng: &mut Stream, out: &mut [Vec3]) {
        for (p, n) in pairs.iter().zip(out.iter_mut()) {
            let gl = p.g.norm();
            if gl == 0.0 {
                *n = unit_from_uniform(rng.random(), rng.random());
                continue;
            }
            let axis = -p.g / gl; // (v_i - v_j) / |v_i - v_j|
            let (j, k) = normal_pair(&axis);
            let beta: f64 = rng.random();
            let c = beta.sqrt();
            let s = (1.0 - beta).max(0.0).sqrt();
            let (ce, se) = unit_circle(rng);
            *n = axis * c + j * (s * ce) + k * (s * se);
        }
    }

    fn uses_separation(&self) -> bool {
        false
    }
}
