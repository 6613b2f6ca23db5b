//! The NTC DSMC engine (Bird 1994; SPARTA's `collide.cpp`): after advection, the domain
//! is cut into cells and the pairs of each cell undergo statistical collision trials.
//!
//! Per cell m, per step, with N particles, volume V and weight F:
//!
//! - attempts = 0.5 N (N - 1) F (sigma g)_max dt / V + the fraction carried from the last
//!   step in that cell (or, with `remainder = "random"`, plus U(0, 1)), rounded down;
//! - the attempts run through the plug points (see "The trials" below): a pair
//!   is picked ([`PairSelection`], uniform by default), its sigma g computed by the
//!   [`CrossSection`] (the hard sphere's pi (r_i + r_j)^2 |v_i - v_j|: the paper's
//!   (r_i - r_j) is a typo), (sigma g)_max raised to it if larger and the attempt
//!   accepted with probability sigma g / (sigma g)_max ([`Acceptance`], NTC's by
//!   default);
//! - an accepted pair gets its normal n from the sampler and collides through the
//!   collision model, if it approaches along n (n.(v_j - v_i) < 0).
//!
//! # The trials
//!
//! Each plug point is called with a batch of a cell's attempts whose pairs share no
//! particle (so each attempt still sees the velocities left by every earlier collision of
//! its cell, as in Bird's one-by-one loop); the pairs and acceptance draw from the
//! cell's trial stream, the normals from its normal stream, both in attempt order: see
//! `ntc/trials.rs`.
//!
//! V is the part of the cell outside the obstacle (`Obstacle::fluid_fraction`, computed
//! once): a cell the body cuts holds its particles in that part only, and taking the whole
//! cell would lower the collision rate next to the wall, where the reflected and incoming
//! streams meet. In a `sector` domain the cells tile its bounding box and V is also
//! scaled by the part of the cell inside the wedge (`Domain::cell_fraction`; the product
//! of the two fractions, for the few cells both cut). Without an obstacle, in a box
//! domain, every cell has the full volume and nothing is stored.
//!
//! (sigma g)_max and the carried fraction are kept per cell across steps; a cell with
//! fewer than two particles is skipped and keeps them. A cell's (sigma g)_max starts at
//! the cross-section's bound for radius r_max and twice the largest speed in it
//! ([`CrossSection::bound`]; for hard spheres pi (2 r_max)^2 2 |v|_max), and
//! its carried fraction at U(0, 1): then the number of attempts up to any step has exactly
//! the expected mean (starting the carry at 0 would lose half an attempt per cell on
//! average, a bias of several per cent where cells see few attempts in a run).
//!
//! Performance by design: a stable counting sort of particle indices by cell each step
//! (parallel over a fixed number of particle chunks, so that the order is the same for any
//! thread count; the cells of four particles at a time with AVX2 where the processor has
//! it, [`CellGrid::cells`], computed once for the counting and the scattering pass and
//! kept in a transient 4 bytes a particle), cells processed in parallel in fixed blocks,
//! one random stream per (step, cell). Every `sort_every` steps (default 8) the store
//! itself is reordered by cell, so that a cell's particles are neighbours in memory (a
//! streaming pass per field with a ring, `Particles::permute_local`, whose size
//! `reorder::window_for` picks from the moves themselves, counted by the sort). The
//! reordering takes at most `reorder_memory` (default 5) bytes a particle beyond the
//! store: a small store is reordered sooner, the first sort of a store filled at random
//! goes along the permutation's cycles, and each field is split into as many ranges done
//! in parallel (a ring each) as the threads and the budget allow. On several threads, the
//! fields the trials do not touch (the positions, where the sampler ignores the
//! separation, the ids, ...) are reordered while the trials run on the store as it was
//! sorted, through the sorted indices, and the velocities after them
//! (`Particles::permute_local_beside`; kept pair events get their places, ids and
//! positions from the reordered store afterwards: the same bits as reordering first, on
//! one thread).
//!
//! Between reorderings, the particles that moved in from other cells lie elsewhere in
//! memory: while a cell's trials run, the velocities of the particles PREFETCH cells
//! ahead are asked of the cache, and only what a trial needs is loaded: no positions when
//! the sampler ignores the separation ([`NormalSampler::uses_separation`]) and no pair
//! event is kept, no species index with one species. Memory: the store plus 4 bytes per
//! particle and about 36 bytes per cell (44 with an obstacle); while the store is
//! reordered, a ring per range of the field being reordered and its gathered reads
//! ([`Dsmc::transient_bytes`]). docs/performance.md has the measurements behind these
//! choices.

