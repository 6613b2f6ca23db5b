//! The event-driven DEM engine shared by `dem_exact` (F = 1) and `dem_probe` (F > 1).
//!
//! One step, as the paper describes it:
//!
//! 1. Every particle has its path over the step (from the integrator). Each path's
//!    bounding box, inflated by the contact radius, is computed; the cell size h of the
//!    broad phase is the 95 % quantile of the boxes' extents, so the cost per step stays
//!    O(N) whatever the step (the fastest 5 %, whose boxes are larger than h, are "big" and
//!    kept in a second, coarser grid). The store is sorted by cell (cells in 4x4x4 tiles,
//!    so that neighbouring cells are near in memory).
//! 2. Every pair whose boxes overlap is solved for its first contact in the step
//!    ([`super::contact_time`]) and every contact goes into one chronological queue, with
//!    the event counters of both particles. This pass only reads the particles: from 4096
//!    particles on it runs on every thread of the pool, a chunk of particles a task, each
//!    chunk's contacts (then its hits on the obstacle and faces) queued in chunk order,
//!    the same pushes in the same order as on one thread, so the run is the same bits
//!    whatever the thread count (so are the paths' boxes and home cells of step 1). Where
//!    [`set_speculative_batches`] turns them on, on several threads and from 4096
//!    particles (or [`set_speculative_batches_from`] a chosen count; outside a `sector`), step 3 takes the
//!    queue's head in speculative batches of events whose particles lie apart, computes
//!    them on every thread and keeps their results in the queue's order
//!    (`engine/speculative.rs`): the same bits as one thread.
//! 3. The earliest event is taken; it is stale if either particle has had an event since
//!    it was predicted (lazy invalidation). Otherwise the pair is moved to the contact time
//!    along its paths, the collision model is applied, each particle is re-integrated from
//!    the contact time to the step end (a new path), its counter is bumped, and its new
//!    contacts in the rest of the step go into the queue. This repeats until the queue is
//!    empty.
//!
//! Invariants that make the broad phase exact: a small particle stays in the cell of its
//! box centre at the step start, and its box (of the remaining path) stays inside that
//! cell grown by half a cell on every side, so that every partner whose box can overlap
//! its box lies in a cell that meets its box grown by half a cell (at most the 27
//! neighbours). A particle whose new path breaks this is promoted to
//! the big grid for the rest of the step. Periodic images are taken from the box centres;
//! a path longer than half a periodic length is an error (the step is far too long).
//!
//! The cost is the pair tests. In the event phase the partners' data are cold, so a
//! prediction first lists the runs of the store it will read and asks the cache for their
//! boxes all at once, tests the boxes (most candidates end there, before their paths or
//! flags are loaded), asks for the paths of those left, and only then solves their
//! contact times. A box test takes the three axes at once in SSE2 lanes ([`BoxTest`]).
//! The f32 boxes are rounded outwards without branches, and the cell tests multiply by
//! inverses. The queue is a two-level calendar queue over the step
//! ([`super::queue::TimeQueue`]: the heap being sifted holds only the events of the
//! current time bucket, and stays in the cache), and each event, before it is processed,
//! asks the cache for the particles of the next one. docs/performance.md has the
//! measurements behind these choices.
//!
//! Walls are events of the same queue: hits on the obstacle, and the crossings of the
//! domain's reflecting faces by particle centres ([`first_exit`]), where the particle is
//! reflected at the face mid-step (the domain's own reflection, of the end position at the
//! step end, would let it fly on outside the box for the rest of the step and miss the
//! partners its reflected path meets).
//!
//! Inelastic collapse cannot hang a run: the TC model (Luding and McNamara 1998) makes a
//! collision elastic when either particle collided less than `tc` ago, and more than
//! `max_events` collisions per particle in a step end the run with an error naming the
//! particles involved.

use super::broad_phase::*;
use super::plug::{
    CellSizing, Collide, ContactPrediction, EventAction, FastestAsBig, PolynomialContact,
};
use super::queue::TimeQueue;
use super::regions::{Reach, StepTrace, TracedEvent};
use crate::Vec3;
use crate::error::RunError;
use crate::error::StateError;
use crate::events::{Kick, PairEvent};
use crate::particles::{BatchMut, ParticleState, Particles, remove_sorted};
use crate::plugin::{
    Boundary, CollisionDetector, CollisionModel, DetectorNeeds, Impact, Segment, StepCtx,
    StepPaths, WallHit,
};
use crate::reorder::{RingReads, local_window, permute_ring_bytes, permute_ring_with, prefetch};
use crate::walls;
use crate::work::Work;
use std::cmp::Ordering;
use std::collections::HashMap;

mod bounds;
mod images;
mod speculative;
pub use speculative::{set_speculative_batches, set_speculative_batches_from};

/// Parameters of the engine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DemParams {
    /// Real particles per computational particle, F >= 1; contact distance scaled by sqrt(F).
    pub factor: f64,
    /// TC model: a collision is elastic if either particle collided less than `tc` ago (s);
    /// 0 turns it off.
    pub tc: f64,
    /// The most collisions per particle in one step before the run stops.
    pub max_events: f64,
}

/// The fewest particles for which the first pass runs on several threads.
const PARALLEL_MIN: usize = 4096;

/// The end of a list of big particles.
const NONE: u32 = u32::MAX;

/// The partner index of a wall event.
const WALL: u32 = u32::MAX;

/// The first partner index of a face event: `j = FACE + 2 k + (1 at the upper face)`,
/// a reflecting face of the domain on axis k.
const FACE: u32 = u32::MAX - 7;

/// A predicted contact: with a particle `j`, with the obstacle when `j` is [`WALL`], or
/// with a reflecting face of the domain when `j` is [`FACE`] or after.
#[derive(Clone, Copy, Debug)]
struct Event {
    t: f64,
    i: u32,
    j: u32,
    ci: u32,
    cj: u32,
}

