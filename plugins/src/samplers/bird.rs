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
    let (x, y, r2) = disc_point(rng);
    let r = r2.sqrt();
    (x / r, y / r)
}

/// A point (x, y) drawn uniformly in the unit disc (by rejection from the square, the
/// centre left out) and its squared radius: (x, y) / r is uniform on the circle.
#[inline]
fn disc_point(rng: &mut Stream) -> (f64, f64, f64) {
    loop {
        let x: f64 = 2.0 * rng.random::<f64>() - 1.0;
        let y: f64 = 2.0 * rng.random::<f64>() - 1.0;
        let r2 = x * x + y * y;
        if r2 > 1e-12 && r2 <= 1.0 {
            return (x, y, r2);
        }
    }
}

/// An orthonormal pair (j'', k'') normal to the unit vector `a`.
#[inline]
pub fn normal_pair(a: &Vec3) -> (Vec3, Vec3) {
    let j = a.cross(&least_aligned_axis(a)).normalize();
    (j, a.cross(&j))
}

/// The first of x and y whose component along the unit vector `a` is below 0.57, else z,
/// whose component is then at most sqrt(1 - 2 x 0.57^2) = 0.59: an axis at least 53
/// degrees from `a`, for a well-conditioned cross product.
#[inline]
fn least_aligned_axis(a: &Vec3) -> Vec3 {
    if a.x.abs() < 0.57 {
        Vec3::x()
    } else if a.y.abs() < 0.57 {
        Vec3::y()
    } else {
        Vec3::z()
    }
}

impl NormalSampler for Bird {
    fn sample(&self, pairs: &[PairGeometry], rng: &mut Stream, out: &mut [Vec3]) {
        for (p, n) in pairs.iter().zip(out.iter_mut()) {
            let gl = p.g.norm();
            if gl == 0.0 {
                *n = unit_from_uniform(rng.random(), rng.random());
                continue;
            }
            let axis = p.g * (-1.0 / gl); // (v_i - v_j) / |v_i - v_j|
            // j'' = t / |t| and k'' = axis x j'' = w / |t| (normal_pair's), and the circle's
            // point (x, y) / r: the tangential part sin chi (x j'' + y k'') / r with one
            // square root and one division, not three of each (a chain of them that each
            // accepted pair waited on)
            let t = axis.cross(&least_aligned_axis(&axis));
            let w = axis.cross(&t);
            let beta: f64 = rng.random();
            let c = beta.sqrt();
            let (x, y, r2) = disc_point(rng);
            let q = ((1.0 - beta).max(0.0) / (r2 * t.norm_squared())).sqrt();
            *n = axis * c + (t * x + w * y) * q;
        }
    }

    fn uses_separation(&self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dusty_core::rng::{Purpose, stream};

    /// The sampler as Bird writes it: i'' from the relative velocity, (j'', k'') normal to
    /// it, and the azimuth's cosine and sine, each normalised on its own.
    fn bird_as_written(g: Vec3, rng: &mut Stream) -> Vec3 {
        let axis = -g / g.norm();
        let (j, k) = normal_pair(&axis);
        let beta: f64 = rng.random();
        let (c, s) = (beta.sqrt(), (1.0 - beta).sqrt());
        let (ce, se) = unit_circle(rng);
        axis * c + j * (s * ce) + k * (s * se)
    }

    #[test]
    fn the_folded_normalisations_give_birds_normal_to_rounding() {
        // the same draws, relative velocities of every direction and of magnitudes 1e-6
        // to 1e4 m/s, each axis the least aligned one somewhere
        let mut draw = stream(7, 0, Purpose::Collisions, 0);
        for case in 0..2000u64 {
            let g = unit_from_uniform(draw.random(), draw.random())
                * 10f64.powf(draw.random_range(-6.0..4.0));
            let (mut a, mut b) = (
                stream(3, case, Purpose::Collisions, 1),
                stream(3, case, Purpose::Collisions, 1),
            );
            let mut n = [Vec3::zeros()];
            Bird.sample(
                &[PairGeometry {
                    dr: Vec3::zeros(),
                    g,
                }],
                &mut a,
                &mut n,
            );
            let want = bird_as_written(g, &mut b);
            assert!(
                (n[0] - want).norm() < 1e-14,
                "g {g:?}: {:?} vs {want:?}",
                n[0]
            );
            assert!((n[0].norm() - 1.0).abs() < 1e-14);
            // both consumed the same draws
            assert_eq!(a.random::<u64>(), b.random::<u64>());
        }
    }
}