mod grid;
mod trials;

pub use grid::CellGrid;
pub use trials::{Acceptance, BATCH, Majorant, PairSelection, UniformPairs};

use crate::Vec3;
use crate::error::RunError;
use crate::error::StateError;
use crate::events::EventLog;
use crate::math::Aabb;
use crate::particles::{Fields, Particles};
use crate::plugin::{
    CollisionDetector, CollisionModel, CrossSection, DetectorNeeds, NormalSampler, StepCtx,
    StepPaths,
};
use crate::reorder::{
    MoveHistogram, NO_MOVES, add_moves, count_move, far_count, side_count, window_for,
};
use crate::rng::{Purpose, stream};
use crate::work::Work;
use rand::RngExt;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use trials::{Columns, PREFETCH, Scratch, Trials, min_image};

/// What to do with the fractional part of a cell's attempt count.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Remainder {
    /// Carry it to the next step in that cell (Bird's NTC).
    #[default]
    Carry,
    /// Add U(0, 1) and round down.
    Random,
}

/// The default of [`Dsmc::max_attempts`]: collision attempts per particle of a cell in one
/// step.
pub const MAX_ATTEMPTS: f64 = 1000.0;

/// Particle chunks of the counting sort (fixed: the sort's result does not depend on it).
const SORT_CHUNKS: usize = 4;
/// The most working memory of a reordering of the store (bytes a particle, beyond the
/// store and the engine's 4-byte order and cell state): the rings of as many ranges of a
/// field at once as fit, and their gathered reads (`Particles::permute_local`). The
/// store is reordered sooner than `sort_every` steps where one field would need more (a
/// small store, whose particles cross a larger share of it between reorderings), and by its
/// cycles, with no memory but slowly, where it still would (the first sort of a store
/// filled at random). 5 bytes keep a store of one species at 64 bytes a particle; the
/// case key `reorder_memory` sets another ([`Dsmc::reorder_bytes`]).
pub const REORDER_BYTES: f64 = 5.0;
/// Cells per parallel block of collision trials.
const CELL_BLOCK: usize = 256;

/// A slice that parallel tasks write at disjoint indices.
pub(crate) struct Disjoint<T> {
    ptr: *mut T,
    len: usize,
}

unsafe impl<T: Send> Send for Disjoint<T> {}
unsafe impl<T: Send> Sync for Disjoint<T> {}

impl<T> Disjoint<T> {
    fn new(v: &mut [T]) -> Self {
        Self {
            ptr: v.as_mut_ptr(),
            len: v.len(),
        }
    }
    /// # Safety
    /// No two tasks may use the same index at the same time.
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    unsafe fn get(&self, i: usize) -> &mut T {
        assert!(i < self.len);
        unsafe { &mut *self.ptr.add(i) }
    }
}

/// The DSMC engine.
///
/// The pair selection `S` and the acceptance `A` are plug points by type (called for
/// every cell, they are inlined into the trials); the cross-section, the sampler and the
/// collision model are plugins chosen in the case file.
#[derive(Debug)]
pub struct Dsmc<S: PairSelection = UniformPairs, A: Acceptance = Majorant> {
    /// Real particles per computational particle.
    pub factor: f64,
    /// Fraction handling.
    pub remainder: Remainder,
    /// Steps between reorderings of the store by cell (0: never), at most.
    pub sort_every: u32,
    /// The most working memory of a reordering (bytes a particle; default
    /// [`REORDER_BYTES`]): more lets a small store be reordered less often, with the
    /// fields side by side on several threads.
    pub reorder_bytes: f64,
    /// The most collision attempts a cell may draw in a step, per particle in it (default
    /// [`MAX_ATTEMPTS`]): a cell asking for more has a step far too long for its collision
    /// rate (NTC wants well under one collision a particle a step), and the run stops with
    /// an error naming it instead of looping through them.
    pub max_attempts: f64,
    /// Cells per axis, or the cell edge (m) to derive them from.
    pub cells: CellSpec,
    /// The pair selection (default [`UniformPairs`]).
    pub selection: S,
    /// The cross-section: sigma g of a pair.
    pub cross_section: Box<dyn CrossSection>,
    /// The acceptance of an attempt (default [`Majorant`]).
    pub acceptance: A,
    /// The normal sampler.
    pub sampler: Box<dyn NormalSampler>,
    /// The collision model.
    pub model: Box<dyn CollisionModel>,
    /// Attempts of a cell given to the cross-section, acceptance, sampler and model at
    /// once, at most (default [`BATCH`]; a batch also ends before an attempt that shares a
    /// particle with an earlier one of it): the results do not depend on it.
    pub batch: usize,
    grid: Option<CellGrid>,
    /// 1 / fluid volume per cell (1/m^3; 0 for a cell inside the body); empty without an
    /// obstacle.
    inv_volume: Vec<f64>,
    sg_max: Vec<f64>,
    rem: Vec<f32>,
    start: Vec<u32>,
    order: Vec<u32>,
    hist: Vec<u32>,
    /// Bytes of the sort's per-chunk cell counts, freed after each sort.
    hist_bytes: usize,
    /// The backward moves of the last sort's permutation, by bit length.
    moves: MoveHistogram,
    since_sort: u32,
    /// The peak of the last reordering (bytes).
    permute_bytes: usize,
    /// Cell state from a checkpoint, applied when the grid is built.
    restored: Option<(Vec<f64>, Vec<f32>)>,
}