impl PartialEq for Event {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Event {}
impl PartialOrd for Event {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Event {
    /// Reversed (earliest first in a max-heap), ties by particle indices.
    fn cmp(&self, o: &Self) -> Ordering {
        o.t.total_cmp(&self.t)
            .then_with(|| o.i.cmp(&self.i))
            .then_with(|| o.j.cmp(&self.j))
    }
}

/// The contact radius of particle `i` (m) from the table of the species' radii times
/// sqrt(F): with one species, without a load of the particle's species index.
#[inline(always)]
fn contact_radius(table: &[f64], p: &Particles, i: usize) -> f64 {
    if table.len() == 1 {
        table[0]
    } else {
        table[p.species[i] as usize]
    }
}

/// What the predictions of a particle's partners read beside its path, in one 16-byte
/// record (one cache line a partner, where three arrays were three).
#[derive(Clone, Copy, Debug, Default)]
struct PathState {
    /// Step time (s) at which the particle's path starts.
    t0: f64,
    /// Collisions and hits so far this step (an event queued with another count is stale).
    count: u32,
    /// Whether the particle is in the grid of big particles (its box did not fit a cell).
    big: bool,
    /// Whether the particle is a rotated image of another ([`Dem::add_images`]).
    ghost: bool,
}

/// The engine, with its working memory (reused from step to step), and its plug points
/// ([`super::plug`]): contact prediction `C`, the broad phase's cell size `B`, what a
/// pair event does `E`.
#[derive(Debug)]
pub struct Dem<C = PolynomialContact, B = FastestAsBig, E = Collide> {
    /// Parameters.
    pub params: DemParams,
    /// Contact prediction.
    pub contact: C,
    /// The broad phase's cell size.
    pub sizing: B,
    /// What a pair event does.
    pub action: E,
    // per particle (store order after the sort)
    meta: Vec<PathState>,
    bx: Vec<Box32>,
    home: Vec<u32>,
    big_home: Vec<u32>,
    /// The next big particle in the same big cell ([`NONE`] at a list's end).
    big_next: Vec<u32>,
    last: Vec<f64>,
    // grids
    origin: Vec3,
    // the domain's reflecting faces (per axis, lower and upper) and its upper corner
    reflect: [[bool; 2]; 3],
    top: Vec3,
    grid: BroadPhaseGrid,
    cell_start: Vec<u32>,
    big_grid: BroadPhaseGrid,
    /// The first big particle of each big cell ([`NONE`] where empty), the head of a
    /// list through `big_next`: a partner search reads it (near: 4 bytes a cell) and then
    /// the big particle's box and link side by side, where a vector per cell put its
    /// header and its elements, two dependent misses at 1e6 particles, before the box.
    big_head: Vec<u32>,
    big_occupied: Vec<u64>,
    bigs: usize,
    // scratch
    keys: Vec<u32>,
    order: Vec<u32>,
    extents: Vec<f64>,
    queue: TimeQueue<Event>,
    scratch: Scratch,
    permute_bytes: usize,
    /// The lists of the last parallel first pass (bytes).
    first_pass_bytes: usize,
    /// Re-integrations after events this step (added to the work counters at its end,
    /// not one atomic addition each).
    advances: usize,
    rc_table: Vec<f64>,
    // TC model memory: id -> time of the last collision, for collisions within tc
    recent: HashMap<u64, f64>,
    // rotated images in a `sector` ([`Dem::add_images`]): each particle's image or
    // original ([`NONE`] for none; empty outside a sector), the particles before the
    // images were appended, (sin, cos) of the opening angle, the margin (m) by which
    // the grid's box exceeds the domain's in y and z, and whether the store has been
    // reordered since the images were appended
    link: Vec<u32>,
    n_real: usize,
    rot: (f64, f64),
    image_margin: f64,
    images_sorted: bool,
    /// The processed events of each step with their particles' reaches, where
    /// [`Dem::record_events`] asked for them (`None`: nothing is recorded).
    trace: Option<Box<Recording>>,
    /// The results of a speculative batch's events (reused from batch to batch).
    outcomes: Vec<speculative::Outcome>,
    /// This step's speculative batches (of two events or more), the events they took, those
    /// kept, and those done again on one thread (their particle left its cell), for
    /// `DUSTY_DEM_DEBUG`.
    batch_counts: [usize; 4],
}

/// What [`Dem::record_events`] keeps: the steps recorded, and for the step in progress who
/// queued each event (the index of the processed event whose predictions queued it) and
/// when the event in progress began (its costs are measured in three parts).
#[derive(Debug, Default)]
struct Recording {
    steps: Vec<StepTrace>,
    births: HashMap<(u64, u32, u32), u32>,
    current: Option<u32>,
    push_ns: f64,
}

/// One particle's partner search: the particle `i` and step time `t` (s) it searches
/// from, the pass (`half`: each pair once), the partner it skips, its contact radius (m),
/// box and box test, and whether the store holds rotated images.
#[derive(Clone, Copy)]
struct Query {
    i: usize,
    t: f64,
    half: bool,
    skip: usize,
    rci: f64,
    bi: Box32,
    box_test: BoxTest,
    imaged: bool,
}

/// Which partners a prediction considers.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Partners {
    /// The initial pass: each pair once.
    Half,
    /// Everyone but this particle.
    AllBut(usize),
}

/// A collision being applied: the pair's states at contact (positions, velocities before,
/// temperatures), the normal, what the pair event did, the run's time (s) and the energy
/// dissipated (J, times the weight).
struct PairImpact {
    x: [Vec3; 2],
    v: [Vec3; 2],
    w: [Vec3; 2],
    temp: [f64; 2],
    n: Vec3,
    im: Impact,
    now: f64,
    dissipated: f64,
}

/// A particle integrated to the step end: its end state and its path from the restart.
struct Rest {
    x: Vec3,
    v: Vec3,
    w: Vec3,
    temp: f64,
    seg: Segment,
}

/// The working lists of a prediction (one set a thread in the parallel first pass).
#[derive(Debug, Default)]
struct Scratch {
    /// The events found, to be queued.
    found: Vec<Event>,
    /// The runs of the store to read: (first, end) indices.
    runs: Vec<(u32, u32)>,
    /// The candidates whose boxes meet the particle's (the list keeps its longest
    /// length, so that it is not refilled each prediction).
    cand: Vec<Candidate>,
}

impl Dem {
    /// An engine with the given parameters and collision model, and the default plug
    /// points.
    pub fn new(params: DemParams, model: Box<dyn CollisionModel>) -> Self {
        Self::with_plug_points(params, PolynomialContact, FastestAsBig, Collide(model))
    }
}

impl<C: ContactPrediction, B: CellSizing, E: EventAction> Dem<C, B, E> {
    /// An engine with the given parameters and plug points.
    pub fn with_plug_points(params: DemParams, contact: C, sizing: B, action: E) -> Self {
        Self {
            params,
            contact,
            sizing,
            action,
            meta: Vec::new(),
            bx: Vec::new(),
            home: Vec::new(),
            big_home: Vec::new(),
            big_next: Vec::new(),
            last: Vec::new(),
            origin: Vec3::zeros(),
            reflect: [[false; 2]; 3],
            top: Vec3::zeros(),
            grid: BroadPhaseGrid::default(),
            cell_start: Vec::new(),
            big_grid: BroadPhaseGrid::default(),
            big_head: Vec::new(),
            big_occupied: Vec::new(),
            bigs: 0,
            keys: Vec::new(),
            order: Vec::new(),
            extents: Vec::new(),
            queue: TimeQueue::new(|e: &Event| e.t),
            scratch: Scratch::default(),
            permute_bytes: 0,
            first_pass_bytes: 0,
            advances: 0,
            rc_table: Vec::new(),
            recent: HashMap::new(),
            link: Vec::new(),
            n_real: 0,
            rot: (0.0, 1.0),
            image_margin: 0.0,
            images_sorted: false,
            trace: None,
            outcomes: Vec::new(),
            batch_counts: [0; 4],
        }
    }

    /// The kick of particle `i` at an event from velocity and spin `before` to `after` (its
    /// temperature unchanged); an image's (in a `sector`) turned back onto its original,
    /// whose id it has.
    fn kick(
        &self,
        species: &crate::species::SpeciesTable,
        p: &Particles,
        i: usize,
        before: (Vec3, Vec3),
        after: (Vec3, Vec3),
    ) -> Kick {
        let sp = species.get(p.species[i]);
        let mut k = Kick::new(p.id.get(i), before, after, sp.inertia / sp.mass);
        if !self.link.is_empty() && self.meta[i].ghost {
            k.dv = images::rotate_x(k.dv, (-self.rot.0, self.rot.1));
        }
        k
    }

    /// From now on, records each step's processed events with their particles' reaches
    /// ([`super::regions`]), for the study of a decomposition; [`Dem::take_events`] takes
    /// them. Recording changes no result.
    pub fn record_events(&mut self) {
        self.trace.get_or_insert_default();
    }

    /// The last step's speculative batches (docs/theory.md section 13): batches of two
    /// events or more, the events the batches took, the events kept, and the events done
    /// again on one thread because a particle left its cell; zeros where the step ran its
    /// events one by one.
    pub fn batch_counts(&self) -> [usize; 4] {
        self.batch_counts
    }

    /// The steps recorded since [`Dem::record_events`] or the last call (recording goes on).
    pub fn take_events(&mut self) -> Vec<StepTrace> {
        self.trace
            .as_mut()
            .map(|r| std::mem::take(&mut r.steps))
            .unwrap_or_default()
    }

    /// The reach of particle `i` (m): its home cell grown by half a cell, in the big grid
    /// for a big particle.
    fn reach(&self, i: usize) -> Reach {
        let big = self.meta[i].big;
        let (grid, home) = if big {
            (&self.big_grid, self.big_home[i])
        } else {
            (&self.grid, self.home[i])
        };
        let c = grid.decode(home as usize);
        let w = Vec3::from(grid.width);
        let corner = self.origin + Vec3::from_fn(|k, _| c[k] as f64 * w[k]);
        Reach {
            lo: corner - 0.5 * w,
            hi: corner + 1.5 * w,
            big,
        }
    }

    /// Records the event `ev` of the step where recording is on, with who queued it; the
    /// events it queues are then its own.
    fn trace_event(&mut self, ev: &Event) {
        if self.trace.is_none() {
            return;
        }
        let e = TracedEvent {
            t: ev.t,
            a: self.reach(ev.i as usize),
            b: (ev.j < FACE).then(|| self.reach(ev.j as usize)),
            creator: None,
            cost: [0.0; 3],
        };
        let big_width = self.big_grid.width;
        let Some(rec) = self.trace.as_deref_mut() else {
            return;
        };
        let creator = rec.births.get(&(ev.t.to_bits(), ev.i, ev.j)).copied();
        if let Some(step) = rec.steps.last_mut() {
            rec.current = Some(step.events.len() as u32);
            rec.push_ns = 0.0;
            step.events.push(TracedEvent { creator, ..e });
            // the big grid may have grown in the step
            for (w, b) in step.big_cell.iter_mut().zip(big_width) {
                *w = w.max(b);
            }
        }
    }

