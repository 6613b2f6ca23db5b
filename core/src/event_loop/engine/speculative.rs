//! A step's events on several threads in speculative batches, kept in the queue's order:
//! the bits of the one-thread loop (docs/theory.md section 13).
//!
//! A batch is taken from the head of the queue, in its order, while the next valid event's
//! particles lie far enough from the batch's ([`Apart::meets`]): their reaches, grown
//! by a partner's extent, meet none of the batch's. Then no event of the batch reads a
//! particle that another writes, and the threads compute the batch's events at once, each
//! writing only its own particles' state and keeping what it overwrote ([`Outcome`]). The
//! results are kept one by one in the queue's order: an event is kept if no valid event
//! queued since the batch was taken (by the events kept before it) comes before it;
//! otherwise it and the rest are undone and put back. An event whose particle leaves its
//! cell (a change of the big grid) is undone and processed on one thread, and ends its
//! batch. What is kept is therefore what the one-thread loop computes, in its order: the
//! collisions, the logs (kept in order), the counters and the queue.

use super::*;
use crate::event_loop::regions::{Apart, Span};
use crate::events::WallEvent;

/// The fewest particles of a step whose events run in speculative batches; `usize::MAX`
/// (never) unless asked for.
static BATCHES_FROM: std::sync::atomic::AtomicUsize =
    std::sync::atomic::AtomicUsize::new(usize::MAX);

/// Turns the speculative batches of the event phase on (from [`PARALLEL_MIN`] particles)
/// or off, for the whole process. Off by default: on the 2-core machines measured they are
/// not faster than the events on one thread (docs/performance.md). The results are the
/// same bits either way, on any thread count.
pub fn set_speculative_batches(on: bool) {
    set_speculative_batches_from(if on { PARALLEL_MIN } else { usize::MAX });
}

/// Turns the speculative batches on for steps of at least `particles` particles (at least
/// 2; `usize::MAX` turns them off): small systems, such as the brute-force reference
/// tests', then take the parallel path too. Below [`PARALLEL_MIN`] the batches are not
/// faster; they are the same bits.
pub fn set_speculative_batches_from(particles: usize) {
    BATCHES_FROM.store(particles.max(2), std::sync::atomic::Ordering::Relaxed);
}

/// The most events of a batch.
const MAX_BATCH: usize = 32;

/// What one particle's event overwrites, kept to undo it.
#[derive(Clone, Copy, Debug)]
struct Saved {
    i: usize,
    pos: Vec3,
    vel: Vec3,
    omega: Vec3,
    temp: f64,
    seg: Segment,
    omega0: Vec3,
    temp0: f64,
    meta: PathState,
    bx: Box32,
    last: f64,
}

/// What the computation of one event of a batch gives, to be kept or undone.
#[derive(Debug, Default)]
pub(super) struct Outcome {
    saved: [Option<Saved>; 2],
    pair: Option<(f64, Option<PairEvent>)>,
    wall: Option<WallEvent>,
    tests: usize,
    wall_queries: usize,
    advances: usize,
    /// The event needs the big grid changed: it is done again on one thread.
    serial: bool,
    /// The working lists of its predictions (kept from batch to batch); `scratch.found`
    /// holds the events it predicts.
    scratch: Scratch,
}

/// Where the events of a batch write their particles' state: the store's columns, the paths
/// and the engine's per-particle arrays, as pointers.
///
/// Each event of a batch writes only its own particles, which no other event of the batch
/// reads or writes (the batch's particles lie apart, [`Apart::meets`]); the store is
/// not resized while a batch runs.
#[derive(Clone, Copy)]
struct Shared {
    pos: *mut Vec3,
    vel: *mut Vec3,
    omega: *mut Vec3,
    temp: *mut f64,
    seg: *mut Segment,
    omega0: *mut Vec3,
    temp0: *mut f64,
    meta: *mut PathState,
    bx: *mut Box32,
    last: *mut f64,
    spin: bool,
    heat: bool,
    tc: bool,
}