/// What a step does with the store's order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Plan {
    /// Left as it is.
    Keep,
    /// Reordered before the trials.
    Done,
    /// Reordered beside the trials (ranges, window): the fields they do not touch while
    /// they run, the others after.
    Beside(usize, usize),
}

/// NTC's count of a cell's attempts in a step.
#[derive(Clone, Copy, Debug)]
struct AttemptRule {
    remainder: Remainder,
    /// F.
    factor: f64,
    /// The step (s).
    dt: f64,
    /// Attempts a particle of the cell at most.
    max_attempts: f64,
}

/// A block's result: its events, its attempts, and the first of its cells that asked for
/// more than `max_attempts` a particle (cell, particles, expected attempts).
type Block = (EventLog, usize, Option<(usize, usize, f64)>);

/// What the trials of every cell of a step read: the cells' lists (`order[start[c]..
/// start[c + 1]]`), their volumes, the attempt rule, the cross-section's bound of a new
/// cell, and the keys of the streams.
struct Cells<'a> {
    start: &'a [u32],
    order: &'a [u32],
    /// 1 / fluid volume of each cell (1/m^3); empty where every cell is whole.
    inv_volume: &'a [f64],
    /// 1 / volume of a whole cell (1/m^3).
    full: f64,
    rule: AttemptRule,
    cross_section: &'a dyn CrossSection,
    /// The largest radius of a species (m).
    r_max: f64,
    seed: u64,
    step: u64,
    /// Whether pair events are kept.
    keep: bool,
    /// Whether the particles' kicks are kept ([`crate::events::EventLog::keep_kicks`]).
    kicks: bool,
}

impl Cells<'_> {
    /// The trials of the cells of block `blk` (cells `blk * CELL_BLOCK` on), whose
    /// running maxima and remainders are `sgm` and `rem`.
    fn block<S: PairSelection, A: Acceptance>(
        &self,
        plugs: &Trials<'_, S, A>,
        col: &Columns<'_>,
        blk: usize,
        (sgm, rem): (&mut [f64], &mut [f32]),
    ) -> Block {
        let Self {
            start,
            order,
            inv_volume,
            full,
            rule,
            cross_section,
            r_max,
            seed,
            step,
            keep,
            kicks,
        } = *self;
        let vel = col.vel;
        let mut log = EventLog {
            keep_pairs: keep,
            keep_kicks: kicks,
            ..Default::default()
        };
        let mut scratch = Scratch::default();
        let mut attempts_total = 0usize;
        let mut overflow = None;
        for (o, (sg_max, rem)) in sgm.iter_mut().zip(rem.iter_mut()).enumerate() {
            let c = blk * CELL_BLOCK + o;
            if c + PREFETCH < start.len() - 1 {
                let ahead = start[c + PREFETCH] as usize..start[c + PREFETCH + 1] as usize;
                plugs.prefetch(col, &order[ahead]);
            }
            let first = start[c] as usize;
            let list = &order[first..start[c + 1] as usize];
            let nc = list.len();
            if nc < 2 {
                continue;
            }
            if *sg_max == 0.0 {
                // SAFETY: each particle index belongs to exactly one cell.
                let vmax = list
                    .iter()
                    .map(|&i| unsafe { vel.get(i as usize) }.norm())
                    .fold(0.0, f64::max);
                *sg_max = cross_section.bound(r_max, 2.0 * vmax);
                if *sg_max == 0.0 {
                    continue;
                }
            }
            let mut rng = stream(seed, step, Purpose::Collisions, c as u64);
            let inv_v = inv_volume.get(c).copied().unwrap_or(full);
            let attempts = match rule.count(nc, inv_v, *sg_max, rem, &mut rng) {
                Ok(a) => a,
                Err(expected) => {
                    overflow = Some((c, nc, expected));
                    break;
                }
            };
            attempts_total += attempts;
            if attempts == 0 {
                continue;
            }
            let mut normals = || stream(seed, step, Purpose::Normals, c as u64);
            // SAFETY: each particle index belongs to exactly one cell, and
            // each cell to one task.
            unsafe {
                plugs.cell(
                    col,
                    (list, first, attempts),
                    sg_max,
                    (&mut rng, &mut normals),
                    &mut scratch,
                    &mut log,
                );
            }
        }
        (log, attempts_total, overflow)
    }
}