    /// Records the costs (ns) of the event in progress: its update (the collision or hit
    /// and the re-integrations) and its predictions, whose queueing is counted apart.
    fn trace_cost(&mut self, update_ns: f64, predict_ns: f64) {
        if let Some(rec) = self.trace.as_deref_mut()
            && let Some(e) = rec.steps.last_mut().and_then(|s| s.events.last_mut())
        {
            e.cost = [
                update_ns as f32,
                (predict_ns - rec.push_ns) as f32,
                rec.push_ns as f32,
            ];
        }
    }

    /// Records the costs of the event in progress from its start `clock` and the end of
    /// its update `updated` (both `None` where nothing is recorded).
    fn trace_costs(
        &mut self,
        clock: Option<std::time::Instant>,
        updated: Option<std::time::Duration>,
    ) {
        if let (Some(c), Some(u)) = (clock, updated) {
            let (u, all) = (u.as_secs_f64(), c.elapsed().as_secs_f64());
            self.trace_cost(u * 1e9, (all - u) * 1e9);
        }
    }

    /// Queues the events `found`, remembering who queued them where recording is on.
    fn queue_found(&mut self, found: &[Event]) {
        let Some(rec) = self.trace.as_deref_mut() else {
            self.queue.extend_from(found);
            return;
        };
        let clock = std::time::Instant::now();
        self.queue.extend_from(found);
        rec.push_ns += clock.elapsed().as_secs_f64() * 1e9;
        if let Some(k) = rec.current {
            for e in found {
                rec.births.insert((e.t.to_bits(), e.i, e.j), k);
            }
        }
    }

    /// Contact radius of particle `i`: its radius times sqrt(F).
    #[inline(always)]
    fn contact_radius(&self, p: &Particles, i: usize) -> f64 {
        contact_radius(&self.rc_table, p, i)
    }

    /// One step of the DEM. In a domain periodic under rotation (a `sector`) the rotated
    /// images of the particles near its lower side plane are appended for the step and
    /// removed at its end ([`Dem::add_images`]).
    pub fn step(
        &mut self,
        ctx: &mut StepCtx<'_>,
        p: &mut Particles,
        paths: &mut StepPaths,
    ) -> Result<(), RunError> {
        self.add_images(ctx, p, paths);
        let r = self.step_store(ctx, p, paths);
        self.remove_images(p, paths);
        r
    }

    /// One step over the store as it is (images included).
    fn step_store(
        &mut self,
        ctx: &mut StepCtx<'_>,
        p: &mut Particles,
        paths: &mut StepPaths,
    ) -> Result<(), RunError> {
        let n = p.len();
        if n == 0 {
            return Ok(());
        }
        let clock = std::time::Instant::now();
        self.advances = 0;
        self.batch_counts = [0; 4];
        let dt = ctx.dt;
        let mut bounds = ctx.domain.bounds();
        let imaged = !self.link.is_empty();
        if imaged {
            // the images lie beyond the upper side plane, partly outside the domain's box
            for k in 1..3 {
                bounds.min[k] -= self.image_margin;
                bounds.max[k] += self.image_margin;
            }
        }
        let size = bounds.size();
        let periods = ctx.domain.periods();
        let geom = StepGeom {
            dt,
            period: std::array::from_fn(|k| periods[k].unwrap_or(0.0)),
            periodic: periods.map(|x| x.is_some()),
        };
        self.origin = bounds.min;
        self.top = bounds.max;
        // reflecting faces are planes of the box: in a sector only its x faces (its
        // outer cylinder reflects at the step end, in the domain)
        self.reflect = std::array::from_fn(|k| {
            [false, true].map(|upper| {
                ctx.domain.boundary(k, upper) == Boundary::Reflect
                    && (k == 0 || ctx.domain.rotational_period().is_none())
            })
        });

        // 1. boxes of the paths and the cell size
        let max_extent = self.path_boxes(ctx, p, paths, &geom, &size)?;
        let t_box = clock.elapsed().as_secs_f64();
        Work::add(&ctx.env.work.cell_list_builds, 1);
        // home cells (big particles after every cell), the store sorted by them
        self.sort_by_home(ctx, p, paths, (&size, &geom), (imaged, max_extent));
        let t_setup = clock.elapsed().as_secs_f64();
        if self.trace.is_some() {
            let bigs = (0..n).filter(|&i| self.meta[i].big).map(|i| self.reach(i));
            let step = StepTrace {
                origin: self.origin,
                length: self.grid.length,
                periodic: self.grid.periodic,
                cell: self.grid.width,
                big_cell: self.big_grid.width,
                bigs: bigs.collect(),
                events: Vec::new(),
                seconds: [0.0; 2],
            };
            let rec = self.trace.get_or_insert_default();
            rec.steps.push(step);
            rec.births.clear();
            rec.current = None;
        }
        // 2. initial predictions: every pair once
        // buckets of about 20 events at phi = 0.05 (0.3 events a particle)
        self.queue.reset(ctx.dt, (n / 64).clamp(1, 1 << 20));
        // particles can hit something other than each other: the obstacle or a reflecting
        // face of the domain
        let bounded = ctx.obstacle.is_some() || self.reflect.iter().flatten().any(|&r| r);
        let threads = rayon::current_num_threads();
        let mut tests = 0usize;
        if threads > 1 && n >= PARALLEL_MIN {
            tests = self.first_pass_parallel(ctx, p, paths, &geom, bounded, threads);
        } else {
            self.first_pass_bytes = 0;
            for i in 0..n {
                tests += self.predict(p, paths, &geom, i, 0.0, Partners::Half);
            }
            if bounded {
                for i in 0..n {
                    self.predict_bounds(ctx, p, paths, i, 0.0);
                }
            }
        }

        let initial_tests = tests;
        let t_initial = clock.elapsed().as_secs_f64();
        // 3. events
        let (tests, events, popped) =
            self.events(ctx, p, paths, &geom, (bounded, imaged), tests)?;
        self.add_work(ctx, tests, popped);
        if let Some(step) = self.trace.as_mut().and_then(|r| r.steps.last_mut()) {
            step.seconds = [t_initial, clock.elapsed().as_secs_f64() - t_initial];
        }
        if std::env::var_os("DUSTY_DEM_DEBUG").is_some() {
            eprintln!(
                "dem step {}: boxes and grid {:.1}, sort and permute {:.1}, set-up {:.1} ms, predictions {:.1} ms, events {:.1} ms; n {n}, bigs {} (start {}), grid {:?} w {:.3e}, big grid {:?} w {:.3e}, tests {initial_tests} + {}, events {events}, popped {popped}, queue capacity {}, speculative batches {:?} (batches, events taken, kept, done again)",
                ctx.step,
                1e3 * t_box,
                1e3 * (t_setup - t_box),
                1e3 * t_setup,
                1e3 * (t_initial - t_setup),
                1e3 * (clock.elapsed().as_secs_f64() - t_initial),
                self.bigs,
                n - self.cell_start[self.grid.count()] as usize,
                self.grid.n,
                self.grid.width[0],
                self.big_grid.n,
                self.big_grid.width[0],
                tests - initial_tests,
                self.queue.memory_bytes() / size_of::<Event>(),
                self.batch_counts
            );
        }
        if self.params.tc > 0.0 {
            for i in 0..n {
                if self.last[i] > f64::NEG_INFINITY {
                    self.recent.insert(p.id.get(i), self.last[i]);
                }
            }
        }
        Ok(())
    }

