//! Keyed random streams: results that do not depend on the thread count.
//!
//! Every random number in dusty comes from a stream opened for a key
//! `(seed, step, purpose, index)`: `index` is a particle id, a cell number or a face.
//! The key is hashed (SplitMix64 finaliser, applied once per key word) into the 64-bit seed
//! of a Xoshiro256++ generator. Two streams with different keys are independent for every
//! practical purpose (a key collision has probability 2^-64), and a stream depends only on
//! its key, never on which thread opens it or in what order, so a run gives the same bits
//! for any `--threads`. This is the counter-based design of Salmon et al. (2011, "Random123")
//! with a hash in place of their block cipher.

use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;

/// The generator behind every stream.
pub type Stream = Xoshiro256PlusPlus;

/// What a stream is used for; part of its key, so that two uses never share numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u64)]
pub enum Purpose {
    /// Initial fill of the domain.
    Fill = 1,
    /// Particles injected at inflow faces.
    Inflow = 2,
    /// Collision trials (DSMC pair choice and acceptance), one stream per cell.
    Collisions = 3,
    /// Collision-normal sampling, one stream per cell.
    Normals = 4,
    /// Wall interactions, one stream per particle.
    Walls = 5,
    /// Free for plugins outside the tree: `Purpose::Plugin` keys also take the plugin's
    /// own number in `index`'s high bits, as it chooses.
    Plugin = 6,
}

/// SplitMix64's finaliser (Steele, Lea, Flood 2014): a bijection of `u64` with full
/// avalanche.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The 64-bit key hash of `(seed, step, purpose, index)`.
#[inline]
pub fn key_hash(seed: u64, step: u64, purpose: Purpose, index: u64) -> u64 {
    const G: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut h = mix64(seed.wrapping_add(G));
    h = mix64(h ^ (purpose as u64).wrapping_mul(G));
    h = mix64(h ^ step.wrapping_add(G.rotate_left(17)));
    mix64(h ^ index.wrapping_add(G.rotate_left(41)))
}

/// Opens the stream for a key.
///
/// ```
/// use dusty_core::rng::{stream, Purpose};
/// use rand::RngExt;
/// let a: f64 = stream(1, 7, Purpose::Fill, 3).random();
/// let b: f64 = stream(1, 7, Purpose::Fill, 3).random();
/// let c: f64 = stream(1, 7, Purpose::Fill, 4).random();
/// assert_eq!(a, b);
/// assert_ne!(a, c);
/// ```
#[inline]
pub fn stream(seed: u64, step: u64, purpose: Purpose, index: u64) -> Stream {
    Stream::seed_from_u64(key_hash(seed, step, purpose, index))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn neighbouring_keys_give_uncorrelated_uniforms() {
        // First draws of 20000 streams with consecutive indices: mean 1/2 and lag-1
        // correlation 0 within 5 standard errors.
        let n = 20_000;
        let x: Vec<f64> = (0..n)
            .map(|i| stream(42, 0, Purpose::Collisions, i).random::<f64>())
            .collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        assert!((mean - 0.5).abs() < 5.0 * (1.0 / 12.0f64 / n as f64).sqrt());
        let var = 1.0 / 12.0;
        let c: f64 = x
            .windows(2)
            .map(|w| (w[0] - 0.5) * (w[1] - 0.5))
            .sum::<f64>()
            / (n - 1) as f64
            / var;
        assert!(c.abs() < 5.0 / (n as f64).sqrt(), "lag-1 correlation {c}");
    }

    #[test]
    fn every_key_word_matters() {
        let base = key_hash(1, 2, Purpose::Fill, 3);
        assert_ne!(base, key_hash(2, 2, Purpose::Fill, 3));
        assert_ne!(base, key_hash(1, 3, Purpose::Fill, 3));
        assert_ne!(base, key_hash(1, 2, Purpose::Inflow, 3));
        assert_ne!(base, key_hash(1, 2, Purpose::Fill, 4));
        // swapping step and index must not give the same key
        assert_ne!(
            key_hash(1, 2, Purpose::Fill, 3),
            key_hash(1, 3, Purpose::Fill, 2)
        );
    }
}