impl AttemptRule {
    /// The attempts of a cell of `nc` particles, 1 / volume `inv_v` (1/m^3) and running
    /// maximum `sg_max` (m^3/s): 0.5 nc (nc - 1) F (sigma g)_max dt / V plus the carried
    /// fraction `rem` (drawn U(0, 1) at the cell's first step, then updated) or U(0, 1),
    /// rounded down; `Err(expected)` where more than `max_attempts` a particle (or NaN)
    /// would be asked.
    fn count(
        &self,
        nc: usize,
        inv_v: f64,
        sg_max: f64,
        rem: &mut f32,
        rng: &mut crate::rng::Stream,
    ) -> Result<usize, f64> {
        if *rem < 0.0 {
            *rem = rng.random::<f32>();
        }
        let pairs = 0.5 * nc as f64 * (nc - 1) as f64;
        let mut expected = pairs * self.factor * sg_max * self.dt * inv_v;
        match self.remainder {
            Remainder::Carry => expected += *rem as f64,
            Remainder::Random => expected += rng.random::<f64>(),
        }
        // (NaN too: a cell of non-finite speeds)
        if expected.is_nan() || expected > self.max_attempts * nc as f64 {
            return Err(expected);
        }
        let attempts = expected.floor();
        if self.remainder == Remainder::Carry {
            *rem = (expected - attempts) as f32;
        }
        Ok(attempts as usize)
    }
}

/// `order[k] = k`: the store is in sorted order.
fn identity(order: &mut [u32]) {
    order
        .par_iter_mut()
        .enumerate()
        .for_each(|(k, o)| *o = k as u32);
}

/// How the cells are given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CellSpec {
    /// Cells per axis.
    Count([usize; 3]),
    /// Target cell edge (m); the count per axis is the nearest that tiles the box.
    Size(f64),
}

impl Dsmc {
    /// An engine with uniform pair selection and NTC's acceptance.
    pub fn new(
        factor: f64,
        remainder: Remainder,
        sort_every: u32,
        cells: CellSpec,
        (cross_section, sampler, model): (
            Box<dyn CrossSection>,
            Box<dyn NormalSampler>,
            Box<dyn CollisionModel>,
        ),
    ) -> Self {
        Self {
            factor,
            remainder,
            sort_every,
            reorder_bytes: REORDER_BYTES,
            max_attempts: MAX_ATTEMPTS,
            cells,
            selection: UniformPairs,
            cross_section,
            acceptance: Majorant,
            sampler,
            model,
            batch: BATCH,
            grid: None,
            inv_volume: Vec::new(),
            sg_max: Vec::new(),
            rem: Vec::new(),
            start: Vec::new(),
            order: Vec::new(),
            hist: Vec::new(),
            hist_bytes: 0,
            moves: NO_MOVES,
            since_sort: 0,
            permute_bytes: 0,
            restored: None,
        }
    }
}

impl<S: PairSelection, A: Acceptance> Dsmc<S, A> {
    /// The engine with another pair selection and acceptance.
    pub fn with_plug_points<S2: PairSelection, A2: Acceptance>(
        self,
        selection: S2,
        acceptance: A2,
    ) -> Dsmc<S2, A2> {
        Dsmc {
            factor: self.factor,
            remainder: self.remainder,
            sort_every: self.sort_every,
            reorder_bytes: self.reorder_bytes,
            max_attempts: self.max_attempts,
            cells: self.cells,
            selection,
            cross_section: self.cross_section,
            acceptance,
            sampler: self.sampler,
            model: self.model,
            batch: self.batch,
            grid: self.grid,
            inv_volume: self.inv_volume,
            sg_max: self.sg_max,
            rem: self.rem,
            start: self.start,
            order: self.order,
            hist: self.hist,
            hist_bytes: self.hist_bytes,
            moves: self.moves,
            since_sort: self.since_sort,
            permute_bytes: self.permute_bytes,
            restored: self.restored,
        }
    }

