//! The particle store: structure of arrays, one `Vec` per field.
//!
//! | field     | type    | unit  | present                                   |
//! |-----------|---------|-------|-------------------------------------------|
//! | `pos`     | Vec3    | m     | always                                    |
//! | `vel`     | Vec3    | m/s   | always                                    |
//! | `omega`   | Vec3    | rad/s | only if the scene tracks rotation         |
//! | `temp`    | f64     | K     | only if the scene tracks particle heating |
//! | `species` | u16     | -     | always (radius, mass: [`SpeciesTable`])   |
//! | `id`      | [`Ids`] | -     | always, unique over the run (4 or 8 bytes)|
//!
//! The weight F (real particles per computational particle) is one number for the whole
//! store, [`Particles::weight`]: the probe factor of `dem_probe`, the `factor` of
//! `dsmc_ntc`, 1 for full-scale DEM.
//!
//! A field that the scene does not need has length 0, so a collisionless run in vacuum
//! costs 54 bytes per particle (58 once an id exceeds `u32::MAX`, [`Ids`]). Parallel stages split the store into [`BatchMut`] views of
//! at most [`crate::math::CHUNK`] particles.

pub use crate::ids::Ids;
use crate::ids::on_ids;
use crate::math::{NeumaierSum, NeumaierSum3, Vec3};
use crate::reorder::{
    PermuteScratch, RingReads, permute_ring_bytes, permute_ring_with, permute_uniform,
};
use crate::species::SpeciesTable;

/// The state of one particle, for pushing and for small per-event work.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleState {
    /// Position (m).
    pub pos: Vec3,
    /// Velocity (m/s).
    pub vel: Vec3,
    /// Angular velocity (rad/s); ignored if the store does not track rotation.
    pub omega: Vec3,
    /// Temperature (K); ignored if the store does not track temperature.
    pub temp: f64,
    /// Species index.
    pub species: u16,
}

/// Removes the entries at the increasing indices `gone` (no repeats) of `v`, keeping the
/// order of the others (an empty `v` stays empty): for arrays kept beside the store.
pub fn remove_sorted<T: Copy>(v: &mut Vec<T>, gone: &[u32]) {
    if v.is_empty() || gone.is_empty() {
        return;
    }
    let mut w = gone[0] as usize;
    for (k, &g) in gone.iter().enumerate() {
        let end = gone.get(k + 1).map_or(v.len(), |&x| x as usize);
        for r in g as usize + 1..end {
            v[w] = v[r];
            w += 1;
        }
    }
    v.truncate(w);
}

/// Structure-of-arrays particle storage. See the module docs for the fields.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    /// Positions (m).
    pub pos: Vec<Vec3>,
    /// Velocities (m/s).
    pub vel: Vec<Vec3>,
    /// Angular velocities (rad/s); empty unless rotation is tracked.
    pub omega: Vec<Vec3>,
    /// Temperatures (K); empty unless heating is tracked.
    pub temp: Vec<f64>,
    /// Species indices.
    pub species: Vec<u16>,
    /// Unique ids, in order of creation.
    pub id: Ids,
    /// Real particles per computational particle, F >= 1.
    pub weight: f64,
    track_rotation: bool,
    track_temperature: bool,
    next_id: u64,
}

/// A set of the store's fields (for work that touches only some of them:
/// [`Particles::permute_local_beside`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Fields {
    /// Positions.
    pub pos: bool,
    /// Velocities.
    pub vel: bool,
    /// Angular velocities.
    pub omega: bool,
    /// Temperatures.
    pub temp: bool,
    /// Species indices.
    pub species: bool,
    /// Ids.
    pub id: bool,
}

impl Fields {
    /// The fields this set does not name.
    pub fn others(self) -> Fields {
        Fields {
            pos: !self.pos,
            vel: !self.vel,
            omega: !self.omega,
            temp: !self.temp,
            species: !self.species,
            id: !self.id,
        }
    }
}

impl Particles {
    /// An empty store with weight `weight`; `rotation` and `temperature` say which optional
    /// fields exist.
    pub fn new(weight: f64, rotation: bool, temperature: bool) -> Self {
        Self {
            weight,
            track_rotation: rotation,
            track_temperature: temperature,
            ..Default::default()
        }
    }

