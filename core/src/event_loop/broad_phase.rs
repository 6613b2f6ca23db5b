//! The broad phase of the event-driven DEM: each particle's path over the step in an
//! `f32` bounding box, a uniform grid of cells over the domain box (stored as columns
//! along z in 4 x 4 tiles) in which a box lives in its home cell, and the box-against-box
//! test of a partner search (on x86-64 three axes at once in SSE2 lanes, the same bits
//! as the scalar definition [`overlap`]).

use crate::Vec3;
use crate::plugin::Segment;

/// floor(x) without a libm call (exact for |x| < 2^52).
#[inline(always)]
pub(super) fn floor(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x { t - 1.0 } else { t }
}

/// The nearest integer to x, halves up (|x| < 2^52).
#[inline(always)]
pub(super) fn round(x: f64) -> f64 {
    floor(x + 0.5)
}

/// The cell `c` (a whole number) wrapped into 0..n: by one comparison where it lies
/// within a period of the box, as a search range's ends do (a box is under half a period
/// wide), else by a division.
#[inline(always)]
pub(super) fn wrap(c: f64, n: usize) -> usize {
    let m = n as f64;
    if (0.0..m).contains(&c) {
        c as usize
    } else if (-m..0.0).contains(&c) {
        (c + m) as usize
    } else if (m..2.0 * m).contains(&c) {
        (c - m) as usize
    } else {
        (c as i64).rem_euclid(n as i64) as usize
    }
}

/// The cells of a [`BroadPhaseGrid::span`] (first, count) on an axis of `n` cells, in order, wrapping
/// from n - 1 to 0.
#[inline(always)]
pub(super) fn walk((first, count): (usize, usize), n: usize) -> impl Iterator<Item = usize> {
    (first..first + count).map(move |c| if c >= n { c - n } else { c })
}

/// A path's bounding box in `f32`, relative to the grid origin, rounded outwards (laid
/// out as written: [`BoxTest`] loads it in two 16-byte reads).
#[derive(Clone, Copy, Debug, Default)]
#[repr(C)]
pub(super) struct Box32 {
    pub(super) lo: [f32; 3],
    pub(super) hi: [f32; 3],
}

impl Box32 {
    pub(super) fn new(lo: &Vec3, hi: &Vec3, origin: &Vec3) -> Self {
        // outwards without branches: moved out by 2^-22 of the value (four times the
        // rounding of the conversion, 2^-24) and 1e-30 m (the absolute rounding of f32's
        // subnormals), then rounded to nearest, which cannot bring it back past x
        let down = |x: f64| (x - x.abs() * (1.0 / 4194304.0) - 1e-30) as f32;
        let up = |x: f64| (x + x.abs() * (1.0 / 4194304.0) + 1e-30) as f32;
        Self {
            lo: std::array::from_fn(|k| down(lo[k] - origin[k])),
            hi: std::array::from_fn(|k| up(hi[k] - origin[k])),
        }
    }

    #[inline(always)]
    pub(super) fn centre(&self, k: usize) -> f64 {
        0.5 * (self.lo[k] as f64 + self.hi[k] as f64)
    }

    pub(super) fn extent(&self) -> f64 {
        (0..3)
            .map(|k| self.hi[k] as f64 - self.lo[k] as f64)
            .fold(0.0, f64::max)
    }
}

/// Cells per tile edge in x and y: the grid is stored as columns along z, the columns in
/// TILE x TILE tiles, so that a cell's z neighbours are contiguous in memory and its x and
/// y neighbours are near.
pub(super) const TILE: usize = 4;

/// A uniform grid over the domain box. Coordinates are relative to the grid origin (the
/// domain's lower corner).
#[derive(Clone, Debug, Default)]
pub(super) struct BroadPhaseGrid {
    pub(super) width: [f64; 3],
    pub(super) inv: [f64; 3],
    /// 1 / cells per axis.
    pub(super) inv_n: [f64; 3],
    pub(super) length: [f64; 3],
    pub(super) n: [usize; 3],
    pub(super) tiles: [usize; 3],
    pub(super) periodic: [bool; 3],
}