    /// The cell grid (after the first step).
    pub fn grid(&self) -> Option<&CellGrid> {
        self.grid.as_ref()
    }

    /// Cells per axis over a box of `size` (m): as given, or `size / cell_size` rounded.
    pub fn cell_counts(&self, size: &Vec3) -> [usize; 3] {
        match self.cells {
            CellSpec::Count(n) => n.map(|k| k.max(1)),
            CellSpec::Size(h) => std::array::from_fn(|k| ((size[k] / h).round() as usize).max(1)),
        }
    }

    /// The narrowest width (m) of the cells over a domain of bounding box `bounds`.
    pub fn narrowest_cell(&self, bounds: &Aabb) -> f64 {
        let size = bounds.size();
        let n = self.cell_counts(&size);
        (0..3)
            .map(|k| size[k] / n[k] as f64)
            .fold(f64::INFINITY, f64::min)
    }

    fn init_grid(&mut self, ctx: &StepCtx<'_>) -> Result<(), RunError> {
        let bounds = ctx.domain.bounds();
        let size = bounds.size();
        let n = self.cell_counts(&size);
        let total = n.iter().try_fold(1usize, |a, &b| a.checked_mul(b));
        if total.is_none_or(|t| t > 1 << 31) {
            return Err(RunError::new(format!(
                "dsmc_ntc: {n:?} cells are too many; use a larger cell_size"
            )));
        }
        let periodic = ctx.domain.periods().map(|p| p.is_some());
        let grid = CellGrid::new(&bounds, periodic, n);
        let cells = grid.count();
        let cut_domain = ctx.domain.angular_fraction() < 1.0;
        if ctx.obstacle.is_some() || cut_domain {
            let w = Vec3::from_fn(|k, _| size[k] / n[k] as f64);
            let (ob, domain) = (ctx.obstacle, ctx.domain);
            self.inv_volume = (0..cells)
                .into_par_iter()
                .map(|c| {
                    let idx = [c / (n[1] * n[2]), (c / n[2]) % n[1], c % n[2]];
                    let lo = bounds.min + Vec3::from_fn(|k, _| idx[k] as f64 * w[k]);
                    let cell = Aabb::new(lo, lo + w);
                    let body = ob.map_or(1.0, |ob| {
                        let bb = ob.aabb();
                        let apart =
                            (0..3).any(|k| cell.min[k] > bb.max[k] || cell.max[k] < bb.min[k]);
                        if apart { 1.0 } else { ob.fluid_fraction(&cell) }
                    });
                    let f = body
                        * if cut_domain {
                            domain.cell_fraction(&cell)
                        } else {
                            1.0
                        };
                    if f > 0.0 {
                        1.0 / (f * grid.volume)
                    } else {
                        0.0
                    }
                })
                .collect();
        }
        self.sg_max = vec![0.0; cells];
        self.rem = vec![-1.0; cells]; // not yet drawn
        self.grid = Some(grid);
        Ok(())
    }

    /// The cell grid, made at the first step, with the running maxima and remainders of a
    /// checkpoint where the run resumed from one.
    fn ensure_grid(&mut self, ctx: &StepCtx<'_>) -> Result<(), RunError> {
        if self.grid.is_none() {
            self.init_grid(ctx)?;
            if let Some((sg, rem)) = self.restored.take() {
                if sg.len() != self.sg_max.len() || rem.len() != self.rem.len() {
                    return Err(RunError::new(
                        "the checkpoint's DSMC cells do not match the case",
                    ));
                }
                self.sg_max = sg;
                self.rem = rem;
            }
        }
        Ok(())
    }

    /// The error of a cell `c` of `nc` particles that asked for `expected` attempts, more
    /// than `max_attempts` a particle.
    fn too_many_attempts(
        &self,
        ctx: &StepCtx<'_>,
        grid: &CellGrid,
        (c, nc, expected): (usize, usize, f64),
    ) -> RunError {
        let n = grid.dims();
        let at = [c / (n[1] * n[2]), (c / n[2]) % n[1], c % n[2]];
        RunError::new(format!(
            "dsmc_ntc: cell {at:?} of {n:?} asks for {expected:.3e} collision attempts in \
             step {} (t = {:e} s) for its {nc} particles, more than max_attempts = {} a \
             particle: the step of {:e} s is far too long for the cell's collision rate \
             (F = {}, (sigma g)_max = {:.3e} m^3/s); shorten dt, or raise \
             max_attempts if the step really needs them",
            ctx.step, ctx.time, self.max_attempts, ctx.dt, self.factor, self.sg_max[c],
        ))
    }