    /// Phase 1 of a step: the boxes of the paths (grown by the contact radius), the check
    /// that none spans half a period, and the grid (kept from the last step where its
    /// cells still fit). Returns the largest box extent (m).
    fn path_boxes(
        &mut self,
        ctx: &StepCtx<'_>,
        p: &Particles,
        paths: &StepPaths,
        geom: &StepGeom,
        size: &Vec3,
    ) -> Result<f64, RunError> {
        let n = p.len();
        let dt = ctx.dt;
        let scale = self.params.factor.sqrt();
        self.rc_table = ctx.env.species.iter().map(|s| s.radius * scale).collect();
        self.bx.resize(n, Box32::default());
        self.extents.resize(n, 0.0);
        {
            use rayon::prelude::*;
            let (rc_table, origin) = (&self.rc_table, &self.origin);
            self.bx
                .par_iter_mut()
                .zip(self.extents.par_iter_mut())
                .enumerate()
                .with_min_len(PARALLEL_MIN)
                .for_each(|(i, (b, e))| {
                    let rc = contact_radius(rc_table, p, i);
                    let (lo, hi) = path_box(&paths.segments[i], dt, rc);
                    *b = Box32::new(&lo, &hi, origin);
                    *e = (hi - lo).max();
                });
        }
        let max_extent = self.extents.iter().copied().fold(0.0, f64::max);
        for k in 0..3 {
            if geom.periodic[k] && max_extent >= 0.5 * geom.period[k] {
                let d = 2.0 * self.rc_table.iter().copied().fold(0.0, f64::max);
                return Err(too_long(
                    max_extent,
                    d,
                    geom.period[k],
                    k,
                    self.params.factor,
                    dt,
                ));
            }
        }
        let h = self.sizing.cell_size(&mut self.extents[..n]);
        let grid = BroadPhaseGrid::new(size, geom.periodic, h.max(f64::MIN_POSITIVE), 8 * n + 512);
        // the last step's grid is kept while its cells are wide enough and at most 20 %
        // wider than the new ones: the store, sorted by its cells, then needs only a
        // local reordering (a new cell count per axis renumbers every cell, and the
        // reordering of 1e6 particles went from about 40 to 125 ns a particle)
        let keep = self.grid.n != grid.n
            && self.grid.length == grid.length
            && self.grid.periodic == grid.periodic
            && self.grid.count() <= 8 * n + 512
            && (0..3).all(|k| self.grid.width[k] >= h && self.grid.width[k] <= 1.2 * grid.width[k]);
        if !keep {
            self.grid = grid;
        }
        Ok(max_extent)
    }

    /// The store (and the paths, boxes and homes) sorted by home cell, big particles
    /// after every cell; each particle's path state, the images' links, the big grid and
    /// the TC model's last collision times.
    fn sort_by_home(
        &mut self,
        ctx: &StepCtx<'_>,
        p: &mut Particles,
        paths: &mut StepPaths,
        (size, geom): (&Vec3, &StepGeom),
        (imaged, max_extent): (bool, f64),
    ) {
        let n = p.len();
        // counting sort
        let cells = self.grid.count();
        self.keys.clear();
        {
            use rayon::prelude::*;
            let grid = &self.grid;
            self.keys
                .par_extend(self.bx.par_iter().with_min_len(PARALLEL_MIN).map(
                    |b| match grid.home(b) {
                        Some(cc) => grid.index(cc) as u32,
                        None => cells as u32,
                    },
                ));
        }
        self.cell_start.clear();
        self.cell_start.resize(cells + 2, 0);
        for &k in &self.keys {
            self.cell_start[k as usize + 1] += 1;
        }
        for c in 0..=cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.order.resize(n, 0);
        {
            // cell_start[c] serves as the next free slot of cell c, then is restored
            for (i, &k) in self.keys.iter().enumerate() {
                let slot = &mut self.cell_start[k as usize];
                self.order[*slot as usize] = i as u32;
                *slot += 1;
            }
            for c in (1..=cells + 1).rev() {
                self.cell_start[c] = self.cell_start[c - 1];
            }
            self.cell_start[0] = 0;
        }
        // the store was sorted by cell last step: the reordering is nearly local, and
        // streams through each field (1e6 particles: 125 ns a particle by cycles)
        let chunks = rayon::current_num_threads().max(1);
        let window = local_window(&self.order, size_of::<Segment>(), chunks);
        let reads = RingReads::new(&self.order, window, chunks);
        p.permute_local_with(&self.order, &reads);
        permute_ring_with(&mut paths.segments, &self.order, &reads);
        permute_ring_with(&mut paths.omega0, &self.order, &reads);
        permute_ring_with(&mut paths.temp0, &self.order, &reads);
        permute_ring_with(&mut self.bx, &self.order, &reads);
        permute_ring_with(&mut self.keys, &self.order, &reads);
        // the peak of the reordering: the rings and gathered reads of the widest field
        let side = reads.len();
        self.permute_bytes = permute_ring_bytes(window, side, size_of::<Segment>(), chunks)
            .max(p.permute_local_bytes(window, side, chunks));
        // per-particle state
        let n_real = self.n_real;
        self.meta.clear();
        self.meta
            .extend(self.keys.iter().zip(&self.order).map(|(&k, &o)| PathState {
                t0: 0.0,
                count: 0,
                big: k as usize == cells,
                ghost: imaged && o as usize >= n_real,
            }));
        if imaged {
            // the links to the new indices
            let mut inv = vec![0u32; n];
            for (k, &o) in self.order.iter().enumerate() {
                inv[o as usize] = k as u32;
            }
            let old = std::mem::take(&mut self.link);
            self.link = self
                .order
                .iter()
                .map(|&o| match old[o as usize] {
                    NONE => NONE,
                    l => inv[l as usize],
                })
                .collect();
        }
        self.images_sorted = true;
        self.home.clear();
        self.home.extend_from_slice(&self.keys);
        self.bigs = n - self.cell_start[cells] as usize;
        let w_min = self
            .grid
            .width
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        self.build_big_grid(size, geom.periodic, max_extent.max(w_min));
        if self.params.tc > 0.0 {
            self.last.clear();
            let now = ctx.time;
            let tc = self.params.tc;
            self.recent.retain(|_, t| now - *t < tc);
            self.last.extend(
                p.id.iter()
                    .map(|id| self.recent.get(&id).copied().unwrap_or(f64::NEG_INFINITY)),
            );
        }
    }

    /// Phase 3 of a step: the events in time order, each applied and its particles'
    /// next events predicted, until the queue is empty (on several threads in speculative
    /// batches where [`Dem::batches_allowed`], the same bits). Returns the pair tests (from
    /// `tests` on), the events applied and the events popped.
    fn events(
        &mut self,
        ctx: &mut StepCtx<'_>,
        p: &mut Particles,
        paths: &mut StepPaths,
        geom: &StepGeom,
        (bounded, imaged): (bool, bool),
        mut tests: usize,
    ) -> Result<(usize, u64, usize), RunError> {
        let n = p.len();
        let (cap, per) = self.limits(n);
        if self.batches_allowed(n, imaged) && !ctx.log.keep_kicks {
            return self.events_in_batches(ctx, p, paths, geom, bounded, tests);
        }
        let mut events = 0u64;
        let mut popped = 0usize;
        while let Some(ev) = self.queue.pop() {
            popped += 1;
            if self.stale(&ev) {
                continue;
            }
            events += 1;
            self.trace_event(&ev);
            // (costs measured only where events are recorded)
            let clock = self.trace.is_some().then(std::time::Instant::now);
            // the likely next event's particles, asked of the cache now: events come in
            // time order from anywhere in the box, and each of their particles' fields
            // is a separate miss in a large store
            if let Some(next) = self.queue.peek_current() {
                self.prefetch_particle(p, paths, next.i as usize);
                if next.j < FACE {
                    self.prefetch_particle(p, paths, next.j as usize);
                }
            }
            if events > cap {
                self.add_work(ctx, tests, popped);
                return Err(self.collapse_error(ctx, p, format!("more than {cap} collisions")));
            }
            match self.process(ctx, p, paths, geom, (bounded, imaged), &ev, per, clock) {
                Ok(t) => tests += t,
                Err(()) => {
                    self.add_work(ctx, tests, popped);
                    return Err(self.too_many_of_one(ctx, p));
                }
            }
        }
        Ok((tests, events, popped))
    }

    /// The most events of a step (collapse) and of one particle in a step, for `n`
    /// particles.
    fn limits(&self, n: usize) -> (u64, u32) {
        let cap = (self.params.max_events * n as f64).clamp(1.0, u64::MAX as f64) as u64;
        // and no particle more than max_events of its own (one trapped between two heavy
        // particles closing in can collide millions of times while the rest move freely)
        let per = self.params.max_events.ceil().min(u32::MAX as f64) as u32;
        (cap, per)
    }

    /// Whether `ev` is stale: one of its particles has had an event since it was predicted.
    #[inline(always)]
    fn stale(&self, ev: &Event) -> bool {
        self.meta[ev.i as usize].count != ev.ci
            || (ev.j < FACE && self.meta[ev.j as usize].count != ev.cj)
    }

