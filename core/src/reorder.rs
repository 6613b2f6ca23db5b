//! Reordering arrays in place by a permutation within bounded memory: the store's fields
//! when particles are sorted by cell, and any array of an engine alike.
//!
//! A permutation `order` (`v[k] <- v[order[k]]`) is applied in one streaming pass per
//! array: values about to be overwritten are kept in a ring of `window` places, and the
//! reads the ring does not serve (those from further back, or across the ranges a
//! parallel pass splits the array into) are gathered beforehand ([`RingReads`]). The
//! [`MoveHistogram`] of a permutation (how far each place moves, in powers of two) sizes
//! the window that costs least memory ([`window_for`], [`local_window`]);
//! [`PermuteScratch`] applies a permutation by its cycles, for arrays of any length.

/// The bounds of range `c` of `chunks` over `n` places (as [`permute_ring`] splits them):
/// `c n / chunks .. (c + 1) n / chunks`.
fn chunk_range(n: usize, chunks: usize, c: usize) -> std::ops::Range<usize> {
    c * n / chunks..(c + 1) * n / chunks
}

/// Whether the pass of [`permute_ring`] over places `a..b` serves place `k`'s read of
/// `j`, `a <= j < b` and `k - j <= window`: from the store if `j >= k` (not yet
/// overwritten), else from its ring; the others are gathered before the pass.
#[inline(always)]
fn serves(a: usize, b: usize, k: usize, j: usize, window: usize) -> bool {
    j.wrapping_sub(a) < b - a && j + window >= k
}

/// How many places ahead [`permute_ring`] asks for the value it will read there: the
/// reads of a reordering by cell are scattered over a window of several layers of cells,
/// each a miss of the caches, and one at a time they leave the memory idle.
const PREFETCH_AHEAD: usize = 64;

/// Asks for the cache line at `p` (any address: nothing is read, and a bad one is ignored).
#[inline(always)]
pub fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch reads nothing and cannot fault, whatever the address
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p.cast());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

/// The reads of the permutation `order` that [`permute_ring`] with `window` and `chunks`
/// gathers before its pass (in parallel): with one range, the places that read further
/// back than `window` ([`far_count`] of its histogram); with more, also the reads across
/// the ranges' ends.
pub fn side_count(order: &[u32], window: usize, chunks: usize) -> usize {
    use rayon::prelude::*;
    let n = order.len();
    let chunks = chunks.clamp(1, n.max(1));
    (0..chunks)
        .into_par_iter()
        .map(|c| {
            let r = chunk_range(n, chunks, c);
            let (a, b) = (r.start, r.end);
            order[r]
                .iter()
                .enumerate()
                .filter(|&(i, &j)| !serves(a, b, a + i, j as usize, window.max(1)))
                .count()
        })
        .sum()
}

/// The window (a power of two less one, at least 63) for [`permute_ring`] of `order` on
/// fields of `elem` bytes in `chunks` ranges that costs least: a ring per range of
/// `window + 1` elements of `elem` bytes, plus twice the gathered reads, `4 + elem`
/// bytes a place that reads further back than the window ([`permute_ring_bytes`]; a
/// gathered read is a random load, a ring read a near one). From a histogram of the
/// backward moves `k - order[k]` by powers of two. A store re-sorted by cell a few steps
/// after its last sort has most moves within a few layers of cells and a few across the
/// whole store (through a periodic face): a fixed window of N/32 left 17 % of the places
/// of 1e6 particles (38 % of 1e5) to the gathered reads; this one leaves about 2 % (8 %).
pub fn local_window(order: &[u32], elem: usize, chunks: usize) -> usize {
    window_for(&move_histogram(order), order.len(), elem, chunks)
}

/// Backward moves of a permutation by bit length: `h[b]` counts the places k whose move
/// back, `k - order[k]` (0 if forward), has `b` bits.
pub type MoveHistogram = [usize; u32::BITS as usize + 1];

/// The histogram of no moves.
pub const NO_MOVES: MoveHistogram = [0; u32::BITS as usize + 1];

/// Adds the move of place `k` reading `j` to `h`.
#[inline(always)]
pub fn count_move(h: &mut MoveHistogram, k: usize, j: usize) {
    let back = k.saturating_sub(j);
    h[(usize::BITS - back.leading_zeros()) as usize] += 1;
}