// SAFETY: the pointers are written only at the indices of one event's particles, by the
// thread computing that event, and no other thread reads those indices meanwhile (see
// `Shared`).
unsafe impl Send for Shared {}
unsafe impl Sync for Shared {}

impl Shared {
    fn new<C, B, E>(dem: &mut Dem<C, B, E>, p: &mut Particles, paths: &mut StepPaths) -> Self {
        let n = p.len();
        assert!(paths.segments.len() >= n && dem.meta.len() >= n && dem.bx.len() >= n);
        let spin = !p.omega.is_empty();
        let heat = !p.temp.is_empty();
        let tc = dem.params.tc > 0.0;
        assert!(!spin || (p.omega.len() >= n && paths.omega0.len() >= n));
        assert!(!heat || (p.temp.len() >= n && paths.temp0.len() >= n));
        assert!(!tc || dem.last.len() >= n);
        Self {
            pos: p.pos.as_mut_ptr(),
            vel: p.vel.as_mut_ptr(),
            omega: p.omega.as_mut_ptr(),
            temp: p.temp.as_mut_ptr(),
            seg: paths.segments.as_mut_ptr(),
            omega0: paths.omega0.as_mut_ptr(),
            temp0: paths.temp0.as_mut_ptr(),
            meta: dem.meta.as_mut_ptr(),
            bx: dem.bx.as_mut_ptr(),
            last: dem.last.as_mut_ptr(),
            spin,
            heat,
            tc,
        }
    }

    /// What an event of particle `i` may overwrite.
    ///
    /// # Safety
    /// `i` is a particle of the store, and no other thread writes it meanwhile.
    unsafe fn save(&self, i: usize) -> Saved {
        unsafe {
            Saved {
                i,
                pos: *self.pos.add(i),
                vel: *self.vel.add(i),
                omega: if self.spin {
                    *self.omega.add(i)
                } else {
                    Vec3::zeros()
                },
                temp: if self.heat { *self.temp.add(i) } else { 0.0 },
                seg: *self.seg.add(i),
                omega0: if self.spin {
                    *self.omega0.add(i)
                } else {
                    Vec3::zeros()
                },
                temp0: if self.heat { *self.temp0.add(i) } else { 0.0 },
                meta: *self.meta.add(i),
                bx: *self.bx.add(i),
                last: if self.tc { *self.last.add(i) } else { 0.0 },
            }
        }
    }

    /// Puts back what [`Shared::save`] kept.
    ///
    /// # Safety
    /// As for [`Shared::save`].
    unsafe fn restore(&self, s: &Saved) {
        let i = s.i;
        unsafe {
            *self.pos.add(i) = s.pos;
            *self.vel.add(i) = s.vel;
            if self.spin {
                *self.omega.add(i) = s.omega;
                *self.omega0.add(i) = s.omega0;
            }
            if self.heat {
                *self.temp.add(i) = s.temp;
                *self.temp0.add(i) = s.temp0;
            }
            *self.seg.add(i) = s.seg;
            *self.meta.add(i) = s.meta;
            *self.bx.add(i) = s.bx;
            if self.tc {
                *self.last.add(i) = s.last;
            }
        }
    }

    /// Writes particle `i`'s restart at step time `t` (start spin `w`, temperature `temp`),
    /// integrated to `r`, with its new box `b`, as [`Dem::restart`] does.
    ///
    /// # Safety
    /// As for [`Shared::save`].
    unsafe fn restart(&self, i: usize, t: f64, r: &Rest, (w, temp): (Vec3, f64), b: Box32) {
        unsafe {
            *self.pos.add(i) = r.x;
            *self.vel.add(i) = r.v;
            if self.spin {
                *self.omega.add(i) = r.w;
                *self.omega0.add(i) = w;
            }
            if self.heat {
                *self.temp.add(i) = r.temp;
                *self.temp0.add(i) = temp;
            }
            *self.seg.add(i) = r.seg;
            let m = &mut *self.meta.add(i);
            m.t0 = t;
            m.count += 1;
            *self.bx.add(i) = b;
        }
    }