    /// Processes the valid event `ev` at its time: the hit or the collision, then the new
    /// predictions of its particles; returns the pair tests made, or `Err` where one of its
    /// particles has had more than `per` events this step. `clock`: the event's start where
    /// events are recorded.
    #[allow(clippy::too_many_arguments)]
    fn process(
        &mut self,
        ctx: &mut StepCtx<'_>,
        p: &mut Particles,
        paths: &mut StepPaths,
        geom: &StepGeom,
        (bounded, imaged): (bool, bool),
        ev: &Event,
        per: u32,
        clock: Option<std::time::Instant>,
    ) -> Result<usize, ()> {
        let i = ev.i as usize;
        let mut tests = 0;
        // a hit on the obstacle or a face
        if ev.j >= FACE {
            if ev.j == WALL {
                self.hit_wall(ctx, p, paths, i, ev.t);
            } else {
                let code = (ev.j - FACE) as usize;
                self.hit_face(ctx, p, paths, i, ev.t, code / 2, code % 2 == 1);
            }
            if self.meta[i].count > per {
                return Err(());
            }
            let updated = clock.map(|c| c.elapsed());
            tests += self.predict(p, paths, geom, i, ev.t, Partners::AllBut(usize::MAX));
            self.predict_bounds(ctx, p, paths, i, ev.t);
            if imaged {
                tests += self.sync_image(ctx, p, paths, geom, i, ev.t, bounded);
            }
            self.trace_costs(clock, updated);
            return Ok(tests);
        }
        let j = ev.j as usize;
        self.collide(ctx, p, paths, geom, i, j, ev.t);
        if self.meta[i].count.max(self.meta[j].count) > per {
            return Err(());
        }
        let updated = clock.map(|c| c.elapsed());
        tests += self.predict(p, paths, geom, i, ev.t, Partners::AllBut(usize::MAX));
        tests += self.predict(p, paths, geom, j, ev.t, Partners::AllBut(i));
        if bounded {
            self.predict_bounds(ctx, p, paths, i, ev.t);
            self.predict_bounds(ctx, p, paths, j, ev.t);
        }
        if imaged {
            tests += self.sync_image(ctx, p, paths, geom, i, ev.t, bounded);
            tests += self.sync_image(ctx, p, paths, geom, j, ev.t, bounded);
        }
        self.trace_costs(clock, updated);
        Ok(tests)
    }

    /// The first pass on several threads: the particles in chunks, each chunk's contacts
    /// (then its hits on the obstacle and faces) found into lists of its own, which are
    /// queued in chunk order, pairs first: the same pushes, in the same order, as the
    /// pass on one thread. Returns the pairs tested.
    fn first_pass_parallel(
        &mut self,
        ctx: &StepCtx<'_>,
        p: &Particles,
        paths: &StepPaths,
        g: &StepGeom,
        bounded: bool,
        threads: usize,
    ) -> usize {
        use rayon::prelude::*;
        let n = p.len();
        let chunk = n.div_ceil(8 * threads).max(PARALLEL_MIN / 4);
        let this = &*self;
        let parts: Vec<(usize, usize, Vec<Event>, Vec<Event>)> = (0..n.div_ceil(chunk))
            .into_par_iter()
            .map_init(Scratch::default, |sc, c| {
                let range = c * chunk..((c + 1) * chunk).min(n);
                sc.found.clear();
                let mut tests = 0;
                for i in range.clone() {
                    tests += this.find(sc, p, paths, g, i, 0.0, Partners::Half);
                }
                let pairs = sc.found.clone();
                let (mut hits, mut queries) = (Vec::new(), 0);
                if bounded {
                    for i in range {
                        queries += this.find_bounds(ctx, p, paths, i, 0.0, &mut hits);
                    }
                }
                (tests, queries, pairs, hits)
            })
            .collect();
        self.first_pass_bytes = parts
            .iter()
            .map(|(_, _, a, b)| (a.capacity() + b.capacity()) * size_of::<Event>())
            .sum();
        let mut tests = 0;
        for (t, _, pairs, _) in &parts {
            tests += t;
            self.queue.extend_from(pairs);
        }
        for (_, queries, _, hits) in &parts {
            Work::add(&ctx.env.work.wall_queries, *queries);
            self.queue.extend_from(hits);
        }
        tests
    }

    /// Adds a step's pair tests, popped events and re-integrations to the work counters.
    fn add_work(&self, ctx: &StepCtx<'_>, tests: usize, popped: usize) {
        let w = &ctx.env.work;
        Work::add(&w.pair_tests, tests);
        Work::add(&w.events, popped);
        Work::add(&w.particle_advances, self.advances);
    }

    /// Asks the cache for what an event of particle `i` reads first: its counter and path
    /// start, box, path, home cell, state and species (a hint only; nothing is read; the
    /// id is read only where a diagnostic keeps the pair event).
    #[inline(always)]
    fn prefetch_particle(&self, p: &Particles, paths: &StepPaths, i: usize) {
        if i >= self.meta.len() {
            return;
        }
        prefetch(self.meta[i..].as_ptr());
        prefetch(self.bx[i..].as_ptr());
        let seg = paths.segments[i..].as_ptr();
        prefetch(seg);
        prefetch((seg as *const u8).wrapping_add(size_of::<Segment>() - 1));
        prefetch(self.home[i..].as_ptr());
        prefetch(p.pos[i..].as_ptr());
        prefetch(p.vel[i..].as_ptr());
        prefetch(p.species[i..].as_ptr());
        for v in [p.omega.get(i), paths.omega0.get(i)].into_iter().flatten() {
            prefetch(v);
        }
        for v in [p.temp.get(i), paths.temp0.get(i)].into_iter().flatten() {
            prefetch(v);
        }
        if self.params.tc > 0.0 {
            prefetch(self.last[i..].as_ptr());
        }
    }

    /// The coarse grid of big particles (cell width at least `w`), with every big particle.
    fn build_big_grid(&mut self, size: &Vec3, periodic: [bool; 3], w: f64) {
        let max_cells = (self.meta.len() / 2).max(4 * self.bigs + 64);
        self.big_grid = BroadPhaseGrid::new(size, periodic, w, max_cells);
        let cells = self.big_grid.count();
        self.big_head.clear();
        self.big_head.resize(cells, NONE);
        self.big_next.clear();
        self.big_next.resize(self.meta.len(), NONE);
        self.big_occupied.clear();
        self.big_occupied.resize(cells.div_ceil(64), 0);
        self.big_home.clear();
        self.big_home.resize(self.meta.len(), u32::MAX);
        for i in 0..self.meta.len() {
            if self.meta[i].big {
                self.insert_big(i);
            }
        }
    }

    fn insert_big(&mut self, i: usize) {
        let b = &self.bx[i];
        let cc: [usize; 3] = std::array::from_fn(|k| self.big_grid.coord(k, b.centre(k)).0);
        let idx = self.big_grid.index(cc);
        self.big_next[i] = self.big_head[idx];
        self.big_head[idx] = i as u32;
        self.big_occupied[idx / 64] |= 1 << (idx % 64);
        self.big_home[i] = idx as u32;
    }

    fn remove_big(&mut self, i: usize) {
        let idx = self.big_home[i] as usize;
        // unlinked from its cell's list (a few particles long)
        let next = self.big_next[i];
        if self.big_head[idx] as usize == i {
            self.big_head[idx] = next;
        } else {
            let mut k = self.big_head[idx];
            while k != NONE {
                let after = self.big_next[k as usize];
                if after as usize == i {
                    self.big_next[k as usize] = next;
                    break;
                }
                k = after;
            }
        }
        self.big_next[i] = NONE;
        if self.big_head[idx] == NONE {
            self.big_occupied[idx / 64] &= !(1 << (idx % 64));
        }
        self.big_home[i] = u32::MAX;
    }

    /// Predicts the contacts of `i` from step time `t` and queues them; returns the number
    /// of pairs tested.
    fn predict(
        &mut self,
        p: &Particles,
        paths: &StepPaths,
        g: &StepGeom,
        i: usize,
        t: f64,
        who: Partners,
    ) -> usize {
        let mut sc = std::mem::take(&mut self.scratch);
        sc.found.clear();
        let tests = self.find(&mut sc, p, paths, g, i, t, who);
        self.queue_found(&sc.found);
        self.scratch = sc;
        tests
    }