    /// One step: sort by cell, then collision trials in every cell.
    pub fn step(&mut self, ctx: &mut StepCtx<'_>, p: &mut Particles) -> Result<(), RunError> {
        self.ensure_grid(ctx)?;
        let grid = self.grid.clone().expect("grid");
        Work::add(&ctx.env.work.cell_list_builds, 1);
        let clock = std::time::Instant::now();

        // 1. stable counting sort of indices by cell
        self.sort(&grid, p);
        let t_sort = clock.elapsed().as_secs_f64();
        let plan = self.reorder(p);
        let keep = ctx.log.keep_pairs;

        let t_perm = clock.elapsed().as_secs_f64();
        // 2. collision trials, cell blocks in parallel
        let species = ctx.env.species;
        let r_max = species.max_radius();
        let (seed, step, dt, weight) = (ctx.seed, ctx.step, ctx.dt, p.weight);
        let t_end = ctx.time + dt;
        let periods = ctx.domain.periods();
        let sampler = self.sampler.as_ref();
        // positions are read only by a sampler that uses the separation, or for kept
        // pair events (beside a reordering, their places in the store, ids and positions
        // are those of the reordered store, filled in after it); species only where there
        // are several
        let beside = matches!(plan, Plan::Beside(..));
        let need_pos = (keep && !beside) || sampler.uses_separation();
        let only = if species.len() == 1 {
            species.iter().next().map(|s| {
                let reduced_mass = s.mass * s.mass / (s.mass + s.mass);
                (s, s.radius + s.radius, reduced_mass)
            })
        } else {
            None
        };
        let single = only.is_some();
        let spin = !p.omega.is_empty();
        let plugs = Trials {
            selection: &self.selection,
            cross_section: self.cross_section.as_ref(),
            acceptance: &self.acceptance,
            sampler,
            model: self.model.as_ref(),
            batch: self.batch.max(1),
            species,
            only,
            need_pos,
            spin,
            periods,
            weight,
            t_end,
            beside,
        };
        let cells = Cells {
            start: &self.start,
            order: &self.order,
            inv_volume: &self.inv_volume,
            full: 1.0 / grid.volume,
            rule: AttemptRule {
                remainder: self.remainder,
                factor: self.factor,
                dt,
                max_attempts: self.max_attempts,
            },
            cross_section: self.cross_section.as_ref(),
            r_max,
            seed,
            step,
            keep,
            kicks: ctx.log.keep_kicks,
        };
        let (sg_max_all, rem_all) = (&mut self.sg_max, &mut self.rem);
        let mut trials = |p: &mut Particles| -> Vec<Block> {
            let vel = Disjoint::new(&mut p.vel);
            let omega = Disjoint::new(&mut p.omega);
            let col = Columns {
                vel: &vel,
                omega: &omega,
                pos: &p.pos,
                spec: &p.species,
                ids: &p.id,
            };
            sg_max_all
                .par_chunks_mut(CELL_BLOCK)
                .zip(rem_all.par_chunks_mut(CELL_BLOCK))
                .enumerate()
                .map(|(blk, (sgm, rem))| cells.block(&plugs, &col, blk, (sgm, rem)))
                .collect()
        };
        let mut results = match plan {
            Plan::Beside(chunks, window) => {
                let uses = Fields {
                    pos: need_pos,
                    vel: true,
                    omega: spin,
                    temp: false,
                    species: !single,
                    id: false,
                };
                let out = p.permute_local_beside(cells.order, window, chunks, uses, trials);
                identity(&mut self.order);
                out
            }
            Plan::Keep | Plan::Done => trials(p),
        };
        if beside && keep {
            // the kept events' ids and positions, from the reordered store (the same
            // values as the trials would have read from it)
            results.par_iter_mut().for_each(|(log, _, _)| {
                for e in &mut log.pairs {
                    let (pi, pj) = (p.pos[e.i], p.pos[e.j]);
                    e.id_i = p.id.get(e.i);
                    e.id_j = p.id.get(e.j);
                    e.position = pi + 0.5 * min_image(&periods, pj - pi);
                }
            });
        }
        if beside && ctx.log.keep_kicks {
            // the kicks' ids, from their places in the reordered store
            results.par_iter_mut().for_each(|(log, _, _)| {
                for k in &mut log.kicks {
                    k.id = p.id.get(k.id as usize);
                }
            });
        }
        if let Some(over) = results.iter().find_map(|r| r.2) {
            return Err(self.too_many_attempts(ctx, &grid, over));
        }
        let mut attempts = 0;
        for (log, a, _) in &results {
            ctx.log.merge(log);
            attempts += a;
        }
        Work::add(&ctx.env.work.pair_tests, attempts);
        if std::env::var_os("DUSTY_DSMC_DEBUG").is_some() {
            let n = p.len() as f64;
            eprintln!(
                "dsmc step {}: sort {:.1} permute {:.1} collide {:.1} ns/particle",
                ctx.step,
                1e9 * t_sort / n,
                1e9 * (t_perm - t_sort) / n,
                1e9 * (clock.elapsed().as_secs_f64() - t_perm) / n
            );
        }
        Ok(())
    }

