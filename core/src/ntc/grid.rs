//! The DSMC cells: a uniform grid over the domain box ([`CellGrid`]), and the cells of a
//! slice of positions, four at a time with AVX2 where the processor has it
//! ([`CellGrid::cells`]; the counting sort of every step computes each particle's cell
//! twice, and the scalar cell, about 13 cycles, was half of the sort's time).

use crate::Vec3;
use crate::math::Aabb;

/// The cells: a uniform grid over the domain box.
#[derive(Clone, Debug, PartialEq)]
pub struct CellGrid {
    origin: Vec3,
    inv: Vec3,
    n: [usize; 3],
    periodic: [bool; 3],
    /// Volume of one cell (m^3).
    pub volume: f64,
}

impl CellGrid {
    /// A grid of `n` cells per axis over `bounds`.
    pub fn new(bounds: &Aabb, periodic: [bool; 3], n: [usize; 3]) -> Self {
        let size = bounds.size();
        let w = Vec3::from_fn(|k, _| size[k] / n[k] as f64);
        Self {
            origin: bounds.min,
            inv: Vec3::from_fn(|k, _| 1.0 / w[k]),
            n,
            periodic,
            volume: w.x * w.y * w.z,
        }
    }

    /// Cells per axis.
    pub fn dims(&self) -> [usize; 3] {
        self.n
    }

    /// Number of cells.
    pub fn count(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    /// The cell of a position (wrapped on periodic axes, clamped on the others).
    #[inline(always)]
    pub fn cell(&self, p: &Vec3) -> usize {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let x = (p[k] - self.origin[k]) * self.inv[k];
            let n = self.n[k] as i64;
            let t = x as i64;
            let i = if (t as f64) > x {
                t.saturating_sub(1)
            } else {
                t
            };
            c[k] = if self.periodic[k] {
                // a particle is at most a period out after one step
                if i < 0 {
                    if i >= -n {
                        (i + n) as usize
                    } else {
                        i.rem_euclid(n) as usize
                    }
                } else if i >= n {
                    if i < 2 * n {
                        (i - n) as usize
                    } else {
                        i.rem_euclid(n) as usize
                    }
                } else {
                    i as usize
                }
            } else {
                i.clamp(0, n - 1) as usize
            };
        }
        (c[0] * self.n[1] + c[1]) * self.n[2] + c[2]
    }
}