    /// Sets the time (s) of particle `i`'s last collision, for the TC model.
    ///
    /// # Safety
    /// As for [`Shared::save`].
    unsafe fn set_last(&self, i: usize, now: f64) {
        if self.tc {
            unsafe { *self.last.add(i) = now };
        }
    }
}

impl<C: ContactPrediction, B: CellSizing, E: EventAction> Dem<C, B, E> {
    /// Whether a step of `n` particles processes its events in speculative batches: where
    /// [`set_speculative_batches`] turned them on, on several threads, from the particle
    /// count it set, without rotated images and while events are not
    /// recorded (nor kicks, [`crate::events::EventLog::keep_kicks`], checked by the caller).
    pub(super) fn batches_allowed(&self, n: usize, imaged: bool) -> bool {
        rayon::current_num_threads() > 1
            && n >= BATCHES_FROM.load(std::sync::atomic::Ordering::Relaxed)
            && !imaged
            && self.trace.is_none()
    }

    /// Phase 3 of a step in speculative batches ([`Dem::events`] on several threads).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn events_in_batches(
        &mut self,
        ctx: &mut StepCtx<'_>,
        p: &mut Particles,
        paths: &mut StepPaths,
        geom: &StepGeom,
        bounded: bool,
        mut tests: usize,
    ) -> Result<(usize, u64, usize), RunError> {
        use rayon::prelude::*;
        let (cap, per) = self.limits(p.len());
        let (mut events, mut popped) = (0u64, 0usize);
        let mut batch: Vec<Event> = Vec::with_capacity(MAX_BATCH);
        let mut reaches: Vec<Span> = Vec::with_capacity(2 * MAX_BATCH);
        let mut outcomes = std::mem::take(&mut self.outcomes);
        let result = loop {
            self.gather(&mut batch, &mut reaches, &mut popped);
            self.batch_counts[0] += usize::from(batch.len() > 1);
            self.batch_counts[1] += batch.len();
            if batch.is_empty() {
                break Ok(());
            }
            if batch.len() == 1 {
                popped += 1;
                events += 1;
                if events > cap {
                    break Err(None);
                }
                match self.process(ctx, p, paths, geom, (bounded, false), &batch[0], per, None) {
                    Ok(t) => tests += t,
                    Err(()) => break Err(Some(())),
                }
                continue;
            }
            if outcomes.len() < batch.len() {
                outcomes.resize_with(batch.len(), Outcome::default);
            }
            let sh = Shared::new(self, p, paths);
            {
                let (this, pr, pa, cx) = (&*self, &*p, &*paths, &*ctx);
                let one = |(out, ev): (&mut Outcome, &Event)| {
                    let mut sc = std::mem::take(&mut out.scratch);
                    this.compute(cx, pr, pa, geom, bounded, sh, ev, &mut sc, out);
                    out.scratch = sc;
                };
                outcomes[..batch.len()]
                    .par_iter_mut()
                    .zip(&batch)
                    .for_each(one);
            }
            let mut stop = None;
            for k in 0..batch.len() {
                let ev = batch[k];
                if k > 0 && self.earlier_queued(&batch[k..], &mut popped) {
                    self.put_back(sh, &batch[k..], &outcomes[k..]);
                    break;
                }
                popped += 1;
                events += 1;
                if events > cap {
                    self.put_back(sh, &batch[k..], &outcomes[k..]);
                    stop = Some(Err(None));
                    break;
                }
                if outcomes[k].serial {
                    // the rest first: the big grid may change
                    self.put_back(sh, &batch[k + 1..], &outcomes[k + 1..]);
                    // SAFETY: one thread now; the event's own particles
                    unsafe { undo(sh, &outcomes[k]) };
                    self.batch_counts[3] += 1;
                    match self.process(ctx, p, paths, geom, (bounded, false), &ev, per, None) {
                        Ok(t) => tests += t,
                        Err(()) => stop = Some(Err(Some(()))),
                    }
                    break;
                }
                let over = outcomes[k]
                    .saved
                    .iter()
                    .flatten()
                    .any(|s| self.meta[s.i].count > per);
                if over {
                    self.put_back(sh, &batch[k + 1..], &outcomes[k + 1..]);
                    stop = Some(Err(Some(())));
                    break;
                }
                tests += self.keep(ctx, &mut outcomes[k]);
                self.batch_counts[2] += 1;
            }
            if let Some(r) = stop {
                break r;
            }
        };
        self.outcomes = outcomes;
        match result {
            Ok(()) => Ok((tests, events, popped)),
            Err(too_many) => {
                self.add_work(ctx, tests, popped);
                Err(match too_many {
                    Some(()) => self.too_many_of_one(ctx, p),
                    None => self.collapse_error(ctx, p, format!("more than {cap} collisions")),
                })
            }
        }
    }

    /// Takes a batch from the head of the queue: its valid events in order while the next
    /// one's particles lie apart from the batch's ([`Apart::meets`]; stale events are dropped
    /// and counted in `popped`; the event that ends the batch goes back).
    fn gather(&mut self, batch: &mut Vec<Event>, spans: &mut Vec<Span>, popped: &mut usize) {
        batch.clear();
        spans.clear();
        let apart = Apart::new(
            self.grid.width,
            self.big_grid.width,
            self.grid.length,
            self.grid.periodic,
        );
        while batch.len() < MAX_BATCH {
            let Some(ev) = self.queue.pop() else {
                break;
            };
            if self.stale(&ev) {
                *popped += 1;
                continue;
            }
            let a = Span::of(&self.reach(ev.i as usize));
            let b = (ev.j < FACE).then(|| Span::of(&self.reach(ev.j as usize)));
            let meets = |r: &Span| spans.iter().any(|x| apart.meets(r, x));
            if !batch.is_empty() && (meets(&a) || b.as_ref().is_some_and(meets)) {
                self.queue.push(ev);
                break;
            }
            spans.push(a);
            spans.extend(b);
            batch.push(ev);
        }
    }

    /// Whether the queue holds a valid event before `rest[0]`, the next event of the batch
    /// to keep (stale events at its head are dropped and counted in `popped`). An event of
    /// a particle of `rest` comes after it: earlier ones were taken before the batch's.
    fn earlier_queued(&mut self, rest: &[Event], popped: &mut usize) -> bool {
        let mine = |x: u32| rest.iter().any(|e| e.i == x || (e.j < FACE && e.j == x));
        while let Some(top) = self.queue.pop() {
            if mine(top.i) || (top.j < FACE && mine(top.j)) {
                self.queue.push(top);
                return false;
            }
            if self.stale(&top) {
                *popped += 1;
                continue;
            }
            self.queue.push(top);
            // (the order is reversed: the earlier event is the greater)
            return top > rest[0];
        }
        false
    }

    /// Undoes the computed events `batch` (their `outcomes`) and queues them again.
    fn put_back(&mut self, sh: Shared, batch: &[Event], outcomes: &[Outcome]) {
        for (ev, out) in batch.iter().zip(outcomes) {
            // SAFETY: one thread now; each outcome's own particles
            unsafe { undo(sh, out) };
            self.queue.push(*ev);
        }
    }

    /// Keeps a computed event: its log, counters and predictions; returns its pair tests.
    fn keep(&mut self, ctx: &mut StepCtx<'_>, out: &mut Outcome) -> usize {
        if let Some((dissipated, e)) = out.pair.take() {
            ctx.log
                .pair_with(dissipated, || e.expect("built where pairs are kept"));
        }
        if let Some(w) = out.wall.take() {
            ctx.log.wall(w);
        }
        self.advances += out.advances;
        Work::add(&ctx.env.work.wall_queries, out.wall_queries);
        self.queue.extend_from(&out.scratch.found);
        out.tests
    }

    /// Computes the event `ev` of a batch into `out` (cleared first): its hit or collision,
    /// written to its particles through `sh` (what they held kept in `out`), and its
    /// predictions, in `sc.found` (the outcome's own lists, lent); `out.serial` where a
    /// particle's new box leaves its cell.
    #[allow(clippy::too_many_arguments)]
    fn compute(
        &self,
        ctx: &StepCtx<'_>,
        p: &Particles,
        paths: &StepPaths,
        g: &StepGeom,
        bounded: bool,
        sh: Shared,
        ev: &Event,
        sc: &mut Scratch,
        out: &mut Outcome,
    ) {
        out.pair = None;
        out.wall = None;
        (out.tests, out.wall_queries, out.advances, out.serial) = (0, 0, 0, false);
        sc.found.clear();
        let (i, t) = (ev.i as usize, ev.t);
        let all = Partners::AllBut(usize::MAX);
        // SAFETY: the batch's particles are its events' own (see `Shared`)
        out.saved = [Some(unsafe { sh.save(i) }), None];
        if ev.j >= FACE {
            let (x, v, w, temp) = if ev.j == WALL {
                let (x, v, w, temp, e, _) = self.wall_bounce(ctx, p, paths, i, t);
                out.wall = Some(e);
                (x, v, w, temp)
            } else {
                let code = (ev.j - FACE) as usize;
                self.face_bounce(ctx, p, paths, i, t, code / 2, code % 2 == 1)
            };
            if !self.restart_shared(ctx, p, sh, i, t, (x, v, w, temp), out) {
                out.serial = true;
                return;
            }
            out.tests += self.find(sc, p, paths, g, i, t, all);
            out.wall_queries += self.find_bounds(ctx, p, paths, i, t, &mut sc.found);
            return;
        }
        let j = ev.j as usize;
        // SAFETY: as above
        out.saved[1] = Some(unsafe { sh.save(j) });
        let c = self.pair_impact(ctx, p, paths, g, i, j, t);
        out.pair = Some((
            c.dissipated,
            ctx.log.keep_pairs.then(|| self.pair_event(p, &c, i, j)),
        ));
        // SAFETY: as above
        unsafe {
            sh.set_last(i, c.now);
            sh.set_last(j, c.now);
        }
        let im = c.im;
        if !self.restart_shared(ctx, p, sh, i, t, (c.x[0], im.v1, im.w1, c.temp[0]), out)
            || !self.restart_shared(ctx, p, sh, j, t, (c.x[1], im.v2, im.w2, c.temp[1]), out)
        {
            out.serial = true;
            return;
        }
        out.tests += self.find(sc, p, paths, g, i, t, all);
        out.tests += self.find(sc, p, paths, g, j, t, Partners::AllBut(i));
        if bounded {
            out.wall_queries += self.find_bounds(ctx, p, paths, i, t, &mut sc.found);
            out.wall_queries += self.find_bounds(ctx, p, paths, j, t, &mut sc.found);
        }
    }

    /// [`Dem::restart`] through `sh`, without touching the grids: false where the new box
    /// leaves the particle's cell (the grids must change: the event is done on one thread).
    #[allow(clippy::too_many_arguments)]
    fn restart_shared(
        &self,
        ctx: &StepCtx<'_>,
        p: &Particles,
        sh: Shared,
        i: usize,
        t: f64,
        (x, v, w, temp): (Vec3, Vec3, Vec3, f64),
        out: &mut Outcome,
    ) -> bool {
        let r = self.integrate_rest(ctx, p, i, t, x, v, w, temp);
        out.advances += 1;
        let b = self.new_box(p, i, &r.seg, ctx.dt - t);
        // SAFETY: as in `compute`
        unsafe { sh.restart(i, t, &r, (w, temp), b) };
        self.fits_home(i, &b)
    }
}

/// Undoes what the event of `out` wrote.
///
/// # Safety
/// No other thread reads or writes the event's particles meanwhile.
unsafe fn undo(sh: Shared, out: &Outcome) {
    for s in out.saved.iter().flatten() {
        unsafe { sh.restore(s) };
    }
}