impl BroadPhaseGrid {
    /// Cells of width at least `h`, at most about `max_cells` of them.
    pub(super) fn new(size: &Vec3, periodic: [bool; 3], h: f64, max_cells: usize) -> Self {
        let mut n: [usize; 3] = std::array::from_fn(|k| {
            let cells = (size[k] / h).floor();
            if cells.is_finite() {
                (cells as usize).clamp(1, 1 << 16)
            } else {
                1
            }
        });
        let padded =
            |n: &[usize; 3]| n[0].div_ceil(TILE) * n[1].div_ceil(TILE) * TILE * TILE * n[2];
        while padded(&n) > max_cells.max(TILE * TILE * TILE) && n.iter().any(|&c| c > 1) {
            n = n.map(|c| (c - c / 4).max(1));
        }
        Self::with_counts(std::array::from_fn(|k| size[k]), periodic, n)
    }

    /// The grid of `n` cells per axis over a box of edges `length` (m).
    pub(super) fn with_counts(length: [f64; 3], periodic: [bool; 3], n: [usize; 3]) -> Self {
        let width: [f64; 3] = std::array::from_fn(|k| length[k] / n[k] as f64);
        Self {
            width,
            inv: width.map(|w| 1.0 / w),
            inv_n: n.map(|c| 1.0 / c as f64),
            length,
            n,
            tiles: n.map(|c| c.div_ceil(TILE)),
            periodic,
        }
    }

    pub(super) fn count(&self) -> usize {
        self.tiles[0] * self.tiles[1] * TILE * TILE * self.n[2]
    }

    /// Cell coordinate along `k` of (relative) coordinate `x`: wrapped on periodic axes,
    /// clamped on others, with whether `x` was inside the box there.
    #[inline]
    pub(super) fn coord(&self, k: usize, x: f64) -> (usize, bool) {
        let (_, cell, inside) = self.axis_cell(k, x);
        (cell, inside)
    }

    /// The cell along `k` of (relative) coordinate `x`: the whole number c = floor(x / w),
    /// c wrapped into 0..n on a periodic axis or clamped on a closed one, and whether `x`
    /// was inside the box there.
    #[inline(always)]
    pub(super) fn axis_cell(&self, k: usize, x: f64) -> (f64, usize, bool) {
        let c = floor(x * self.inv[k]);
        let n = self.n[k];
        if self.periodic[k] {
            (c, wrap(c, n), true)
        } else if c < 0.0 {
            (c, 0, false)
        } else if c >= n as f64 {
            (c, n - 1, false)
        } else {
            (c, c as usize, true)
        }
    }

    /// The index of column (x, y).
    #[inline(always)]
    pub(super) fn column(&self, x: usize, y: usize) -> usize {
        ((x / TILE) * self.tiles[1] + y / TILE) * TILE * TILE + (x % TILE) * TILE + y % TILE
    }

    #[inline(always)]
    pub(super) fn index(&self, c: [usize; 3]) -> usize {
        self.column(c[0], c[1]) * self.n[2] + c[2]
    }

    pub(super) fn decode(&self, idx: usize) -> [usize; 3] {
        let (col, z) = (idx / self.n[2], idx % self.n[2]);
        let (t, l) = (col / (TILE * TILE), col % (TILE * TILE));
        let (tx, ty) = (t / self.tiles[1], t % self.tiles[1]);
        [tx * TILE + l / TILE, ty * TILE + l % TILE, z]
    }