    /// Number of particles.
    #[inline]
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// Whether the store is empty.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Whether angular velocities are stored.
    pub fn tracks_rotation(&self) -> bool {
        self.track_rotation
    }

    /// Whether temperatures are stored.
    pub fn tracks_temperature(&self) -> bool {
        self.track_temperature
    }

    /// The id the next pushed particle gets.
    pub fn next_id(&self) -> u64 {
        self.next_id
    }

    /// Sets the id of the next particle (restart from a checkpoint).
    pub fn set_next_id(&mut self, id: u64) {
        self.next_id = id;
    }

    /// Reserves room for `n` more particles.
    pub fn reserve(&mut self, n: usize) {
        self.pos.reserve(n);
        self.vel.reserve(n);
        self.species.reserve(n);
        self.id.reserve(n);
        if self.track_rotation {
            self.omega.reserve(n);
        }
        if self.track_temperature {
            self.temp.reserve(n);
        }
    }

    /// Appends a particle with a fresh id and returns its index.
    pub fn push(&mut self, s: ParticleState) -> usize {
        self.pos.push(s.pos);
        self.vel.push(s.vel);
        self.species.push(s.species);
        self.id.push(self.next_id);
        self.next_id += 1;
        if self.track_rotation {
            self.omega.push(s.omega);
        }
        if self.track_temperature {
            self.temp.push(s.temp);
        }
        self.len() - 1
    }

    /// Appends a particle with the given id (no fresh id is taken) and returns its index:
    /// for an image of a particle that stands in for it during a step (the DEM's rotated
    /// images in a `sector`), removed before the step ends.
    pub fn push_with_id(&mut self, s: ParticleState, id: u64) -> usize {
        self.pos.push(s.pos);
        self.vel.push(s.vel);
        self.species.push(s.species);
        self.id.push(id);
        if self.track_rotation {
            self.omega.push(s.omega);
        }
        if self.track_temperature {
            self.temp.push(s.temp);
        }
        self.len() - 1
    }

    /// The state of particle `i` (zero spin and temperature where not tracked).
    pub fn state(&self, i: usize) -> ParticleState {
        ParticleState {
            pos: self.pos[i],
            vel: self.vel[i],
            omega: if self.track_rotation {
                self.omega[i]
            } else {
                Vec3::zeros()
            },
            temp: if self.track_temperature {
                self.temp[i]
            } else {
                0.0
            },
            species: self.species[i],
        }
    }

    /// Writes the dynamic state of particle `i` (species is kept).
    pub fn set_state(&mut self, i: usize, s: &ParticleState) {
        self.pos[i] = s.pos;
        self.vel[i] = s.vel;
        if self.track_rotation {
            self.omega[i] = s.omega;
        }
        if self.track_temperature {
            self.temp[i] = s.temp;
        }
    }

