//! Small numeric helpers shared by the core and the plugins.
//!
//! Every quantity is an `f64` in SI units. Vectors are [`Vec3`] (nalgebra), so that
//! physics code reads like the formulas in `docs/theory.md`.

/// A 3-vector of `f64` (metres, metres per second, radians per second, ... as documented
/// where it is used).
pub type Vec3 = nalgebra::Vector3<f64>;

/// An axis-aligned box `[min, max]` in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner (m).
    pub min: Vec3,
    /// Upper corner (m).
    pub max: Vec3,
}

impl Aabb {
    /// The box spanned by two corners (m); `min` must be below `max` on every axis.
    pub fn new(min: Vec3, max: Vec3) -> Self {
        Self { min, max }
    }

    /// Edge lengths `max - min` (m).
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }

    /// Volume (m^3).
    pub fn volume(&self) -> f64 {
        let s = self.size();
        s.x * s.y * s.z
    }

    /// Whether `p` lies in the half-open box `[min, max)`.
    pub fn contains(&self, p: &Vec3) -> bool {
        (0..3).all(|k| p[k] >= self.min[k] && p[k] < self.max[k])
    }
}

/// Neumaier's compensated sum: the error of a sum of `n` terms stays at a few ulps of the
/// largest partial sum instead of growing with `n`.
///
/// ```
/// use dusty_core::math::NeumaierSum;
/// let mut s = NeumaierSum::default();
/// for x in [1.0, 1e100, 1.0, -1e100] { s.add(x); }
/// assert_eq!(s.value(), 2.0);
/// ```
#[derive(Clone, Copy, Debug, Default)]
pub struct NeumaierSum {
    sum: f64,
    carry: f64,
}

impl NeumaierSum {
    /// Adds one term.
    #[inline]
    pub fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.carry += (self.sum - t) + x;
        } else {
            self.carry += (x - t) + self.sum;
        }
        self.sum = t;
    }

    /// Adds another partial sum.
    pub fn merge(&mut self, other: &NeumaierSum) {
        self.add(other.sum);
        self.add(other.carry);
    }

    /// The compensated total.
    pub fn value(&self) -> f64 {
        self.sum + self.carry
    }
}

/// A compensated sum of 3-vectors, component by component.
#[derive(Clone, Copy, Debug, Default)]
pub struct NeumaierSum3 {
    parts: [NeumaierSum; 3],
}

impl NeumaierSum3 {
    /// Adds one vector.
    #[inline]
    pub fn add(&mut self, v: &Vec3) {
        for k in 0..3 {
            self.parts[k].add(v[k]);
        }
    }

    /// Adds another partial sum.
    pub fn merge(&mut self, other: &NeumaierSum3) {
        for k in 0..3 {
            self.parts[k].merge(&other.parts[k]);
        }
    }

    /// The compensated total.
    pub fn value(&self) -> Vec3 {
        Vec3::new(
            self.parts[0].value(),
            self.parts[1].value(),
            self.parts[2].value(),
        )
    }
}

/// Number of particles a parallel stage hands to one task. Fixed (not derived from the
/// thread count) so that chunked reductions add in the same order for any `--threads`.
pub const CHUNK: usize = 2048;

/// A unit vector from two uniform numbers `a, b` in `[0, 1)`, uniform on the sphere:
/// `cos chi = 2 b - 1`, `eps = 2 pi a`.
///
/// ```
/// let n = dusty_core::math::unit_from_uniform(0.25, 0.5);
/// assert!((n.norm() - 1.0).abs() < 1e-15);
/// assert!(n.x.abs() < 1e-15); // cos chi = 0 for b = 1/2
/// ```
pub fn unit_from_uniform(a: f64, b: f64) -> Vec3 {
    let c = 2.0 * b - 1.0;
    let s = (1.0 - c * c).max(0.0).sqrt();
    let e = std::f64::consts::TAU * a;
    Vec3::new(c, s * e.cos(), s * e.sin())
}

/// Levenshtein edit distance between two strings (by characters).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        cur[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// The candidate nearest to `name` by edit distance, if it is close enough to be a likely
/// typo (at most a third of the longer name's length, and at least 1 edit allowed).
pub fn nearest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    candidates
        .into_iter()
        .map(|c| (edit_distance(name, c), c))
        .filter(|(d, c)| *d <= (name.len().max(c.len()) / 3).max(1))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distance_of_known_pairs() {
        assert_eq!(edit_distance("dsmc_ntcc", "dsmc_ntc"), 1);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
    }

    #[test]
    fn nearest_picks_the_typo_and_rejects_strangers() {
        let known = ["none", "dem_exact", "dem_probe", "dsmc_ntc"];
        assert_eq!(nearest("dsmc_ntcc", known), Some("dsmc_ntc"));
        assert_eq!(nearest("dem_exat", known), Some("dem_exact"));
        assert_eq!(nearest("lattice_boltzmann", known), None);
    }

    #[test]
    fn compensated_sum_beats_naive_sum() {
        let mut s = NeumaierSum::default();
        let mut naive = 0.0;
        for _ in 0..1_000_000 {
            s.add(0.1);
            naive += 0.1;
        }
        assert!((s.value() - 100_000.0).abs() < 1e-9);
        assert!((naive - 100_000.0f64).abs() > 1e-7);
    }
}