    /// The runs of z cells meeting [lo, hi] (relative), as (first, last) pairs: one run,
    /// or two where a periodic range wraps.
    #[inline]
    pub(super) fn z_runs(&self, lo: f64, hi: f64) -> ([(usize, usize); 2], usize) {
        let n = self.n[2];
        let a = floor(lo * self.inv[2]);
        let b = floor(hi * self.inv[2]);
        if !(a.is_finite() && b.is_finite()) {
            return ([(0, n - 1), (0, 0)], 1);
        }
        if self.periodic[2] {
            if b - a + 1.0 >= n as f64 {
                return ([(0, n - 1), (0, 0)], 1);
            }
            let (a, b) = (wrap(a, n), wrap(b, n));
            if a <= b {
                ([(a, b), (0, 0)], 1)
            } else {
                ([(a, n - 1), (0, b)], 2)
            }
        } else {
            let top = n as f64 - 1.0;
            (
                [
                    (a.clamp(0.0, top) as usize, b.clamp(0.0, top) as usize),
                    (0, 0),
                ],
                1,
            )
        }
    }

    /// The cells along `k` meeting [lo, hi] (relative), each once: the first (wrapped on a
    /// periodic axis, clamped on a closed one) and how many (at most all `n`); on a periodic
    /// axis those after the first go on past n - 1 at 0 ([`walk`]).
    #[inline(always)]
    pub(super) fn span(&self, k: usize, lo: f64, hi: f64) -> (usize, usize) {
        let n = self.n[k];
        let a = floor(lo * self.inv[k]);
        let b = floor(hi * self.inv[k]);
        if !(a.is_finite() && b.is_finite()) {
            (0, n)
        } else if self.periodic[k] {
            if b - a + 1.0 >= n as f64 {
                (0, n)
            } else {
                (wrap(a, n), (b - a) as usize + 1)
            }
        } else {
            let top = n as f64 - 1.0;
            let (a, b) = (a.clamp(0.0, top) as usize, b.clamp(0.0, top) as usize);
            (a, b - a + 1)
        }
    }

    /// The home cell of box `b`: the cell of its centre (wrapped on a periodic axis) if the
    /// box lies in it grown by half a cell ([`BroadPhaseGrid::fits`]), else None (a centre outside
    /// a closed axis, or a box too wide). Tested in the unwrapped cell c, which spares the
    /// image shift of `fits`.
    #[inline(always)]
    pub(super) fn home(&self, b: &Box32) -> Option<[usize; 3]> {
        let mut inside = true;
        let cc: [usize; 3] = std::array::from_fn(|k| {
            let (c, cell, ok) = self.axis_cell(k, b.centre(k));
            inside &= ok;
            let (lo, hi) = (b.lo[k] as f64 * self.inv[k], b.hi[k] as f64 * self.inv[k]);
            inside &= lo >= c - 0.5 + FIT_MARGIN && hi <= c + 1.5 - FIT_MARGIN;
            cell
        });
        inside.then_some(cc)
    }

    /// Whether `b` lies in cell `c` grown by half a cell, in the periodic image of `b`
    /// nearest to the cell, with a margin of FIT_MARGIN cells inside (so that the cell
    /// ranges of the search, rounded, cannot miss a partner that fits).
    #[inline]
    pub(super) fn fits(&self, b: &Box32, c: [usize; 3]) -> bool {
        (0..3).all(|k| {
            // in cells
            let lo = b.lo[k] as f64 * self.inv[k];
            let hi = b.hi[k] as f64 * self.inv[k];
            let home = c[k] as f64 + 0.5;
            let shift = if self.periodic[k] {
                let n = self.n[k] as f64;
                -n * round((0.5 * (lo + hi) - home) * self.inv_n[k])
            } else {
                0.0
            };
            lo + shift >= home - 1.0 + FIT_MARGIN && hi + shift <= home + 1.0 - FIT_MARGIN
        })
    }
}

/// The margin (in cells) inside which a box must fit its home cell grown by half a cell.
pub(super) const FIT_MARGIN: f64 = 1e-9;