    /// Keeps the particles for which `keep[i]` is true, in their order (a stable
    /// compaction, so that the result does not depend on how `keep` was computed).
    pub fn retain(&mut self, keep: &[bool]) -> usize {
        assert_eq!(keep.len(), self.len());
        fn compact<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
            if v.is_empty() {
                return;
            }
            let mut w = 0;
            for r in 0..v.len() {
                if keep[r] {
                    v[w] = v[r];
                    w += 1;
                }
            }
            v.truncate(w);
        }
        let before = self.len();
        compact(&mut self.pos, keep);
        compact(&mut self.vel, keep);
        compact(&mut self.omega, keep);
        compact(&mut self.temp, keep);
        compact(&mut self.species, keep);
        on_ids!(&mut self.id, v => compact(v, keep));
        before - self.len()
    }

    /// Reorders the store in place: particle `k` of the result is particle `order[k]` of
    /// the input (`order` is a permutation). `scratch` holds the permutation's cycles, so
    /// that other arrays can be permuted alike with [`PermuteScratch::apply`](crate::reorder::PermuteScratch::apply); it needs
    /// no copy of any array.
    pub fn permute(&mut self, order: &[u32], scratch: &mut PermuteScratch) {
        assert_eq!(order.len(), self.len());
        scratch.prepare(order);
        scratch.apply(&mut self.pos);
        scratch.apply(&mut self.vel);
        scratch.apply(&mut self.omega);
        scratch.apply(&mut self.temp);
        scratch.apply(&mut self.species);
        on_ids!(&mut self.id, v => scratch.apply(v));
    }

    /// Removes the particles with the given indices (increasing, no repeats), keeping the
    /// order of the others.
    pub fn remove_sorted(&mut self, gone: &[u32]) {
        if gone.is_empty() {
            return;
        }
        remove_sorted(&mut self.pos, gone);
        remove_sorted(&mut self.vel, gone);
        remove_sorted(&mut self.omega, gone);
        remove_sorted(&mut self.temp, gone);
        remove_sorted(&mut self.species, gone);
        on_ids!(&mut self.id, v => remove_sorted(v, gone));
    }

    /// Reorders the store in place as [`Particles::permute`] does, moving every field of a
    /// particle together along the permutation's cycles, with no working memory: `order`
    /// is used to mark what has moved and is the identity on return.
    pub fn permute_consuming(&mut self, order: &mut [u32]) {
        assert_eq!(order.len(), self.len());
        let (rot, tem) = (self.track_rotation, self.track_temperature);
        for s in 0..order.len() {
            if order[s] as usize == s {
                continue;
            }
            let (p, v, sp, id) = (self.pos[s], self.vel[s], self.species[s], self.id.get(s));
            let w = if rot { self.omega[s] } else { Vec3::zeros() };
            let t = if tem { self.temp[s] } else { 0.0 };
            let mut j = s;
            loop {
                let k = order[j] as usize;
                order[j] = j as u32;
                if k == s {
                    self.pos[j] = p;
                    self.vel[j] = v;
                    self.species[j] = sp;
                    on_ids!(&mut self.id, v => v[j] = id as _);
                    if rot {
                        self.omega[j] = w;
                    }
                    if tem {
                        self.temp[j] = t;
                    }
                    break;
                }
                self.pos[j] = self.pos[k];
                self.vel[j] = self.vel[k];
                self.species[j] = self.species[k];
                on_ids!(&mut self.id, v => v[j] = v[k]);
                if rot {
                    self.omega[j] = self.omega[k];
                }
                if tem {
                    self.temp[j] = self.temp[k];
                }
                j = k;
            }
        }
    }

    /// Reorders the store as [`Particles::permute`] does, in one streaming pass per field,
    /// the fields one after another, each split into `chunks` ranges of places done in
    /// parallel ([`permute_ring`](crate::reorder::permute_ring)): values overwritten are kept in a ring of `window`
    /// elements for the later places that read them, and the few reads that a range's
    /// pass cannot serve from the store or its ring (a move back by more than `window`
    /// places, through a periodic face say, or a read across the range's ends) are
    /// gathered before the pass. Cheap and cache-friendly for the nearly local
    /// permutations of a store that is re-sorted every few steps; memory
    /// [`Particles::permute_local_bytes`].
    pub fn permute_local(&mut self, order: &[u32], window: usize, chunks: usize) {
        self.permute_local_with(order, &RingReads::new(order, window, chunks));
    }

    /// [`Particles::permute_local`] with the reads not served found beforehand (for the
    /// caller's own arrays too, [`permute_ring_with`](crate::reorder::permute_ring_with)).
    pub fn permute_local_with(&mut self, order: &[u32], reads: &RingReads) {
        assert_eq!(order.len(), self.len());
        self.permute_fields_with(order, reads);
    }

    /// [`Particles::permute_local`] beside other work on the store: `work` runs with the
    /// fields `uses` names in place and, in parallel with it (`rayon::join`), the other
    /// fields are reordered (taken out of the store meanwhile: `work` finds them empty,
    /// and must not ask the store its length through them); then the fields `uses` names
    /// are reordered after `work`, with the same reads ([`RingReads`](crate::reorder::RingReads), found once). The
    /// store ends as after [`Particles::permute_local`] then `work` on the reordered
    /// store, if `work` reads and writes particle `order[k]` where it would have read and
    /// written particle k. Memory as [`Particles::permute_local`] (one field at a time is
    /// reordered). Used by DSMC: the collision trials touch only the velocities (and
    /// spins) where the sampler ignores the separation, and the positions are reordered
    /// meanwhile on the other thread.
    pub fn permute_local_beside<R: Send>(
        &mut self,
        order: &[u32],
        window: usize,
        chunks: usize,
        uses: Fields,
        work: impl FnOnce(&mut Particles) -> R + Send,
    ) -> R {
        assert_eq!(order.len(), self.len());
        // the fields `work` does not use, taken out of the store
        let mut apart = Particles::default();
        self.swap_fields(&mut apart, uses.others());
        let (reads, out) = rayon::join(
            || {
                let reads = RingReads::new(order, window, chunks);
                apart.permute_fields_with(order, &reads);
                reads
            },
            || work(self),
        );
        // the fields `work` used (the others are empty here), then the others back
        self.permute_fields_with(order, &reads);
        self.swap_fields(&mut apart, uses.others());
        out
    }

    /// Exchanges the fields `which` names with those of `other`.
    fn swap_fields(&mut self, other: &mut Particles, which: Fields) {
        use std::mem::swap;
        if which.pos {
            swap(&mut self.pos, &mut other.pos);
        }
        if which.vel {
            swap(&mut self.vel, &mut other.vel);
        }
        if which.omega {
            swap(&mut self.omega, &mut other.omega);
        }
        if which.temp {
            swap(&mut self.temp, &mut other.temp);
        }
        if which.species {
            swap(&mut self.species, &mut other.species);
        }
        if which.id {
            swap(&mut self.id, &mut other.id);
        }
    }

    /// Every field of the store, present or not, reordered with `reads` (an empty field is
    /// left alone; the store's length is not checked: see
    /// [`Particles::permute_local_beside`]).
    fn permute_fields_with(&mut self, order: &[u32], reads: &RingReads) {
        permute_ring_with(&mut self.pos, order, reads);
        permute_ring_with(&mut self.vel, order, reads);
        permute_ring_with(&mut self.omega, order, reads);
        permute_ring_with(&mut self.temp, order, reads);
        permute_uniform(&mut self.species, order, reads);
        on_ids!(&mut self.id, v => permute_ring_with(v, order, reads));
    }

    /// The most working memory (bytes) of [`Particles::permute_local`] with `window`,
    /// `chunks` and `side` reads gathered ([`side_count`](crate::reorder::side_count) of the permutation): that of
    /// [`permute_ring`](crate::reorder::permute_ring) on the widest field present.
    pub fn permute_local_bytes(&self, window: usize, side: usize, chunks: usize) -> usize {
        [
            (self.pos.len(), size_of::<Vec3>()),
            (self.vel.len(), size_of::<Vec3>()),
            (self.omega.len(), size_of::<Vec3>()),
            (self.temp.len(), size_of::<f64>()),
            (self.species.len(), size_of::<u16>()),
            (self.id.len(), self.id.width()),
        ]
        .iter()
        .filter(|(len, _)| *len > 0)
        .map(|&(_, w)| permute_ring_bytes(window, side, w, chunks))
        .max()
        .unwrap_or(0)
    }

    /// A mutable view of all particles.
    pub fn batch_mut(&mut self) -> BatchMut<'_> {
        BatchMut {
            offset: 0,
            pos: &mut self.pos,
            vel: &mut self.vel,
            omega: &mut self.omega,
            temp: &mut self.temp,
            species: &self.species,
        }
    }

    /// Mutable views of consecutive chunks of at most `chunk` particles, for parallel
    /// stages (`rayon::iter::IntoParallelIterator` on the result).
    pub fn chunks_mut(&mut self, chunk: usize) -> Vec<BatchMut<'_>> {
        let mut out = Vec::with_capacity(self.len().div_ceil(chunk.max(1)));
        let mut rest = self.batch_mut();
        while rest.len() > chunk {
            let (a, b) = rest.split_at(chunk);
            out.push(a);
            rest = b;
        }
        if !rest.is_empty() {
            out.push(rest);
        }
        out
    }

    /// Totals over the store: kinetic energy (translational plus rotational, J) and linear
    /// momentum (kg m/s) of the real particles (times the weight F), by compensated sums
    /// over fixed chunks, so the result does not depend on the thread count.
    pub fn totals(&self, species: &SpeciesTable) -> Totals {
        use rayon::prelude::*;
        let n = self.len();
        let parts: Vec<(NeumaierSum, NeumaierSum3)> = (0..n.div_ceil(crate::math::CHUNK))
            .into_par_iter()
            .map(|c| {
                let lo = c * crate::math::CHUNK;
                let hi = (lo + crate::math::CHUNK).min(n);
                let mut e = NeumaierSum::default();
                let mut p = NeumaierSum3::default();
                for i in lo..hi {
                    let s = species.get(self.species[i]);
                    let v = &self.vel[i];
                    e.add(0.5 * s.mass * v.norm_squared());
                    if self.track_rotation {
                        e.add(0.5 * s.inertia * self.omega[i].norm_squared());
                    }
                    p.add(&(s.mass * v));
                }
                (e, p)
            })
            .collect();
        let mut e = NeumaierSum::default();
        let mut p = NeumaierSum3::default();
        for (a, b) in &parts {
            e.merge(a);
            p.merge(b);
        }
        Totals {
            kinetic_energy: self.weight * e.value(),
            momentum: self.weight * p.value(),
        }
    }
}