    /// What this step does with the store's order, after the sort: reorders it now (or
    /// plans to, beside the trials) when `sort_every` steps have passed or the next step's
    /// reordering would exceed `reorder_memory`.
    fn reorder(&mut self, p: &mut Particles) -> Plan {
        self.since_sort += 1;
        let n = p.len();
        let budget = (self.reorder_bytes * n as f64).min(usize::MAX as f64) as usize;
        let window = window_for(&self.moves, n, size_of::<Vec3>(), 1);
        let far = far_count(&self.moves, window);
        // one field's memory now, extrapolated to the next step as the moves grow with
        // the steps since the last reordering: reorder now if it would exceed the budget
        // (from the permutation only, so that the choice, and with it the run, does not
        // depend on the thread count; two fields, or two ranges, as the measure reorder a
        // store of 1e5 every step or two: 1e5 particles, one thread, 35 -> 50 ns a
        // particle-step with two ranges)
        let s = self.since_sort as f64;
        let soon = p.permute_local_bytes(window, far, 1) as f64 * (s + 1.0) / s > budget as f64;
        let mut plan = Plan::Keep;
        if self.sort_every > 0 && (self.since_sort >= self.sort_every || soon) {
            self.since_sort = 0;
            // particles move little between sorts: the permutation is nearly local, and
            // streams through the store (with a ring of `window` places per field), unless
            // that would take more than `reorder_bytes` a particle (the first sort of a
            // store filled at random, say): then it goes along its cycles, with no memory.
            // Each field is split into as many ranges, done in parallel, as the threads
            // and the budget allow (a ring per range, and the reads across their ends;
            // 4e6 particles: two ranges, 1e5 and 1e6: one)
            let threads = rayon::current_num_threads().max(1);
            let fits = |c: usize| {
                let (w, side) = if c == 1 {
                    (window, far)
                } else {
                    let w = window_for(&self.moves, n, size_of::<Vec3>(), c);
                    (w, side_count(&self.order, w, c))
                };
                let bytes = p.permute_local_bytes(w, side, c);
                (bytes <= budget).then_some((c, w, bytes))
            };
            plan = match (1..=threads).rev().find_map(fits) {
                Some((chunks, window, bytes)) => {
                    if std::env::var_os("DUSTY_DSMC_DEBUG").is_some() {
                        eprintln!(
                            "dsmc reorder: window {window}, {chunks} ranges, {bytes} bytes \
                             (budget {budget})"
                        );
                    }
                    self.permute_bytes = bytes;
                    // on several threads, the fields the trials do not touch are
                    // reordered while they run, on the store as it was sorted
                    if threads > 1 {
                        Plan::Beside(chunks, window)
                    } else {
                        p.permute_local(&self.order, window, chunks);
                        Plan::Done
                    }
                }
                None => {
                    p.permute_consuming(&mut self.order);
                    self.permute_bytes = 0;
                    Plan::Done
                }
            };
            if plan == Plan::Done {
                identity(&mut self.order);
            }
        }

        plan
    }

