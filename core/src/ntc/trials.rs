//! The collision trials of one NTC cell, and their plug points (in the manner of SPARTA's
//! `Collide`: the loop is here, the parts that vary are given to it).
//!
//! For a cell of N particles with A attempts in the step (counted by the engine), in this
//! order:
//!
//! 1. **pair selection** ([`PairSelection`]): A pairs of distinct particles of the cell,
//!    drawn from the cell's trial stream (default [`UniformPairs`], Bird's uniform choice);
//! 2. the attempts are taken in batches of pairs that share no particle (a batch ends
//!    before the first attempt that shares one with an earlier attempt of the batch, or
//!    after [`Trials::batch`] attempts), so that no collision of a batch changes the
//!    velocities of another attempt of it: each attempt is tested with the velocities its
//!    pair has after every earlier collision of the cell, as in Bird's one-by-one loop;
//!    then for each batch:
//! 3. **cross-section** ([`CrossSection`]): sigma g of every pair, from its relative speed
//!    |v_j - v_i|;
//! 4. **acceptance** ([`Acceptance`]): which attempts collide, from sigma g and the cell's
//!    running (sigma g)_max, drawing from the trial stream (default [`Majorant`], NTC's
//!    sigma g / (sigma g)_max);
//! 5. **sampler** ([`NormalSampler`]): the collision normal of every accepted pair, drawn
//!    from the cell's normal stream;
//! 6. **collision model** ([`CollisionModel`]): the post-collision velocities (and spins)
//!    of the accepted pairs that approach along their normal (n.(v_j - v_i) < 0).
//!
//! The trial stream `(seed, step, Collisions, cell)` and the normal stream `(seed, step,
//! Normals, cell)` are drawn in attempt order, whatever the batches: the result does not
//! depend on [`Trials::batch`] (a test runs it at 1 and at the default).

use super::Disjoint;
use crate::Vec3;
use crate::events::{EventLog, Kick, PairEvent};
use crate::ids::Ids;
use crate::plugin::{CollisionModel, CrossSection, Impact, NormalSampler, PairGeometry, PairSpeed};
use crate::reorder::prefetch;
use crate::rng::Stream;
use crate::species::{Species, SpeciesTable};
use rand::RngExt;
use std::fmt;

/// Picks the pairs of a cell's collision attempts.
pub trait PairSelection: Send + Sync + fmt::Debug {
    /// Fills `out` with pairs `[a, b]` of distinct local indices (a != b, both < `n`) of a
    /// cell of `n >= 2` particles, drawing from `rng`.
    fn pick(&self, n: usize, rng: &mut Stream, out: &mut [[u32; 2]]);
}

/// Bird's uniform pair choice: a uniform on 0..n, b uniform on the n - 1 others.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct UniformPairs;

impl PairSelection for UniformPairs {
    fn pick(&self, n: usize, rng: &mut Stream, out: &mut [[u32; 2]]) {
        for pair in out {
            let a = rng.random_range(0..n);
            let mut b = rng.random_range(0..n - 1);
            if b >= a {
                b += 1;
            }
            *pair = [a as u32, b as u32];
        }
    }
}

/// Decides which attempts of a batch collide.
pub trait Acceptance: Send + Sync + fmt::Debug {
    /// Tests the attempts in order, given sigma g (m^3/s) of each: sets `accepted[k]`,
    /// and may raise the cell's running maximum `sg_max` (m^3/s), which persists across
    /// steps. Draws from `rng`.
    fn test(&self, sigma_g: &[f64], sg_max: &mut f64, rng: &mut Stream, accepted: &mut [bool]);
}

/// NTC's acceptance: (sigma g)_max is first raised to sigma g if that is larger, then the
/// attempt is accepted with probability sigma g / (sigma g)_max (one U(0, 1) each).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Majorant;