/// The [`MoveHistogram`] of `order` (in parallel).
pub fn move_histogram(order: &[u32]) -> MoveHistogram {
    use rayon::prelude::*;
    order
        .par_chunks(1 << 16)
        .enumerate()
        .map(|(c, chunk)| {
            let mut h = NO_MOVES;
            for (i, &j) in chunk.iter().enumerate() {
                count_move(&mut h, (c << 16) + i, j as usize);
            }
            h
        })
        .reduce(|| NO_MOVES, add_moves)
}

/// The sum of two histograms.
pub fn add_moves(mut a: MoveHistogram, b: MoveHistogram) -> MoveHistogram {
    a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
    a
}

/// The places of a permutation of `n` with histogram `h` that read further back than
/// `window` (a power of two less one): the reads [`permute_ring`] gathers with one range.
pub fn far_count(h: &MoveHistogram, window: usize) -> usize {
    let b = (usize::BITS - window.leading_zeros()) as usize;
    h[(b + 1).min(h.len())..].iter().sum()
}

/// [`local_window`] from the permutation's histogram `h` and length `n`, for `chunks`
/// ranges (a ring each) of [`permute_ring`]: the reads across the ranges' ends, not in
/// `h`, are left out of the cost.
pub fn window_for(h: &MoveHistogram, n: usize, elem: usize, chunks: usize) -> usize {
    // a window of 2^b - 1 leaves the moves of bit length above b
    let cost =
        |b: usize| permute_ring_bytes((1 << b) - 1, 2 * far_count(h, (1 << b) - 1), elem, chunks);
    let top = (usize::BITS - n.leading_zeros()) as usize;
    let b = (6..=top.clamp(6, h.len() - 2))
        .min_by_key(|&b| cost(b))
        .unwrap_or(6);
    (1 << b) - 1
}

/// The working memory of [`permute_ring`] (bytes) with `window`, `chunks` and `side`
/// reads gathered ([`side_count`]) on elements of `elem` bytes: a ring per range of
/// `window + 1` rounded up to a power of two elements, and a gathered read's place (4
/// bytes, [`RingReads`]) and value.
pub fn permute_ring_bytes(window: usize, side: usize, elem: usize, chunks: usize) -> usize {
    chunks.max(1) * (window.max(1) + 1).next_power_of_two() * elem + side * (4 + elem)
}

/// The reads of a permutation that the passes of [`permute_ring`] cannot serve (further
/// back than the window, or outside their range: [`side_count`]), as their places in the
/// array, in k order, per range: found once for all the arrays reordered with the same
/// permutation, window and ranges (4 bytes a read).
#[derive(Clone, Debug)]
pub struct RingReads {
    window: usize,
    reads: Vec<Vec<u32>>,
}

impl RingReads {
    /// The reads of `order` not served with `window` and `chunks` ranges (in parallel).
    pub fn new(order: &[u32], window: usize, chunks: usize) -> Self {
        use rayon::prelude::*;
        let n = order.len();
        let window = window.max(1);
        let chunks = chunks.clamp(1, n.max(1));
        // a block of places at a time, without a branch on each
        let find = |c: usize| -> Vec<u32> {
            const BLOCK: usize = 1024;
            let r = chunk_range(n, chunks, c);
            let (a, b) = (r.start, r.end);
            let mut found = Vec::new();
            let mut block_reads = [0u32; BLOCK];
            for (q, block) in order[r].chunks(BLOCK).enumerate() {
                let k0 = a + q * BLOCK;
                let mut m = 0;
                for (i, &j) in block.iter().enumerate() {
                    block_reads[m] = j;
                    m += usize::from(!serves(a, b, k0 + i, j as usize, window));
                }
                found.extend_from_slice(&block_reads[..m]);
            }
            found
        };
        let reads = if chunks == 1 {
            vec![find(0)]
        } else {
            (0..chunks).into_par_iter().map(find).collect()
        };
        RingReads { window, reads }
    }

    /// The number of reads not served, [`side_count`].
    pub fn len(&self) -> usize {
        self.reads.iter().map(Vec::len).sum()
    }

    /// Whether every read is served.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The number of ranges.
    pub fn chunks(&self) -> usize {
        self.reads.len()
    }

    /// The memory they hold (bytes).
    pub fn bytes(&self) -> usize {
        self.len() * size_of::<u32>()
    }
}