    /// The stable counting sort of particle indices by cell into `order` and `start`,
    /// counting the permutation's moves into `moves`.
    fn sort(&mut self, grid: &CellGrid, p: &Particles) {
        let n = p.len();
        let cells = grid.count();
        let chunk = n.div_ceil(SORT_CHUNKS).max(1);
        self.hist.clear();
        self.hist.resize(SORT_CHUNKS * cells, 0);
        let pos = &p.pos;
        // each particle's cell, computed once for both passes (a transient 4 bytes a
        // particle, freed with the counts)
        let mut cell_of: Vec<u32> = vec![0; n];
        self.hist
            .par_chunks_mut(cells)
            .zip(cell_of.par_chunks_mut(chunk))
            .enumerate()
            .for_each(|(k, (h, co))| {
                let lo = (k * chunk).min(n);
                let hi = ((k + 1) * chunk).min(n);
                grid.cells(&pos[lo..hi], |i, c| {
                    h[c] += 1;
                    co[i] = c as u32;
                });
            });
        // offsets: cell by cell, chunk by chunk
        self.start.clear();
        self.start.resize(cells + 1, 0);
        let mut off = 0u32;
        for c in 0..cells {
            self.start[c] = off;
            for k in 0..SORT_CHUNKS {
                let h = &mut self.hist[k * cells + c];
                let count = *h;
                *h = off;
                off += count;
            }
        }
        self.start[cells] = off;
        self.order.resize(n, 0);
        let out = Disjoint::new(&mut self.order);
        self.moves = self
            .hist
            .par_chunks_mut(cells)
            .zip(cell_of.par_chunks(chunk))
            .enumerate()
            .map(|(k, (h, co))| {
                let lo = k * chunk;
                let mut moves = NO_MOVES;
                // a run of particles of one cell takes its slots from a register, not
                // from memory (a store re-sorted by cell is mostly such runs, whose counts
                // would each wait on the last: 1e5 particles, the sort 11.0 -> 10.1 ns a
                // particle; 1e6 unchanged)
                let (mut cur, mut next) = (u32::MAX, 0u32);
                for (i, &c) in co.iter().enumerate() {
                    if c != cur {
                        if cur != u32::MAX {
                            h[cur as usize] = next;
                        }
                        cur = c;
                        next = h[c as usize];
                    }
                    let k = next as usize;
                    next += 1;
                    // SAFETY: every slot is written by exactly one particle.
                    unsafe { *out.get(k) = (lo + i) as u32 };
                    count_move(&mut moves, k, lo + i);
                }
                moves
            })
            .reduce(|| NO_MOVES, add_moves);
        // the counts and cells are needed again only at the next sort: not held between
        // steps
        self.hist_bytes = (self.hist.capacity() + cell_of.capacity()) * 4;
        self.hist = Vec::new();
    }
}

/// NTC DSMC as the collision detector of `dsmc_ntc`.
impl<S: PairSelection + 'static, A: Acceptance + 'static> CollisionDetector for Dsmc<S, A> {
    /// The state carried between steps: (sigma g)_max and the carried fraction per cell,
    /// steps since the last reordering (empty before the first step).
    fn save_state(&self) -> serde_json::Value {
        serde_json::json!({
            "started": self.grid.is_some(),
            "sg_max": self.sg_max,
            "rem": self.rem,
            "since_sort": self.since_sort,
        })
    }

    /// Restores [`save_state`](CollisionDetector::save_state); the grid itself is rebuilt at the next
    /// step, then these replace its fresh values.
    fn load_state(&mut self, state: &serde_json::Value) -> Result<(), StateError> {
        let bad = |e: serde_json::Error| StateError::new("DSMC", e.to_string());
        if state["started"].as_bool() == Some(true) {
            let sg: Vec<f64> = serde_json::from_value(state["sg_max"].clone()).map_err(bad)?;
            let rem: Vec<f32> = serde_json::from_value(state["rem"].clone()).map_err(bad)?;
            self.restored = Some((sg, rem));
        }
        self.since_sort = serde_json::from_value(state["since_sort"].clone()).map_err(bad)?;
        Ok(())
    }

    fn weight(&self) -> f64 {
        self.factor
    }

    fn cell_width(&self, bounds: &Aabb) -> Option<f64> {
        Some(self.narrowest_cell(bounds))
    }

    /// Bytes of working memory (capacities).
    fn memory_bytes(&self) -> usize {
        self.sg_max.capacity() * 8
            + self.inv_volume.capacity() * 8
            + self.rem.capacity() * 4
            + self.start.capacity() * 4
            + self.order.capacity() * 4
    }

    /// The most bytes of a step's transient buffers: the last reordering's rings and
    /// gathered reads (as many ranges at once as fit `reorder_bytes` a particle), or the sort's
    /// per-chunk cell counts and each particle's cell.
    fn transient_bytes(&self) -> usize {
        self.permute_bytes.max(self.hist_bytes)
    }

    /// Spins where the model has friction.
    fn needs(&self) -> DetectorNeeds {
        DetectorNeeds {
            spin: self.model.uses_spin(),
            ..DetectorNeeds::default()
        }
    }

    fn resolve(
        &mut self,
        ctx: &mut StepCtx<'_>,
        particles: &mut Particles,
        _paths: &mut StepPaths,
    ) -> Result<(), RunError> {
        self.step(ctx, particles)
    }
}
