//! Collision-normal samplers for DSMC pairs (the paper's three variants of n_ij):
//! `centers` (line of centres), `isotropic` (uniform on the sphere), `bird` (impact
//! parameter around the relative velocity). Each returns a unit n from i to j.
//!
//! Orientation: a pair collides only if it approaches along n, n.(v_j - v_i) < 0. The line
//! of centres and an isotropic direction point either way; taken literally (the paper's
//! text), half of the accepted pairs would then be discarded and the collision frequency
//! would be half the rate that NTC was built to reproduce. So `centers` and `isotropic`
//! orient n towards approach by default (`orient = true`); `orient = false` follows the
//! paper to the letter.

mod bird;
mod centers;
mod isotropic;

pub use bird::{Bird, BirdConfig, normal_pair, unit_circle};
pub use centers::{Centers, CentersConfig};
pub use isotropic::{Isotropic, IsotropicConfig};

use dusty_core::Vec3;

/// Flips `n` if the pair recedes along it (n.g > 0 with g = v_j - v_i).
#[inline]
pub fn oriented(n: Vec3, g: &Vec3) -> Vec3 {
    if n.dot(g) > 0.0 { -n } else { n }
}

pub(crate) fn yes() -> bool {
    true
}