/// `v[k] <- v[order[k]]` in one pass over each of `chunks` ranges of places, the ranges in
/// parallel (the result does not depend on `chunks`): within a range, a value overwritten
/// at place j is kept in a ring of `window` + 1 (rounded up to a power of two) for a later
/// k <= j + window that reads it; the reads that the range's pass cannot serve (further
/// back than the window, or outside the range: [`side_count`]) are gathered, in k order,
/// before any range writes. An empty `v` is left alone. For several arrays, see
/// [`permute_ring_with`].
pub fn permute_ring<T: Copy + Send + Sync>(
    v: &mut [T],
    order: &[u32],
    window: usize,
    chunks: usize,
) {
    if !v.is_empty() {
        permute_ring_with(v, order, &RingReads::new(order, window, chunks));
    }
}

/// [`permute_ring`] with the reads not served found beforehand ([`RingReads::new`] of
/// `order`, whose window and ranges it uses).
pub fn permute_ring_with<T: Copy + Send + Sync>(v: &mut [T], order: &[u32], reads: &RingReads) {
    use rayon::prelude::*;
    let n = v.len();
    if n == 0 {
        return;
    }
    assert_eq!(order.len(), n);
    let window = reads.window;
    let chunks = reads.chunks();
    let size = (window + 1).next_power_of_two();
    let mask = size - 1;
    // 1. every range's reads that its pass cannot serve, before any write (a loop of
    // independent loads, each a miss of the caches, that the processor overlaps)
    let gather = |c: usize| -> Vec<T> { reads.reads[c].iter().map(|&j| v[j as usize]).collect() };
    let sides: Vec<Vec<T>> = if chunks == 1 {
        vec![gather(0)]
    } else {
        (0..chunks).into_par_iter().map(gather).collect()
    };
    // 2. the passes, each writing its own range: the old value at place k goes to the
    // ring as its new one is written, for a later place within the window that reads it
    let pass = |a: usize, s: &mut [T], side: &[T]| {
        let b = a + s.len();
        let mut ring: Vec<T> = vec![s[0]; size];
        let mut next = 0;
        for k in a..b {
            let j = order[k] as usize;
            // the read some places ahead, from memory into the cache in the meantime
            if let Some(&ahead) = order.get(k + PREFETCH_AHEAD) {
                prefetch(s.as_ptr().wrapping_add((ahead as usize).wrapping_sub(a)));
            }
            let val = if !serves(a, b, k, j, window) {
                next += 1;
                side[next - 1]
            } else if j >= k {
                s[j - a]
            } else {
                ring[j & mask]
            };
            ring[k & mask] = s[k - a];
            s[k - a] = val;
        }
        debug_assert_eq!(next, side.len());
    };
    if chunks == 1 {
        pass(0, v, &sides[0]);
        return;
    }
    let mut parts: Vec<(usize, &mut [T])> = Vec::with_capacity(chunks);
    let mut rest = v;
    for c in 0..chunks {
        let r = chunk_range(n, chunks, c);
        let (head, tail) = rest.split_at_mut(r.len());
        parts.push((r.start, head));
        rest = tail;
    }
    parts
        .into_par_iter()
        .zip(sides.par_iter())
        .for_each(|((a, s), side)| pass(a, s, side));
}

/// [`permute_ring_with`], skipped where every element is the same (the species of a
/// store of one species: a scan of 2 bytes a particle instead of a pass).
pub(crate) fn permute_uniform<T: Copy + PartialEq + Send + Sync>(
    v: &mut [T],
    order: &[u32],
    reads: &RingReads,
) {
    if v.first().is_some_and(|&a| v.iter().any(|&b| b != a)) {
        permute_ring_with(v, order, reads);
    }
}

/// A permutation in cycle form, to apply to several arrays in place (reusable memory:
/// 4 bytes per element plus one per cycle).
#[derive(Clone, Debug, Default)]
pub struct PermuteScratch {
    /// The cycles, each as its start followed by the chain of `order` up to the start.
    order: Vec<u32>,
    starts: Vec<u32>,
}

impl PermuteScratch {
    /// Takes the permutation `order` (`v[k] <- v[order[k]]`).
    pub fn prepare(&mut self, order: &[u32]) {
        self.order.clear();
        self.order.extend_from_slice(order);
        self.starts.clear();
        // mark visited by setting the top bit of a copy
        let n = order.len();
        let mut seen = vec![false; n];
        for s in 0..n {
            if !seen[s] && order[s] as usize != s {
                self.starts.push(s as u32);
                let mut j = s;
                while !seen[j] {
                    seen[j] = true;
                    j = order[j] as usize;
                }
            }
        }
    }