impl Acceptance for Majorant {
    fn test(&self, sigma_g: &[f64], sg_max: &mut f64, rng: &mut Stream, accepted: &mut [bool]) {
        for (&sg, ok) in sigma_g.iter().zip(accepted) {
            if sg > *sg_max {
                *sg_max = sg;
            }
            *ok = rng.random::<f64>() * *sg_max < sg;
        }
    }
}

/// The default of [`Trials::batch`].
pub const BATCH: usize = 64;

/// Cells ahead whose particles are prefetched (see [`Trials::prefetch`]).
pub(crate) const PREFETCH: usize = 4;

/// The plug points of the trials and what they read, shared by every cell of a step (the
/// pair selection and the acceptance by type: called for every cell, they are inlined).
pub(crate) struct Trials<'a, S: PairSelection, A: Acceptance> {
    pub selection: &'a S,
    pub cross_section: &'a dyn CrossSection,
    pub acceptance: &'a A,
    pub sampler: &'a dyn NormalSampler,
    pub model: &'a dyn CollisionModel,
    /// Attempts a batch at most (>= 1).
    pub batch: usize,
    pub species: &'a SpeciesTable,
    /// The species of every particle, where there is one only, and its pairs' contact
    /// distance (m) and reduced mass (kg).
    pub only: Option<(&'a Species, f64, f64)>,
    /// Whether positions are read (a sampler that uses the separation, or kept events).
    pub need_pos: bool,
    /// Whether spins are tracked.
    pub spin: bool,
    /// Periods of the domain, for minimum images.
    pub periods: [Option<f64>; 3],
    /// Weight F of a computational particle.
    pub weight: f64,
    /// Time of the kept events (s): the step end.
    pub t_end: f64,
    /// Whether the store is being reordered beside the trials: kept events then carry
    /// places in the sorted order, filled in afterwards.
    pub beside: bool,
}

/// The store's columns the trials read and write.
pub(crate) struct Columns<'a> {
    pub vel: &'a Disjoint<Vec3>,
    pub omega: &'a Disjoint<Vec3>,
    pub pos: &'a [Vec3],
    pub spec: &'a [u16],
    pub ids: &'a Ids,
}

/// Working buffers of the trials, reused from cell to cell.
#[derive(Default)]
pub(crate) struct Scratch {
    pairs: Vec<[u32; 2]>,
    /// The batch in which each local index of a cell was last seen (batches are numbered
    /// on from cell to cell, so nothing is cleared between cells).
    seen: Vec<u32>,
    round: u32,
    speeds: Vec<PairSpeed>,
    /// v_j - v_i of each attempt of the batch (m/s).
    relative: Vec<Vec3>,
    sigma_g: Vec<f64>,
    accepted: Vec<bool>,
    /// Accepted attempts: (a, b, |g|); their g and dr in `geometry`, same index.
    chosen: Vec<(u32, u32, f64)>,
    geometry: Vec<PairGeometry>,
    normals: Vec<Vec3>,
    /// Accepted attempts that approach along their normal: index into `chosen`.
    colliding: Vec<usize>,
    impacts: Vec<Impact>,
}

/// The first `n` elements of `v`, which grows (never shrinks) to hold them: the trials'
/// buffers keep their length from cell to cell, and each user writes what it reads.
#[inline]
fn room<T: Clone + Default>(v: &mut Vec<T>, n: usize) -> &mut [T] {
    if v.len() < n {
        v.resize(n, T::default());
    }
    &mut v[..n]
}

/// The minimum image of a separation `d` (m) in a domain of `periods`.
#[inline]
pub(crate) fn min_image(periods: &[Option<f64>; 3], mut d: Vec3) -> Vec3 {
    for (k, p) in periods.iter().enumerate() {
        if let Some(l) = p {
            if d[k] > 0.5 * l {
                d[k] -= l;
            } else if d[k] < -0.5 * l {
                d[k] += l;
            }
        }
    }
    d
}