    /// The contacts of `i` from step time `t`, added to `sc.found` (nothing else is
    /// written: the first pass finds them on several threads); returns the number of
    /// pairs tested.
    #[allow(clippy::too_many_arguments)]
    fn find(
        &self,
        sc: &mut Scratch,
        p: &Particles,
        paths: &StepPaths,
        g: &StepGeom,
        i: usize,
        t: f64,
        who: Partners,
    ) -> usize {
        let (half, skip) = match who {
            Partners::Half => (true, usize::MAX),
            Partners::AllBut(s) => (false, s),
        };
        let bi = self.bx[i];
        let q = Query {
            i,
            t,
            half,
            skip,
            rci: self.contact_radius(p, i),
            bi,
            box_test: BoxTest::new(g, &bi),
            imaged: !self.link.is_empty(),
        };
        let mut tests = self.find_small(sc, p, paths, g, &q);
        // big partners (in the half pass, small-big pairs are found from the big side)
        if self.bigs > 0 && (!half || self.meta[i].big) {
            tests += self.find_big(&mut sc.found, p, paths, g, &q);
        }
        tests
    }

    /// The event of `q`'s particle with `j` at step time `s`, with both event counters.
    #[inline(always)]
    fn event(&self, q: &Query, s: f64, j: u32) -> Event {
        Event {
            t: s,
            i: q.i as u32,
            j,
            ci: self.meta[q.i].count,
            cj: self.meta[j as usize].count,
        }
    }

    /// The small partners of `q`'s particle: those in the cells that meet its box grown by
    /// half a cell (in the half pass a small particle takes the small ones after it, a big
    /// one all small ones); their contacts added to `sc.found`; the pairs tested.
    #[inline(always)]
    fn find_small(
        &self,
        sc: &mut Scratch,
        p: &Particles,
        paths: &StepPaths,
        g: &StepGeom,
        q: &Query,
    ) -> usize {
        let Query {
            i,
            half,
            skip,
            bi,
            box_test,
            imaged,
            ..
        } = *q;
        let mut tests = 0;
        let found = &mut sc.found;
        let after = half && !self.meta[i].big;
        let [xs, ys] = std::array::from_fn(|k| {
            let hw = 0.5 * self.grid.width[k];
            self.grid
                .span(k, bi.lo[k] as f64 - hw, bi.hi[k] as f64 + hw)
        });
        let [nx, ny] = [self.grid.n[0], self.grid.n[1]];
        let hw = 0.5 * self.grid.width[2];
        let (zr, nr) = self.grid.z_runs(bi.lo[2] as f64 - hw, bi.hi[2] as f64 + hw);
        let nz = self.grid.n[2];
        // the runs of the store to read, their boxes asked of the cache at once (in
        // the event phase they are cold, and read one after another each would stall)
        let runs = &mut sc.runs;
        runs.clear();
        if !half {
            // the cell starts of every column asked of the cache at once (in the event
            // phase they are cold, and the loop below would wait on each in turn; in
            // the first pass they are read in order)
            for x in walk(xs, nx) {
                for y in walk(ys, ny) {
                    let col = self.grid.column(x, y) * nz;
                    for &(z0, z1) in &zr[..nr] {
                        prefetch(self.cell_start[col + z0..].as_ptr());
                        prefetch(self.cell_start[col + z1 + 1..].as_ptr());
                    }
                }
            }
        }
        for x in walk(xs, nx) {
            for y in walk(ys, ny) {
                let col = self.grid.column(x, y) * nz;
                for &(z0, z1) in &zr[..nr] {
                    let a = self.cell_start[col + z0] as usize;
                    let b = self.cell_start[col + z1 + 1] as usize;
                    let a = if after { a.max(i + 1) } else { a };
                    if a < b {
                        // in the first pass the boxes are read in store order, and the
                        // hardware's prefetcher has them
                        if !half {
                            let lo = self.bx[a..b].as_ptr();
                            let hi = self.bx[b - 1..b].as_ptr();
                            let mut q = lo as usize & !63;
                            while q < hi as usize + size_of::<Box32>() {
                                prefetch(q as *const u8);
                                q += 64;
                            }
                        }
                        runs.push((a as u32, b as u32));
                    }
                }
            }
        }
        // the boxes first: most candidates end there, without the loads of their
        // paths or flags; the paths of those left are asked of the cache while the
        // other boxes are tested, and solved after
        let cand = &mut sc.cand;
        // every box of the runs tested without a branch on the outcome (which axis
        // parts a pair is random, and a branch on it was mispredicted about once a
        // test): the candidate is written after the ones found, whose count grows by
        // one where the boxes overlap (the list keeps its longest length, so that it
        // is not refilled each prediction)
        let total: usize = runs.iter().map(|&(a, b)| (b - a) as usize).sum();
        if cand.len() < total {
            cand.resize(total, Candidate::default());
        }
        let mut found_boxes = 0usize;
        for &(a, b) in runs.iter() {
            let run_start = found_boxes;
            let (a, b) = (a as usize, b as usize);
            for (j, bj) in (a..b).zip(&self.bx[a..b]) {
                found_boxes += box_test.test(bj, j as u32, &mut cand[found_boxes]);
            }
            // `i` itself and `skip` are tested with the rest (a comparison a box
            // less) and taken out of the run's few candidates after
            let own = (a..b).contains(&i);
            let skipped = skip != i && (a..b).contains(&skip);
            tests += b - a - own as usize - skipped as usize;
            if own || skipped {
                let mut kept = run_start;
                for r in run_start..found_boxes {
                    let j = cand[r].j as usize;
                    cand[kept] = cand[r];
                    kept += (j != i && j != skip) as usize;
                }
                found_boxes = kept;
            }
            // the paths of the run's candidates asked of the cache while the other
            // runs are tested
            for c in &cand[run_start..found_boxes] {
                let j = c.j as usize;
                let seg = paths.segments[j..].as_ptr();
                prefetch(seg);
                prefetch((seg as *const u8).wrapping_add(size_of::<Segment>() - 1));
                prefetch(self.meta[j..].as_ptr());
            }
        }
        for c in &cand[..found_boxes] {
            let (j, image) = (c.j as usize, c.image);
            if self.meta[j].big || (imaged && self.unpaired(i, j)) {
                continue;
            }
            if let Some(s) = self.contact(p, paths, g, q, j, image) {
                found.push(self.event(q, s, j as u32));
            }
        }
        tests
    }

    /// The big partners of `q`'s particle, in the big cells that meet its box grown by
    /// half a big cell; their contacts added to `found`; the pairs tested.
    #[inline(always)]
    fn find_big(
        &self,
        found: &mut Vec<Event>,
        p: &Particles,
        paths: &StepPaths,
        g: &StepGeom,
        q: &Query,
    ) -> usize {
        let (i, half, skip, imaged) = (q.i, q.half, q.skip, q.imaged);
        let (bi, box_test) = (&q.bi, &q.box_test);
        let mut tests = 0;
        let g3 = &self.big_grid;
        let spans: [(usize, usize); 3] = std::array::from_fn(|k| {
            let hw = 0.5 * g3.width[k];
            g3.span(k, bi.lo[k] as f64 - hw, bi.hi[k] as f64 + hw)
        });
        for x in walk(spans[0], g3.n[0]) {
            for y in walk(spans[1], g3.n[1]) {
                for z in walk(spans[2], g3.n[2]) {
                    let c = g3.index([x, y, z]);
                    if self.big_occupied[c / 64] & (1 << (c % 64)) == 0 {
                        continue;
                    }
                    let mut next = self.big_head[c];
                    while next != NONE {
                        let j = next as usize;
                        next = self.big_next[j];
                        if j == i || j == skip || (half && j < i) {
                            continue;
                        }
                        if imaged && self.unpaired(i, j) {
                            continue;
                        }
                        tests += 1;
                        let mut big = Candidate::default();
                        if box_test.test(&self.bx[j], j as u32, &mut big) == 0 {
                            continue;
                        }
                        if let Some(s) = self.contact(p, paths, g, q, j, big.image) {
                            found.push(self.event(q, s, j as u32));
                        }
                    }
                }
            }
        }
        tests
    }

    /// The contact time of `q`'s particle i and `j` after `q`'s step time t, given the
    /// periodic `image` of `j` whose box overlaps that of i.
    #[inline(always)]
    fn contact(
        &self,
        p: &Particles,
        paths: &StepPaths,
        g: &StepGeom,
        q: &Query,
        j: usize,
        image: [f32; 3],
    ) -> Option<f64> {
        let (i, rci, t) = (q.i, q.rci, q.t);
        let shift = Vec3::from_fn(|k, _| -(image[k] as f64) * g.period[k]);
        let (si, sj) = (&paths.segments[i], &paths.segments[j]);
        let (ui, uj) = (t - self.meta[i].t0, t - self.meta[j].t0);
        let a0 = sj.position(uj) + shift - si.position(ui);
        let (vi, vj) = (si.velocity(ui), sj.velocity(uj));
        let a1 = vj - vi;
        let a2 = sj.r2 - si.r2;
        let d = rci + self.contact_radius(p, j);
        // an approach slower than 1e-10 of the speeds cannot be resolved by a collision
        let v_eps = 1e-10 * (vi.abs().max() + vj.abs().max());
        self.contact
            .first_contact(a0, a1, a2, d, g.dt - t, v_eps)
            .map(|s| t + s)
    }