    /// Applies the prepared permutation to `v` in place; an empty `v` (a field that is not
    /// tracked) is left alone.
    pub fn apply<T: Copy>(&self, v: &mut [T]) {
        if v.is_empty() {
            return;
        }
        assert_eq!(v.len(), self.order.len());
        for &s in &self.starts {
            let s = s as usize;
            let tmp = v[s];
            let mut j = s;
            loop {
                let k = self.order[j] as usize;
                if k == s {
                    v[j] = tmp;
                    break;
                }
                v[j] = v[k];
                j = k;
            }
        }
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        (self.order.capacity() + self.starts.capacity()) * 4
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_ring_matches_a_gather_at_every_window_and_range_count() {
        // windows shorter and longer than the moves (of either direction, up to 700
        // places, and a few across the whole array), ranges of any length
        use crate::rng::{Purpose, stream};
        use rand::RngExt;
        let n = 3001;
        let mut rng = stream(5, 0, Purpose::Fill, 0);
        let keys: Vec<f64> = (0..n)
            .map(|i| {
                if rng.random::<f64>() < 0.01 {
                    rng.random_range(0.0..n as f64)
                } else {
                    i as f64 + rng.random_range(-700.0..700.0)
                }
            })
            .collect();
        let mut order: Vec<u32> = (0..n as u32).collect();
        order.sort_by(|&a, &b| keys[a as usize].total_cmp(&keys[b as usize]));
        let v: Vec<[f64; 3]> = (0..n).map(|i| [i as f64, -(i as f64), 0.5]).collect();
        let want: Vec<[f64; 3]> = order.iter().map(|&j| v[j as usize]).collect();
        for window in [4, 63, 255, 300, 1023, 4095] {
            for chunks in [1, 2, 3, 7] {
                let mut got = v.clone();
                permute_ring(&mut got, &order, window, chunks);
                assert!(got == want, "window {window}, {chunks} ranges");
            }
        }
    }

    #[test]
    fn the_gathered_reads_are_those_no_pass_serves() {
        // brute force: a read is served if it is forward within its range, or back by at
        // most the window within its range
        use rand::{RngExt, SeedableRng};
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(5);
        let n = 3000;
        let keys: Vec<f64> = (0..n)
            .map(|k| {
                if rng.random::<f64>() < 0.05 {
                    rng.random::<f64>() * n as f64
                } else {
                    k as f64 + 60.0 * (rng.random::<f64>() - 0.5)
                }
            })
            .collect();
        let mut order: Vec<u32> = (0..n as u32).collect();
        order.sort_by(|&a, &b| keys[a as usize].total_cmp(&keys[b as usize]));
        for window in [1, 15, 63] {
            // one range: exactly the places reading further back than the window
            let far = far_count(&move_histogram(&order), window);
            assert_eq!(side_count(&order, window, 1), far);
            assert!(far > 0);
            for chunks in [1usize, 2, 3, 16] {
                let mut want = 0;
                for c in 0..chunks {
                    let (a, b) = (c * n / chunks, (c + 1) * n / chunks);
                    for (k, &j) in order.iter().enumerate().take(b).skip(a) {
                        let j = j as usize;
                        let ok = (j >= k && j < b) || (j < k && j >= a && k - j <= window);
                        want += usize::from(!ok);
                    }
                }
                assert_eq!(side_count(&order, window, chunks), want);
                let reads = RingReads::new(&order, window, chunks);
                assert_eq!((reads.len(), reads.bytes()), (want, 4 * want));
                // reads across the ends are gathered too
                assert!(chunks == 1 || want > far, "{chunks} ranges");
                let mut v: Vec<u64> = (0..n as u64).map(|x| x * 3 + 1).collect();
                permute_ring(&mut v, &order, window, chunks);
                let gathered: Vec<u64> = order.iter().map(|&j| j as u64 * 3 + 1).collect();
                assert_eq!(v, gathered, "window {window}, {chunks} ranges");
                // and with the reads found once, for another array
                let mut w: Vec<u16> = (0..n as u16).collect();
                permute_ring_with(&mut w, &order, &reads);
                assert!(w.iter().zip(&order).all(|(&x, &j)| x as u32 == j));
            }
        }
    }
}