/// Geometry of one step, shared by the pair tests.
#[derive(Clone, Copy)]
pub(super) struct StepGeom {
    pub(super) dt: f64,
    pub(super) period: [f64; 3],
    pub(super) periodic: [bool; 3],
}

/// Whether boxes `bi` and `bj` overlap, in the periodic image of `bj` nearest to `bi`,
/// and that image (in periods per axis), without a branch on the outcome. Box centres
/// lie within a period of each other (particles lie in the domain and boxes are shorter
/// than half a period), so one image step suffices. The definition of the test, which
/// [`BoxTest`] computes for many boxes at once (on x86-64 in SSE2 lanes, the same bits).
#[cfg(any(test, not(target_arch = "x86_64")))]
#[inline(always)]
pub(super) fn overlap(g: &StepGeom, bi: &Box32, bj: &Box32) -> (bool, [f32; 3]) {
    let mut image = [0.0f32; 3];
    let mut hit = true;
    for (k, im) in image.iter_mut().enumerate() {
        let mut d = (bj.lo[k] + bj.hi[k]) - (bi.lo[k] + bi.hi[k]); // twice the distance
        if g.periodic[k] {
            let l2 = 2.0 * g.period[k] as f32;
            let m = (d > 0.5 * l2) as i32 as f32 - (d < -0.5 * l2) as i32 as f32;
            *im = m;
            d -= m * l2;
        }
        hit &= d.abs() <= (bi.hi[k] - bi.lo[k]) + (bj.hi[k] - bj.lo[k]);
    }
    (hit, image)
}

/// A candidate partner of a prediction: its index and the periodic image of its box
/// that overlaps the predicted particle's (`overlap`); laid out as written, so that
/// [`BoxTest::test`] stores the image in one 16-byte write (then the index over its fourth
/// lane).
#[derive(Clone, Copy, Debug, Default)]
#[repr(C)]
pub(super) struct Candidate {
    pub(super) image: [f32; 3],
    pub(super) j: u32,
}

/// The terms of `overlap` for one box `bi`, to test many boxes against it: on x86-64,
/// the three axes at once in the lanes of SSE2 registers (part of the x86-64 baseline),
/// the same `f32` operations in the same order as `overlap`, so the same outcomes and
/// images to the bit. A non-periodic axis has half-period +inf and period 0: its image
/// is 0 and its distance unchanged, without a branch.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(super) struct BoxTest {
    /// lo + hi of `bi` per axis (twice its centre).
    pub(super) s: std::arch::x86_64::__m128,
    /// hi - lo of `bi` per axis.
    pub(super) w: std::arch::x86_64::__m128,
    /// The period per axis, doubled (0 on a non-periodic axis), and its half and minus
    /// its half (+inf and -inf there).
    pub(super) l2: std::arch::x86_64::__m128,
    pub(super) half: std::arch::x86_64::__m128,
    pub(super) nhalf: std::arch::x86_64::__m128,
}

#[cfg(target_arch = "x86_64")]
impl BoxTest {
    #[inline(always)]
    pub(super) fn new(g: &StepGeom, bi: &Box32) -> Self {
        use std::arch::x86_64::_mm_setr_ps;
        let l2: [f32; 3] = std::array::from_fn(|k| {
            if g.periodic[k] {
                2.0 * g.period[k] as f32
            } else {
                0.0
            }
        });
        let half: [f32; 3] = std::array::from_fn(|k| {
            if g.periodic[k] {
                0.5 * l2[k]
            } else {
                f32::INFINITY
            }
        });
        let s: [f32; 3] = std::array::from_fn(|k| bi.lo[k] + bi.hi[k]);
        let w: [f32; 3] = std::array::from_fn(|k| bi.hi[k] - bi.lo[k]);
        // SAFETY: SSE2 is part of the x86-64 baseline; these only set registers.
        unsafe {
            Self {
                s: _mm_setr_ps(s[0], s[1], s[2], 0.0),
                w: _mm_setr_ps(w[0], w[1], w[2], 0.0),
                l2: _mm_setr_ps(l2[0], l2[1], l2[2], 0.0),
                half: _mm_setr_ps(half[0], half[1], half[2], 0.0),
                nhalf: _mm_setr_ps(-half[0], -half[1], -half[2], 0.0),
            }
        }
    }