    /// The state of particle `i` at step time `t` along its current path: position from
    /// the path (consistent with the contact), velocity, spin and temperature from the
    /// integrator (exact where the path is only a fit).
    fn state_at(
        &self,
        ctx: &StepCtx<'_>,
        p: &Particles,
        paths: &StepPaths,
        i: usize,
        t: f64,
    ) -> (Vec3, Vec3, Vec3, f64) {
        let seg = &paths.segments[i];
        let u = t - self.meta[i].t0;
        let w0 = paths.omega0.get(i).copied().unwrap_or_default();
        let temp0 = paths.temp0.get(i).copied().unwrap_or_default();
        if ctx.env.is_free_flight() {
            return (seg.position(u), seg.velocity(u), w0, temp0);
        }
        let (mut x, mut v, mut w, mut tp) = ([seg.r0], [seg.r1], [w0], [temp0]);
        let batch = BatchMut {
            offset: i,
            pos: &mut x,
            vel: &mut v,
            omega: if paths.omega0.is_empty() {
                &mut []
            } else {
                &mut w
            },
            temp: if paths.temp0.is_empty() {
                &mut []
            } else {
                &mut tp
            },
            species: std::slice::from_ref(&p.species[i]),
        };
        ctx.integrator.advance(&ctx.env, batch, u, None);
        (seg.position(u), v[0], w[0], tp[0])
    }

    /// The collision of `i` and `j` at step time `t`: their states there (j's position in
    /// its image nearest to i), what the pair event does, and the time of the run (s).
    #[allow(clippy::too_many_arguments)]
    fn pair_impact(
        &self,
        ctx: &StepCtx<'_>,
        p: &Particles,
        paths: &StepPaths,
        g: &StepGeom,
        i: usize,
        j: usize,
        t: f64,
    ) -> PairImpact {
        let (xi, vi, wi, ti) = self.state_at(ctx, p, paths, i, t);
        let (mut xj, vj, wj, tj) = self.state_at(ctx, p, paths, j, t);
        // the image of j relative to i, from the box centres (as in `pair`)
        for k in 0..3 {
            if g.periodic[k] {
                let l = g.period[k];
                let d = self.bx[j].centre(k) - self.bx[i].centre(k);
                xj[k] -= l * round(d / l);
            }
        }
        let d = xj - xi;
        let n = d / d.norm();
        let (si, sj) = (
            ctx.env.species.get(p.species[i]),
            ctx.env.species.get(p.species[j]),
        );
        let now = ctx.time + t;
        let elastic = self.params.tc > 0.0
            && (now - self.last[i] < self.params.tc || now - self.last[j] < self.params.tc);
        let mut im = [Impact::pair(n, (vi, wi), (vj, wj), (si, sj), elastic)];
        self.action.pair(&mut im);
        PairImpact {
            x: [xi, xj],
            v: [vi, vj],
            w: [wi, wj],
            temp: [ti, tj],
            n,
            im: im[0],
            now,
            dissipated: p.weight * im[0].dissipated,
        }
    }

    /// The record of the collision `c` of `i` and `j`, for the diagnostics.
    fn pair_event(&self, p: &Particles, c: &PairImpact, i: usize, j: usize) -> PairEvent {
        let g_rel = c.v[0] - c.v[1];
        let speed = g_rel.norm();
        PairEvent {
            time: c.now,
            i,
            j,
            id_i: p.id.get(i),
            id_j: p.id.get(j),
            position: c.x[0] + 0.5 * (c.x[1] - c.x[0]),
            cos_angle: if speed > 0.0 {
                c.n.dot(&g_rel) / speed
            } else {
                1.0
            },
            relative_speed: speed,
            dissipated: c.dissipated,
        }
    }

    /// Collides `i` and `j` at step time `t` and gives both their new paths.
    #[allow(clippy::too_many_arguments)]
    fn collide(
        &mut self,
        ctx: &mut StepCtx<'_>,
        p: &mut Particles,
        paths: &mut StepPaths,
        g: &StepGeom,
        i: usize,
        j: usize,
        t: f64,
    ) {
        let c = self.pair_impact(ctx, p, paths, g, i, j, t);
        // the event is built only where a diagnostic keeps it
        ctx.log
            .pair_with(c.dissipated, || self.pair_event(p, &c, i, j));
        if self.params.tc > 0.0 {
            self.last[i] = c.now;
            self.last[j] = c.now;
        }
        let im = c.im;
        ctx.log
            .kick_with(|| self.kick(ctx.env.species, p, i, (c.v[0], c.w[0]), (im.v1, im.w1)));
        ctx.log
            .kick_with(|| self.kick(ctx.env.species, p, j, (c.v[1], c.w[1]), (im.v2, im.w2)));
        self.restart(ctx, p, paths, i, t, c.x[0], im.v1, im.w1, c.temp[0]);
        self.restart(ctx, p, paths, j, t, c.x[1], im.v2, im.w2, c.temp[1]);
    }

    /// Integrates particle `i` from step time `t` with the given state to the step end:
    /// its end state and its new path.
    #[allow(clippy::too_many_arguments)]
    fn integrate_rest(
        &self,
        ctx: &StepCtx<'_>,
        p: &Particles,
        i: usize,
        t: f64,
        x: Vec3,
        v: Vec3,
        w: Vec3,
        temp: f64,
    ) -> Rest {
        let rest = ctx.dt - t;
        let (mut xa, mut va, mut wa, mut ta) = ([x], [v], [w], [temp]);
        let mut seg = [Segment::default()];
        let batch = BatchMut {
            offset: i,
            pos: &mut xa,
            vel: &mut va,
            omega: if p.omega.is_empty() { &mut [] } else { &mut wa },
            temp: if p.temp.is_empty() { &mut [] } else { &mut ta },
            species: std::slice::from_ref(&p.species[i]),
        };
        ctx.integrator
            .advance(&ctx.env, batch, rest, Some(&mut seg));
        Rest {
            x: xa[0],
            v: va[0],
            w: wa[0],
            temp: ta[0],
            seg: seg[0],
        }
    }

    /// Re-integrates particle `i` from step time `t` with the given state to the step end:
    /// its new path, end state, box and counter.
    #[allow(clippy::too_many_arguments)]
    fn restart(
        &mut self,
        ctx: &StepCtx<'_>,
        p: &mut Particles,
        paths: &mut StepPaths,
        i: usize,
        t: f64,
        x: Vec3,
        v: Vec3,
        w: Vec3,
        temp: f64,
    ) {
        let r = self.integrate_rest(ctx, p, i, t, x, v, w, temp);
        self.advances += 1;
        p.pos[i] = r.x;
        p.vel[i] = r.v;
        if !p.omega.is_empty() {
            p.omega[i] = r.w;
            paths.omega0[i] = w;
        }
        if !p.temp.is_empty() {
            p.temp[i] = r.temp;
            paths.temp0[i] = temp;
        }
        paths.segments[i] = r.seg;
        self.meta[i].t0 = t;
        self.meta[i].count += 1;
        self.rebox(p, i, &r.seg, ctx.dt - t);
    }

    /// The box of particle `i`'s new path `seg` over the `rest` of the step (grown by its
    /// contact radius).
    fn new_box(&self, p: &Particles, i: usize, seg: &Segment, rest: f64) -> Box32 {
        let rc = self.contact_radius(p, i);
        let (lo, hi) = path_box(seg, rest, rc);
        Box32::new(&lo, &hi, &self.origin)
    }

    /// Whether the box `b` of particle `i` keeps its grid's invariant: inside its home cell
    /// grown by half a cell (in the big grid for a big particle).
    fn fits_home(&self, i: usize, b: &Box32) -> bool {
        if self.meta[i].big {
            let cc = self.big_grid.decode(self.big_home[i] as usize);
            self.big_grid.fits(b, cc)
        } else {
            let cc = self.grid.decode(self.home[i] as usize);
            self.grid.fits(b, cc)
        }
    }