impl CellGrid {
    /// Calls `f(k, cell)` for every position `pos[k]`, in order, with the cell of
    /// [`CellGrid::cell`]. On x86-64 with AVX2 (detected at run time), four positions at a
    /// time: the same arithmetic on four lanes, (p - origin) * inv, then floor, then one
    /// period added or taken away (periodic axes) or a clamp to [0, n - 1] (the others), then
    /// the index (c0 n1 + c1) n2 + c2 as a sum of whole numbers below 2^31, exact in f64; a
    /// group with a floor outside [-n, 2n) on any axis (a particle more than a period out,
    /// or NaN) takes the scalar path. The cells are therefore those of `cell`, bit for bit
    /// (unit test against it).
    #[inline]
    pub fn cells<F: FnMut(usize, usize)>(&self, pos: &[Vec3], mut f: F) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2.
            unsafe { avx2::cells(self, pos, f) };
            return;
        }
        for (k, x) in pos.iter().enumerate() {
            f(k, self.cell(x));
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::CellGrid;
    use crate::Vec3;
    use std::arch::x86_64::*;

    // four positions are twelve consecutive f64
    const _: () = assert!(size_of::<Vec3>() == 3 * size_of::<f64>());

    /// [`CellGrid::cells`] four positions at a time. Four positions load as three vectors
    /// of four lanes, x y z x | y z x y | z x y z: lane l of vector v holds axis
    /// (4 v + l) mod 3, so every per-axis constant is a vector of that pattern.
    #[target_feature(enable = "avx2")]
    pub(super) fn cells<F: FnMut(usize, usize)>(g: &CellGrid, pos: &[Vec3], mut f: F) {
        let stride = [(g.n[1] * g.n[2]) as f64, g.n[2] as f64, 1.0];
        let pattern = |val: [f64; 3]| -> [[f64; 4]; 3] {
            std::array::from_fn(|v| std::array::from_fn(|l| val[(4 * v + l) % 3]))
        };
        let n = g.n.map(|n| n as f64);
        let lanes = [
            pattern([g.origin.x, g.origin.y, g.origin.z]),
            pattern([g.inv.x, g.inv.y, g.inv.z]),
            pattern(n),
            pattern(n.map(|n| n - 1.0)),
            pattern(n.map(|n| -n)),
            pattern(n.map(|n| 2.0 * n)),
            pattern(stride),
            pattern(
                g.periodic
                    .map(|p| if p { f64::from_bits(u64::MAX) } else { 0.0 }),
            ),
        ];
        let mut c = [[_mm256_setzero_pd(); 3]; 8];
        for (cv, lv) in c.iter_mut().zip(&lanes) {
            for (x, l) in cv.iter_mut().zip(lv) {
                *x = _mm256_setr_pd(l[0], l[1], l[2], l[3]);
            }
        }
        let [origin, inv, n, n_less, lo, hi, stride, periodic] = c;
        let zero = _mm256_setzero_pd();
        let mut quads = pos.chunks_exact(4);
        let mut base = 0;
        for q in &mut quads {
            let p = q.as_ptr() as *const f64;
            let mut w = [0.0f64; 12];
            let mut ok = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
            for v in 0..3 {
                // SAFETY: q is four Vec3, twelve f64 in a row; w holds twelve.
                let x = unsafe { _mm256_loadu_pd(p.add(4 * v)) };
                let x = _mm256_mul_pd(_mm256_sub_pd(x, origin[v]), inv[v]);
                let fl = _mm256_floor_pd(x);
                ok = _mm256_and_pd(ok, _mm256_cmp_pd::<_CMP_GE_OQ>(fl, lo[v]));
                ok = _mm256_and_pd(ok, _mm256_cmp_pd::<_CMP_LT_OQ>(fl, hi[v]));
                let below = _mm256_cmp_pd::<_CMP_LT_OQ>(fl, zero);
                let above = _mm256_cmp_pd::<_CMP_GE_OQ>(fl, n[v]);
                let wrapped = _mm256_add_pd(fl, _mm256_and_pd(below, n[v]));
                let wrapped = _mm256_sub_pd(wrapped, _mm256_and_pd(above, n[v]));
                let clamped = _mm256_min_pd(_mm256_max_pd(fl, zero), n_less[v]);
                let cell = _mm256_blendv_pd(clamped, wrapped, periodic[v]);
                unsafe {
                    _mm256_storeu_pd(w.as_mut_ptr().add(4 * v), _mm256_mul_pd(cell, stride[v]))
                };
            }
            if _mm256_movemask_pd(ok) == 0b1111 {
                for k in 0..4 {
                    f(base + k, (w[3 * k] + w[3 * k + 1] + w[3 * k + 2]) as usize);
                }
            } else {
                for (k, x) in q.iter().enumerate() {
                    f(base + k, g.cell(x));
                }
            }
            base += 4;
        }
        for (k, x) in quads.remainder().iter().enumerate() {
            f(base + k, g.cell(x));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;
    use rand::SeedableRng;

    /// The cell by the definition: floor of the cell coordinate, wrapped by rem_euclid on
    /// a periodic axis and clamped on the other.
    fn reference(g: &CellGrid, p: &Vec3) -> usize {
        let c: [usize; 3] = std::array::from_fn(|k| {
            let n = g.n[k] as f64;
            let i = ((p[k] - g.origin[k]) * g.inv[k]).floor();
            if g.periodic[k] {
                (i.rem_euclid(n) as usize).min(g.n[k] - 1)
            } else {
                i.clamp(0.0, n - 1.0) as usize
            }
        });
        (c[0] * g.n[1] + c[1]) * g.n[2] + c[2]
    }

    #[test]
    fn the_cell_is_the_floor_wrapped_or_clamped_within_and_beyond_a_period() {
        let bounds = Aabb::new(Vec3::new(-0.3, 0.1, 2.0), Vec3::new(0.7, 0.4, 2.5));
        let g = CellGrid::new(&bounds, [true, false, true], [7, 5, 3]);
        let size = bounds.size();
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(5);
        for _ in 0..200_000 {
            // mostly inside or one period out, some several periods out
            let spread = if rng.random::<f64>() < 0.9 { 3.0 } else { 40.0 };
            let p =
                bounds.min + Vec3::from_fn(|k, _| size[k] * spread * (rng.random::<f64>() - 0.5));
            assert_eq!(g.cell(&p), reference(&g, &p), "at {p:?}");
        }
        // the edges: exactly on a face, and one ulp below the lower face, whose coordinate
        // plus n rounds to n
        let below = bounds.min.map(f64::next_down);
        for p in [bounds.min, bounds.max, below, bounds.max.map(f64::next_up)] {
            assert_eq!(g.cell(&p), reference(&g, &p), "at {p:?}");
        }
        assert_eq!(
            g.cell(&below),
            (6 * 5) * 3 + 2,
            "the last cell on periodic axes"
        );
        // NaN takes cell 0 on every axis instead of indexing out of the grid
        assert_eq!(g.cell(&Vec3::repeat(f64::NAN)), 0);
    }

    #[test]
    fn the_cells_of_a_slice_are_the_scalar_cells_of_each_position() {
        let bounds = Aabb::new(Vec3::new(-0.3, 0.1, 2.0), Vec3::new(0.7, 0.4, 2.5));
        let size = bounds.size();
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(9);
        let special = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -1e300,
            1e300,
            -0.0,
            bounds.min.x.next_down(),
        ];
        for periodic in [
            [true; 3],
            [false; 3],
            [true, false, true],
            [false, true, false],
        ] {
            let g = CellGrid::new(&bounds, periodic, [7, 5, 3]);
            // mostly inside or one period out, some far out or not finite, and a length
            // that is no multiple of four
            let pos: Vec<Vec3> = (0..100_003)
                .map(|_| {
                    let spread = if rng.random::<f64>() < 0.95 {
                        3.0
                    } else {
                        40.0
                    };
                    let mut p = bounds.min
                        + Vec3::from_fn(|k, _| size[k] * spread * (rng.random::<f64>() - 0.5));
                    if rng.random::<f64>() < 0.01 {
                        p[rng.random_range(0..3)] = special[rng.random_range(0..special.len())];
                    }
                    p
                })
                .collect();
            let mut seen = 0;
            g.cells(&pos, |k, c| {
                assert_eq!(k, seen, "in order");
                assert_eq!(c, g.cell(&pos[k]), "at {:?} ({periodic:?})", pos[k]);
                seen += 1;
            });
            assert_eq!(seen, pos.len());
        }
    }
}