    /// 1 where `bj` overlaps the probe's box in its periodic image nearest to it, else 0
    /// (`overlap`); that image and `j` written to `out` whatever the outcome.
    #[inline(always)]
    pub(super) fn test(&self, bj: &Box32, j: u32, out: &mut Candidate) -> usize {
        use std::arch::x86_64::*;
        let p = bj as *const Box32 as *const f32;
        // SAFETY: SSE2 is part of the x86-64 baseline. Box32 is repr(C), six f32: the
        // reads are its bytes 0..16 (lo, hi[0]) and 8..24 (lo[2], hi), and Candidate is
        // repr(C), four 4-byte fields: the write is its 16 bytes.
        unsafe {
            let lo = _mm_loadu_ps(p);
            let hi = _mm_loadu_ps(p.add(2));
            let hi = _mm_shuffle_ps::<0b00_11_10_01>(hi, hi);
            let one = _mm_set1_ps(1.0);
            // twice the distance of the centres, and the image by two comparisons
            let d = _mm_sub_ps(_mm_add_ps(lo, hi), self.s);
            let m = _mm_sub_ps(
                _mm_and_ps(_mm_cmpgt_ps(d, self.half), one),
                _mm_and_ps(_mm_cmplt_ps(d, self.nhalf), one),
            );
            let d = _mm_sub_ps(d, _mm_mul_ps(m, self.l2));
            let abs = _mm_andnot_ps(_mm_set1_ps(-0.0), d);
            let hit = _mm_cmple_ps(abs, _mm_add_ps(self.w, _mm_sub_ps(hi, lo)));
            _mm_storeu_ps(out as *mut Candidate as *mut f32, m);
            out.j = j;
            // 1 where lanes 0 to 2 are all set, without a branch or a flag: (mask | 8) + 1
            // is 16 then, under 16 otherwise
            (((_mm_movemask_ps(hit) | 8) + 1) >> 4) as usize
        }
    }
}

/// The terms of `overlap` for one box (elsewhere than x86-64: `overlap` itself).
#[cfg(not(target_arch = "x86_64"))]
#[derive(Clone, Copy)]
pub(super) struct BoxTest {
    pub(super) g: StepGeom,
    pub(super) bi: Box32,
}

#[cfg(not(target_arch = "x86_64"))]
impl BoxTest {
    #[inline(always)]
    pub(super) fn new(g: &StepGeom, bi: &Box32) -> Self {
        Self { g: *g, bi: *bi }
    }

    /// 1 where `bj` overlaps the probe's box in its periodic image nearest to it, else 0
    /// (`overlap`); that image and `j` written to `out` whatever the outcome.
    #[inline(always)]
    pub(super) fn test(&self, bj: &Box32, j: u32, out: &mut Candidate) -> usize {
        let (hit, image) = overlap(&self.g, &self.bi, bj);
        *out = Candidate { image, j };
        hit as usize
    }
}

/// The bounding box of `seg` over s in [0, span], grown by `r` (m).
pub fn path_box(seg: &Segment, span: f64, r: f64) -> (Vec3, Vec3) {
    let a = seg.r0;
    let b = seg.position(span);
    let mut lo = a.inf(&b);
    let mut hi = a.sup(&b);
    for k in 0..3 {
        if seg.r2[k] != 0.0 {
            let s = -seg.r1[k] / (2.0 * seg.r2[k]);
            if s > 0.0 && s < span {
                let x = seg.position(s)[k];
                lo[k] = lo[k].min(x);
                hi[k] = hi[k].max(x);
            }
        }
    }
    (lo - Vec3::repeat(r), hi + Vec3::repeat(r))
}