    /// The box of particle `i`'s new path `seg` over the `rest` of the step, keeping the
    /// grids' invariants (a box that no longer fits its cell goes to the big grid).
    fn rebox(&mut self, p: &Particles, i: usize, seg: &Segment, rest: f64) {
        let b = self.new_box(p, i, seg, rest);
        self.bx[i] = b;
        if self.fits_home(i, &b) {
            return;
        }
        if self.meta[i].big {
            // keep the big grid's invariant
            self.remove_big(i);
        } else {
            self.meta[i].big = true;
            self.bigs += 1;
        }
        if !self.ensure_big_width(i) {
            self.insert_big(i);
        }
    }

    /// Grows (rebuilds, with every big particle) the big grid if the box of `i` is wider
    /// than its cells or the grid is too fine for the number of big particles; true if it
    /// was rebuilt.
    fn ensure_big_width(&mut self, i: usize) -> bool {
        let ext = self.bx[i].extent();
        if (0..3).all(|k| ext <= self.big_grid.width[k]) {
            return false;
        }
        let size = Vec3::from(self.big_grid.length);
        let periodic = self.big_grid.periodic;
        let w_min = self
            .big_grid
            .width
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        self.build_big_grid(&size, periodic, (1.5 * ext).max(w_min));
        true
    }

    /// The error for a particle with more than `max_events` collisions in a step.
    fn too_many_of_one(&self, ctx: &StepCtx<'_>, p: &Particles) -> RunError {
        self.collapse_error(
            ctx,
            p,
            format!(
                "a particle with more than max_events = {} collisions",
                crate::units::shown(self.params.max_events)
            ),
        )
    }

    /// The error for too many collisions in a step (`what`: how many).
    fn collapse_error(&self, ctx: &StepCtx<'_>, p: &Particles, what: String) -> RunError {
        let mut worst: Vec<(u32, u64)> = (0..p.len())
            .map(|i| (self.meta[i].count, p.id.get(i)))
            .collect();
        worst.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
        let list: Vec<String> = worst
            .iter()
            .take(5)
            .map(|(c, id)| format!("id {id} ({c} collisions)"))
            .collect();
        RunError::new(format!(
            "{what} in step {} (t = {:e} s): inelastic collapse, particles of very different \
             masses pressing a light one between them, or a far too long step; most \
             collisions: {}. Set `tc` (the TC model, e.g. a tenth of the \
             step) in [collisions], shorten dt, or raise `max_events` if the step really needs them",
            ctx.step,
            ctx.time,
            list.join(", ")
        ))
    }
}

/// The first s in [u, end] where g(s) = a s^2 + b s + c (the distance from a face, > 0
/// inside) falls through zero, or u itself where g(u) <= 0 and g is falling there (a
/// centre on or past the face moving outwards; one just reflected there moves inwards,
/// and only a path curving back out meets the face again). The roots by the stable form
/// q = -(b + sign(b) sqrt(b^2 - 4 a c)) / 2, s = q / a and c / q.
fn first_exit(a: f64, b: f64, c: f64, u: f64, end: f64) -> Option<f64> {
    let g = |s: f64| (a * s + b) * s + c;
    let slope = |s: f64| 2.0 * a * s + b;
    if g(u) <= 0.0 && slope(u) < 0.0 {
        return Some(u);
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return None;
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    let roots = [
        if a != 0.0 { q / a } else { f64::NAN },
        if q != 0.0 { c / q } else { f64::NAN },
    ];
    roots
        .into_iter()
        .filter(|&s| s > u && s <= end && slope(s) < 0.0)
        .min_by(f64::total_cmp)
}

/// The error for a path box (`extent`, m) of at least half the period `l` (m) along axis
/// `k`: the contact distance `d` (m) alone, from the probe factor, or the step's travel.
fn too_long(extent: f64, d: f64, l: f64, k: usize, factor: f64, dt: f64) -> RunError {
    let axis = ["x", "y", "z"][k];
    if d >= 0.5 * l {
        let f_max = factor * (0.5 * l / d).powi(2);
        return RunError::new(format!(
            "the contact distance 2 r sqrt(F) = {d:e} m (probe factor F = {factor}) is at least \
             half the period {l:e} m of the box along {axis}: a particle would touch its own \
             image; lower the factor below {f_max:.3e} or enlarge the box"
        ));
    }
    let dt_max = dt * (0.5 * l - d) / (extent - d);
    RunError::new(format!(
        "the step is too long for the periodic box: a particle's path over one step plus its \
         contact diameter spans {extent:e} m, at least half the period {l:e} m along {axis}; \
         shorten dt below about {dt_max:.3e} s or enlarge the box"
    ))
}

/// The DEM as the collision detector of `dem_exact` and `dem_probe`.
impl<C: ContactPrediction + 'static, B: CellSizing + 'static, E: EventAction + 'static>
    CollisionDetector for Dem<C, B, E>
{
    /// The state carried between steps: the TC model's last collision time per id
    /// (sorted by id), and the cell grid the step kept (cells per axis, box edges, periodic
    /// axes), so that a resumed run makes the same grid choices and does the same work.
    fn save_state(&self) -> serde_json::Value {
        let mut recent: Vec<(u64, f64)> = self.recent.iter().map(|(&k, &v)| (k, v)).collect();
        recent.sort_by_key(|r| r.0);
        let g = &self.grid;
        serde_json::json!({
            "recent": recent,
            "grid": { "n": g.n, "length": g.length, "periodic": g.periodic },
        })
    }

    /// Restores [`save_state`](CollisionDetector::save_state).
    fn load_state(&mut self, state: &serde_json::Value) -> Result<(), StateError> {
        let bad = |e: serde_json::Error| StateError::new("DEM", e.to_string());
        let recent: Vec<(u64, f64)> =
            serde_json::from_value(state["recent"].clone()).map_err(bad)?;
        let g = &state["grid"];
        let n: [usize; 3] = serde_json::from_value(g["n"].clone()).map_err(bad)?;
        let length: [f64; 3] = serde_json::from_value(g["length"].clone()).map_err(bad)?;
        let periodic: [bool; 3] = serde_json::from_value(g["periodic"].clone()).map_err(bad)?;
        self.recent = recent.into_iter().collect();
        // no grid yet (no step with particles): the default
        if n == [0; 3] {
            return Ok(());
        }
        if n.iter().any(|&c| c == 0 || c > 1 << 16) || length.iter().any(|l| l.is_nan() || *l < 0.0)
        {
            return Err(StateError::new(
                "DEM",
                format!("a grid of {n:?} cells over {length:?} m"),
            ));
        }
        self.grid = BroadPhaseGrid::with_counts(length, periodic, n);
        Ok(())
    }

    /// The paths (contacts are found in time), its own wall hits (in the event queue),
    /// and spins where the model has friction.
    fn needs(&self) -> DetectorNeeds {
        DetectorNeeds {
            segments: true,
            walls: true,
            spin: self.action.uses_spin(),
        }
    }

    fn weight(&self) -> f64 {
        self.params.factor
    }

    fn contact_scale(&self) -> f64 {
        self.params.factor.sqrt()
    }

    /// Bytes of working memory held (capacities).
    fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.meta.capacity() * size_of::<PathState>()
            + self.bx.capacity() * size_of::<Box32>()
            + self.home.capacity() * 4
            + self.big_home.capacity() * 4
            + self.last.capacity() * 8
            + self.cell_start.capacity() * 4
            + self.big_next.capacity() * 4
            + self.big_head.capacity() * 4
            + self.big_occupied.capacity() * 8
            + self.keys.capacity() * 4
            + self.order.capacity() * 4
            + self.extents.capacity() * 8
            + self.queue.memory_bytes()
            + self.scratch.found.capacity() * size_of::<Event>()
            + self.scratch.runs.capacity() * 8
            + self.scratch.cand.capacity() * size_of::<Candidate>()
            + self.recent.capacity() * 24
            + self.link.capacity() * 4
    }

    /// The most bytes of the last step's transient buffers: the reordering's (the rings,
    /// one a thread, and gathered reads of the widest field) or the lists of a parallel
    /// first pass, whichever is larger (they are not held at once).
    fn transient_bytes(&self) -> usize {
        self.permute_bytes.max(self.first_pass_bytes)
    }

    fn resolve(
        &mut self,
        ctx: &mut StepCtx<'_>,
        particles: &mut Particles,
        paths: &mut StepPaths,
    ) -> Result<(), RunError> {
        self.step(ctx, particles, paths)
    }
}

#[cfg(test)]
mod tests;