impl<S: PairSelection, A: Acceptance> Trials<'_, S, A> {
    /// Asks the cache for the velocities (and what else the trials read) of the particles
    /// `ahead`, a cell a few cells on: those that came from other cells since the store was
    /// last reordered lie elsewhere in memory, and their loads would otherwise stall the
    /// trials one by one.
    #[inline]
    pub fn prefetch(&self, col: &Columns<'_>, ahead: &[u32]) {
        for &i in ahead {
            // SAFETY: a prefetch reads nothing; the pointers are in bounds.
            unsafe {
                prefetch(col.vel.ptr.add(i as usize));
                if self.need_pos {
                    prefetch(col.pos.as_ptr().add(i as usize));
                }
                if self.only.is_none() {
                    prefetch(col.spec.as_ptr().add(i as usize));
                }
            }
        }
    }

    #[inline]
    fn species_of(&self, col: &Columns<'_>, i: usize) -> &Species {
        match self.only {
            Some((s, _, _)) => s,
            None => self.species.get(col.spec[i]),
        }
    }

    /// The contact distance (m) and reduced mass (kg) of particles i and j.
    #[inline]
    fn pair_constants(&self, col: &Columns<'_>, i: usize, j: usize) -> (f64, f64) {
        match self.only {
            Some((_, contact, mu)) => (contact, mu),
            None => {
                let (si, sj) = (self.species_of(col, i), self.species_of(col, j));
                (
                    si.radius + sj.radius,
                    si.mass * sj.mass / (si.mass + sj.mass),
                )
            }
        }
    }

    /// Runs `attempts` trials in the cell whose particles are `list` (store indices; the
    /// cell begins at `first` in the sorted order), with running maximum `sg_max` (m^3/s),
    /// the trial stream `rng` (already used for the attempt count) and the normal stream
    /// that `normals` opens (at the first accepted attempt); records the collisions in
    /// `log`.
    ///
    /// # Safety
    /// No other task may touch the particles of `list` meanwhile.
    pub unsafe fn cell(
        &self,
        col: &Columns<'_>,
        (list, first, attempts): (&[u32], usize, usize),
        sg_max: &mut f64,
        (rng, normals): (&mut Stream, &mut dyn FnMut() -> Stream),
        s: &mut Scratch,
        log: &mut EventLog,
    ) {
        let nc = list.len();
        let pairs = room(&mut s.pairs, attempts);
        self.selection.pick(nc, rng, pairs);
        if s.seen.len() < nc {
            s.seen.resize(nc, 0);
        }
        // the normal stream, opened at the cell's first accepted attempt
        let mut normal_stream: Option<Stream> = None;
        // SAFETY (every access below): the particles of `list` are this task's alone.
        let v = |i: usize| unsafe { *col.vel.get(i) };
        let mut k = 0;
        while k < attempts {
            // the batch: attempts k..end, no particle in two of them
            if s.round == u32::MAX {
                s.seen.iter_mut().for_each(|x| *x = 0);
                s.round = 0;
            }
            s.round += 1;
            let round = s.round;
            // the batch, attempts k..end, no particle in two of them, with the pairs'
            // relative velocities and speeds
            s.speeds.clear();
            s.relative.clear();
            let mut end = k;
            while end < attempts && end - k < self.batch {
                let [a, b] = s.pairs[end];
                if s.seen[a as usize] == round || s.seen[b as usize] == round {
                    break;
                }
                s.seen[a as usize] = round;
                s.seen[b as usize] = round;
                let (i, j) = (list[a as usize] as usize, list[b as usize] as usize);
                let (contact, reduced_mass) = self.pair_constants(col, i, j);
                let g = v(j) - v(i);
                s.speeds.push(PairSpeed {
                    contact,
                    reduced_mass,
                    speed: g.norm(),
                });
                s.relative.push(g);
                end += 1;
            }
            let m = end - k;
            let sigma_g = room(&mut s.sigma_g, m);
            self.cross_section.sigma_g(&s.speeds, sigma_g);
            let accepted = room(&mut s.accepted, m);
            self.acceptance.test(sigma_g, sg_max, rng, accepted);
            s.chosen.clear();
            s.geometry.clear();
            for q in 0..m {
                if !s.accepted[q] {
                    continue;
                }
                let [a, b] = s.pairs[k + q];
                let g = s.relative[q];
                let dr = if self.need_pos {
                    let (i, j) = (list[a as usize] as usize, list[b as usize] as usize);
                    min_image(&self.periods, col.pos[j] - col.pos[i])
                } else {
                    Vec3::zeros()
                };
                s.chosen.push((a, b, s.speeds[q].speed));
                s.geometry.push(PairGeometry { dr, g });
            }
            k = end;
            if s.chosen.is_empty() {
                continue;
            }
            let normals_out = room(&mut s.normals, s.chosen.len());
            let normals = normal_stream.get_or_insert_with(&mut *normals);
            self.sampler.sample(&s.geometry, normals, normals_out);
            s.colliding.clear();
            s.impacts.clear();
            for (q, (&(a, b, _), &n)) in s.chosen.iter().zip(&s.normals).enumerate() {
                let g = s.geometry[q].g;
                if n.dot(&g) >= 0.0 {
                    continue; // not approaching along n
                }
                let (i, j) = (list[a as usize] as usize, list[b as usize] as usize);
                let (wi, wj) = if self.spin {
                    unsafe { (*col.omega.get(i), *col.omega.get(j)) }
                } else {
                    (Vec3::zeros(), Vec3::zeros())
                };
                let pair = (self.species_of(col, i), self.species_of(col, j));
                s.impacts
                    .push(Impact::pair(n, (v(i), wi), (v(j), wj), pair, false));
                s.colliding.push(q);
            }
            self.model.collide(&mut s.impacts);
            for (im, &q) in s.impacts.iter().zip(&s.colliding) {
                let (a, b, gm) = s.chosen[q];
                let PairGeometry { dr, g } = s.geometry[q];
                let (i, j) = (list[a as usize] as usize, list[b as usize] as usize);
                if log.keep_kicks {
                    // (before the writes: the states the collision changes)
                    for (k, (v1, w1)) in [(i, (im.v1, im.w1)), (j, (im.v2, im.w2))] {
                        let (v0, w0) = unsafe {
                            let w0 = if self.spin { *col.omega.get(k) } else { w1 };
                            (*col.vel.get(k), w0)
                        };
                        let sp = self.species_of(col, k);
                        // beside a reordering, the particle's place in the reordered
                        // store (its id is put in afterwards)
                        let id = if self.beside {
                            let ab = if k == i { a } else { b };
                            (first + ab as usize) as u64
                        } else {
                            col.ids.get(k)
                        };
                        let inertia = sp.inertia / sp.mass;
                        log.kicks.push(Kick::new(id, (v0, w0), (v1, w1), inertia));
                    }
                }
                unsafe {
                    *col.vel.get(i) = im.v1;
                    *col.vel.get(j) = im.v2;
                    if self.spin {
                        *col.omega.get(i) = im.w1;
                        *col.omega.get(j) = im.w2;
                    }
                }
                let dissipated = self.weight * im.dissipated;
                let beside = self.beside;
                log.pair_with(dissipated, || PairEvent {
                    time: self.t_end,
                    i: if beside { first + a as usize } else { i },
                    j: if beside { first + b as usize } else { j },
                    id_i: if beside { 0 } else { col.ids.get(i) },
                    id_j: if beside { 0 } else { col.ids.get(j) },
                    position: if beside {
                        Vec3::zeros()
                    } else {
                        col.pos[i] + 0.5 * dr
                    },
                    cos_angle: -s.normals[q].dot(&g) / gm,
                    relative_speed: gm,
                    dissipated,
                });
            }
        }
    }
}