/// Kinetic energy and momentum of the real particles in a store.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Totals {
    /// Kinetic energy, translational plus rotational (J).
    pub kinetic_energy: f64,
    /// Linear momentum (kg m/s).
    pub momentum: Vec3,
}

/// A mutable view of consecutive particles `offset .. offset + len` of a store.
#[derive(Debug)]
pub struct BatchMut<'a> {
    /// Index of the first particle of the view in the store.
    pub offset: usize,
    /// Positions (m).
    pub pos: &'a mut [Vec3],
    /// Velocities (m/s).
    pub vel: &'a mut [Vec3],
    /// Angular velocities (rad/s); empty unless rotation is tracked.
    pub omega: &'a mut [Vec3],
    /// Temperatures (K); empty unless heating is tracked.
    pub temp: &'a mut [f64],
    /// Species indices.
    pub species: &'a [u16],
}

impl<'a> BatchMut<'a> {
    /// Number of particles in the view.
    #[inline]
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// Whether the view is empty.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Splits the view after `k` particles.
    pub fn split_at(self, k: usize) -> (BatchMut<'a>, BatchMut<'a>) {
        fn split<T>(s: &mut [T], k: usize) -> (&mut [T], &mut [T]) {
            if s.is_empty() {
                (Default::default(), Default::default())
            } else {
                s.split_at_mut(k)
            }
        }
        let (p0, p1) = self.pos.split_at_mut(k);
        let (v0, v1) = self.vel.split_at_mut(k);
        let (w0, w1) = split(self.omega, k);
        let (t0, t1) = split(self.temp, k);
        let (s0, s1) = self.species.split_at(k);
        (
            BatchMut {
                offset: self.offset,
                pos: p0,
                vel: v0,
                omega: w0,
                temp: t0,
                species: s0,
            },
            BatchMut {
                offset: self.offset + k,
                pos: p1,
                vel: v1,
                omega: w1,
                temp: t1,
                species: s1,
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reorder::{local_window, side_count};

    fn state(x: f64) -> ParticleState {
        ParticleState {
            pos: Vec3::new(x, 0.0, 0.0),
            vel: Vec3::new(0.0, x, 0.0),
            omega: Vec3::zeros(),
            temp: 300.0 + x,
            species: 0,
        }
    }

    #[test]
    fn retain_is_stable_and_keeps_fields_aligned() {
        let mut p = Particles::new(1.0, false, true);
        for i in 0..10 {
            p.push(state(i as f64));
        }
        let keep: Vec<bool> = (0..10).map(|i| i % 3 != 0).collect();
        assert_eq!(p.retain(&keep), 4);
        assert_eq!(p.id.to_vec(), vec![1, 2, 4, 5, 7, 8]);
        for i in 0..p.len() {
            let x = p.id.get(i) as f64;
            assert_eq!(p.pos[i].x, x);
            assert_eq!(p.vel[i].y, x);
            assert_eq!(p.temp[i], 300.0 + x);
        }
        assert!(p.omega.is_empty());
    }

    #[test]
    fn permute_matches_a_gather() {
        let mut p = Particles::new(1.0, true, true);
        for i in 0..50 {
            p.push(state(i as f64));
        }
        let order: Vec<u32> = (0..50u32).map(|k| (k * 17 + 3) % 50).collect();
        let want: Vec<u64> = order.iter().map(|&k| p.id.get(k as usize)).collect();
        let mut s = PermuteScratch::default();
        p.permute(&order, &mut s);
        assert_eq!(p.id.to_vec(), want);
        for i in 0..50 {
            assert_eq!(p.pos[i].x, p.id.get(i) as f64);
            assert_eq!(p.temp[i], 300.0 + p.id.get(i) as f64);
        }
    }

    #[test]
    fn permute_consuming_matches_permute() {
        let mut a = Particles::new(1.0, true, true);
        for i in 0..40 {
            a.push(state(i as f64));
        }
        let mut b = a.clone();
        let order: Vec<u32> = (0..40u32).map(|k| (k * 7 + 5) % 40).collect();
        a.permute(&order, &mut PermuteScratch::default());
        let mut o = order.clone();
        b.permute_consuming(&mut o);
        assert_eq!(a, b);
        assert!(o.iter().enumerate().all(|(k, &x)| x as usize == k));
    }

    #[test]
    fn permute_local_matches_permute() {
        let mut a = Particles::new(1.0, true, false);
        for i in 0..100 {
            a.push(state(i as f64));
        }
        let b = a.clone();
        // swap neighbours in blocks of 5, rotated: moves of at most 4
        let order: Vec<u32> = (0..100u32).map(|k| (k / 5) * 5 + (k % 5 + 3) % 5).collect();
        a.permute(&order, &mut PermuteScratch::default());
        // every window (a window too small sends every longer move back to the gathered
        // reads) and every number of ranges, up to more than the places
        for window in [1, 4, 8] {
            for chunks in [1, 2, 3, 7, 100, 150] {
                let mut c = b.clone();
                c.permute_local(&order, window, chunks);
                assert_eq!(a, c, "window {window}, {chunks} ranges");
            }
        }
        // a reversal: every move is far, forward or back
        let rev: Vec<u32> = (0..100u32).rev().collect();
        let mut d = a.clone();
        d.permute(&rev, &mut PermuteScratch::default());
        for chunks in [1, 2, 5] {
            let mut e = a.clone();
            e.permute_local(&rev, 8, chunks);
            assert_eq!(d, e, "{chunks} ranges");
        }
    }

    #[test]
    fn permute_local_beside_matches_work_after_the_reordering() {
        // work that reads and writes particle order[k] where it would have touched k ends
        // as the same work after the reordering, for every field set; the fields not named
        // are away (empty) while it runs
        let order: Vec<u32> = (0..200u32)
            .map(|k| (k / 10) * 10 + (k % 10 + 7) % 10)
            .collect();
        for mixed in [false, true] {
            let mut base = Particles::new(1.0, true, true);
            for i in 0..200 {
                let mut s = state(i as f64);
                s.species = if mixed { (i % 3) as u16 } else { 2 };
                base.push(s);
            }
            let mut want = base.clone();
            want.permute(&order, &mut PermuteScratch::default());
            for k in 0..200 {
                want.vel[k].z += k as f64;
                want.omega[k].x -= k as f64;
            }
            for pos in [false, true] {
                for chunks in [1, 3] {
                    let mut got = base.clone();
                    let uses = Fields {
                        pos,
                        vel: true,
                        omega: true,
                        ..Fields::default()
                    };
                    let seen = got.permute_local_beside(&order, 4, chunks, uses, |p| {
                        for (k, &i) in order.iter().enumerate() {
                            p.vel[i as usize].z += k as f64;
                            p.omega[i as usize].x -= k as f64;
                        }
                        (p.pos.len(), p.temp.len(), p.species.len(), p.id.len())
                    });
                    let pos_len = if pos { 200 } else { 0 };
                    assert_eq!(seen, (pos_len, 0, 0, 0), "pos {pos}");
                    assert_eq!(got, want, "mixed {mixed}, pos {pos}, {chunks} ranges");
                }
            }
        }
    }

    #[test]
    fn the_local_window_costs_least_of_all_powers_of_two() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(3);
        // a sort of keys that moved a little (most) or across the whole range (a few);
        // the windows are 63 (the least), 2047 and 511
        for (n, spread, wrap) in [
            (1000usize, 3.0, 0.0),
            (200_000, 4000.0, 0.02),
            (300_000, 900.0, 0.1),
        ] {
            let keys: Vec<f64> = (0..n)
                .map(|k| {
                    if rng.random::<f64>() < wrap {
                        rng.random::<f64>() * n as f64
                    } else {
                        k as f64 + spread * (rng.random::<f64>() - 0.5)
                    }
                })
                .collect();
            let mut order: Vec<u32> = (0..n as u32).collect();
            order.sort_by(|&a, &b| keys[a as usize].total_cmp(&keys[b as usize]));
            let elem = 24;
            // the cost by its definition, from the places themselves
            let far = |w: usize| {
                order
                    .iter()
                    .enumerate()
                    .filter(|&(k, &j)| j as usize + w < k)
                    .count()
            };
            let cost = |w: usize| (w + 1) * elem + 2 * far(w) * (4 + elem);
            let w = local_window(&order, elem, 1);
            assert_eq!(side_count(&order, w, 1), far(w));
            assert_eq!(
                permute_ring_bytes(w, 3, elem, 1),
                (w + 1) * elem + 3 * (4 + elem)
            );
            assert_eq!(
                permute_ring_bytes(w, 3, elem, 2),
                2 * (w + 1) * elem + 3 * (4 + elem)
            );
            assert!((w + 1).is_power_of_two() && w >= 63, "{w}");
            let best = (6..=20).map(|b| cost((1 << b) - 1)).min().unwrap();
            assert_eq!(cost(w), best, "n {n}: window {w}");
            // and the reordering with it is the permutation
            let mut a = Particles::new(1.0, false, false);
            for i in 0..n {
                a.push(state(i as f64));
            }
            let mut b = a.clone();
            a.permute(&order, &mut PermuteScratch::default());
            b.permute_local(&order, w, 3);
            assert_eq!(a, b);
        }
        // the working memory: that of the widest field, positions and velocities (24
        // bytes); ids (4, 8 once wide) and species (2) are narrower
        let mut a = Particles::new(1.0, false, false);
        a.push(state(0.0));
        let ring = |w: usize| 64 * w; // a window of 63: 64 places
        assert_eq!(a.permute_local_bytes(63, 10, 1), ring(24) + 10 * 28);
        assert_eq!(a.permute_local_bytes(63, 10, 3), 3 * ring(24) + 10 * 28);
        assert_eq!(
            Particles::new(1.0, false, false).permute_local_bytes(63, 10, 3),
            0
        );
    }

    #[test]
    fn remove_sorted_matches_retain() {
        let mut a = Particles::new(1.0, false, true);
        for i in 0..20 {
            a.push(state(i as f64));
        }
        let mut b = a.clone();
        let gone = [0u32, 3, 4, 11, 19];
        let keep: Vec<bool> = (0..20).map(|i| !gone.contains(&(i as u32))).collect();
        a.retain(&keep);
        b.remove_sorted(&gone);
        assert_eq!(a, b);
    }

    #[test]
    fn chunks_cover_the_store_in_order() {
        let mut p = Particles::new(1.0, true, false);
        for i in 0..10 {
            p.push(state(i as f64));
        }
        let chunks = p.chunks_mut(4);
        let lens: Vec<(usize, usize)> = chunks.iter().map(|c| (c.offset, c.len())).collect();
        assert_eq!(lens, vec![(0, 4), (4, 4), (8, 2)]);
        assert_eq!(chunks[2].pos[1].x, 9.0);
        assert_eq!(chunks[2].omega.len(), 2);
        assert!(chunks[2].temp.is_empty());
    }
}
