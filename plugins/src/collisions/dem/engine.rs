//! The event-driven DEM engine shared by `dem_exact` (F = 1) and `dem_probe` (F > 1).
//!
//! One step, as the paper describes it:
//!
//! 1. Every particle has its path over the step (from the integrator). Each path's
//!    bounding box, inflated by the contact radius, is computed; the cell size h of the
//!    broad phase is the (1 - 1/sqrt(N)) quantile of the boxes' extents, so the cost per
//!    step stays O(N) whatever the step (the fastest ~sqrt(N) particles, whose boxes are
//!    larger than h, are "big" and kept in a second, coarser grid). The store is sorted by
//!    cell, so that neighbours are neighbours in memory.
//! 2. Every pair whose boxes overlap is solved for its first contact in the step
//!    ([`super::contact_time`]) and every contact goes into one chronological queue, with
//!    the event counters of both particles.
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
//! is in the 27 neighbouring cells. A particle whose new path breaks this is promoted to
//! the big grid for the rest of the step. Periodic images are taken from the box centres;
//! a path longer than half a periodic length is an error (the step is far too long).
//!
//! Inelastic collapse cannot hang a run: the TC model (Luding and McNamara 1998) makes a
//! collision elastic when either particle collided less than `tc` ago, and more than
//! `max_events` collisions per particle in a step end the run with an error naming the
//! particles involved.

use super::contact_time;
use dusty_core::Vec3;
use dusty_core::error::RunError;
use dusty_core::events::PairEvent;
use dusty_core::math::Aabb;
use dusty_core::particles::{BatchMut, Particles, PermuteScratch, permute_vec};
use dusty_core::plugin::{CollisionModel, Impact, Segment, StepCtx, StepPaths};
use dusty_core::work::Work;
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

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

/// A predicted contact.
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

/// floor(x) without a libm call (exact for |x| < 2^52).
#[inline(always)]
fn floor(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x { t - 1.0 } else { t }
}

/// The nearest integer to x, halves up (|x| < 2^52).
#[inline(always)]
fn round(x: f64) -> f64 {
    floor(x + 0.5)
}

/// A uniform grid over the domain box.
#[derive(Clone, Debug, Default)]
struct Grid {
    origin: Vec3,
    width: Vec3,
    n: [usize; 3],
    periodic: [bool; 3],
}

impl Grid {
    /// Cells of width at least `h`, at most about `max_cells` of them.
    fn new(bounds: &Aabb, periodic: [bool; 3], h: f64, max_cells: usize) -> Self {
        let size = bounds.size();
        let n: [usize; 3] = std::array::from_fn(|k| {
            let cells = (size[k] / h).floor();
            if cells.is_finite() {
                (cells as usize).clamp(1, 1 << 20)
            } else {
                1
            }
        });
        let mut g = Self {
            origin: bounds.min,
            width: Vec3::from_fn(|k, _| size[k] / n[k] as f64),
            n,
            periodic,
        };
        while g.count() > max_cells.max(1) {
            g.n = g.n.map(|c| (c - c / 4).max(1));
            g.width = Vec3::from_fn(|k, _| size[k] / g.n[k] as f64);
        }
        g
    }

    fn count(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    /// Cell coordinate along `k` of coordinate `x` (wrapped on periodic axes, clamped on
    /// others), and whether `x` was inside the box on a non-periodic axis.
    #[inline]
    fn coord(&self, k: usize, x: f64) -> (usize, bool) {
        let c = floor((x - self.origin[k]) / self.width[k]);
        let n = self.n[k] as f64;
        if self.periodic[k] {
            (c.rem_euclid(n) as usize, true)
        } else if c < 0.0 {
            (0, false)
        } else if c >= n {
            (self.n[k] - 1, false)
        } else {
            (c as usize, true)
        }
    }

    #[inline]
    fn index(&self, c: [usize; 3]) -> usize {
        (c[0] * self.n[1] + c[1]) * self.n[2] + c[2]
    }

    /// Cell coordinates along `k` covering [lo, hi] (deduplicated; all cells once if the
    /// range covers the axis).
    fn range(&self, k: usize, lo: f64, hi: f64, out: &mut Vec<usize>) {
        out.clear();
        let n = self.n[k] as i64;
        let a = floor((lo - self.origin[k]) / self.width[k]);
        let b = floor((hi - self.origin[k]) / self.width[k]);
        if self.periodic[k] {
            if b - a >= n as f64 - 0.5 || b.is_nan() || a.is_nan() {
                out.extend(0..self.n[k]);
                return;
            }
            let (a, b) = (a as i64, b as i64);
            for c in a..=b {
                out.push(c.rem_euclid(n) as usize);
            }
            out.sort_unstable();
            out.dedup();
        } else {
            let a = a.max(0.0).min(n as f64 - 1.0) as usize;
            let b = b.max(0.0).min(n as f64 - 1.0) as usize;
            out.extend(a..=b);
        }
    }

    /// The cell coordinates along `k` next to and at `c` (deduplicated).
    #[inline]
    fn neighbours(&self, k: usize, c: usize, out: &mut Vec<usize>) {
        out.clear();
        let n = self.n[k];
        if n >= 3 {
            if c > 0 {
                out.push(c - 1);
            } else if self.periodic[k] {
                out.push(n - 1);
            }
            out.push(c);
            if c + 1 < n {
                out.push(c + 1);
            } else if self.periodic[k] {
                out.push(0);
            }
        } else {
            out.extend(0..n);
        }
    }

    /// The box of cell `c` grown by half a cell on every side.
    fn grown(&self, c: [usize; 3]) -> (Vec3, Vec3) {
        let lo = Vec3::from_fn(|k, _| self.origin[k] + (c[k] as f64 - 0.5) * self.width[k]);
        let hi = Vec3::from_fn(|k, _| self.origin[k] + (c[k] as f64 + 1.5) * self.width[k]);
        (lo, hi)
    }
}

/// The engine, with its working memory (reused from step to step).
#[derive(Debug)]
pub struct Dem {
    /// Parameters.
    pub params: DemParams,
    /// The collision model.
    pub model: Box<dyn CollisionModel>,
    // per particle (store order after the sort)
    t0: Vec<f64>,
    lo: Vec<Vec3>,
    hi: Vec<Vec3>,
    count: Vec<u32>,
    home: Vec<u32>,
    big: Vec<bool>,
    big_home: Vec<u32>,
    last: Vec<f64>,
    // grids
    grid: Grid,
    cell_start: Vec<u32>,
    big_grid: Grid,
    big_cells: Vec<Vec<u32>>,
    bigs: usize,
    // scratch
    order: Vec<u32>,
    keys: Vec<u32>,
    scratch: PermuteScratch,
    seg_scratch: Vec<Segment>,
    heap: BinaryHeap<Event>,
    ranges: [Vec<usize>; 3],
    found: Vec<(f64, u32)>,
    rc_table: Vec<f64>,
    // TC model memory: id -> time of the last collision, for collisions within tc
    recent: HashMap<u64, f64>,
}

/// Geometry of one step, shared by the pair tests.
#[derive(Clone, Copy)]
struct StepGeom {
    dt: f64,
    period: [Option<f64>; 3],
}

impl Dem {
    /// An engine with the given parameters and model.
    pub fn new(params: DemParams, model: Box<dyn CollisionModel>) -> Self {
        Self {
            params,
            model,
            t0: Vec::new(),
            lo: Vec::new(),
            hi: Vec::new(),
            count: Vec::new(),
            home: Vec::new(),
            big: Vec::new(),
            big_home: Vec::new(),
            last: Vec::new(),
            grid: Grid::default(),
            cell_start: Vec::new(),
            big_grid: Grid::default(),
            big_cells: Vec::new(),
            bigs: 0,
            order: Vec::new(),
            keys: Vec::new(),
            scratch: PermuteScratch::default(),
            seg_scratch: Vec::new(),
            heap: BinaryHeap::new(),
            ranges: [Vec::new(), Vec::new(), Vec::new()],
            found: Vec::new(),
            rc_table: Vec::new(),
            recent: HashMap::new(),
        }
    }

    /// Contact radius of particle `i`: its radius times sqrt(F).
    #[inline]
    fn rc(&self, p: &Particles, i: usize) -> f64 {
        self.rc_table[p.species[i] as usize]
    }

    /// One step of the DEM.
    pub fn step(
        &mut self,
        ctx: &mut StepCtx<'_>,
        p: &mut Particles,
        paths: &mut StepPaths,
    ) -> Result<(), RunError> {
        let n = p.len();
        if n == 0 {
            return Ok(());
        }
        let dt = ctx.dt;
        let geom = StepGeom {
            dt,
            period: ctx.domain.periods(),
        };
        let bounds = ctx.domain.bounds();
        let periodic = geom.period.map(|x| x.is_some());

        // 1. boxes of the paths and the cell size
        let scale = self.params.factor.sqrt();
        self.rc_table = ctx.env.species.iter().map(|s| s.radius * scale).collect();
        self.lo.resize(n, Vec3::zeros());
        self.hi.resize(n, Vec3::zeros());
        let mut extents = Vec::with_capacity(n);
        for i in 0..n {
            let rc = self.rc(p, i);
            let (lo, hi) = path_box(&paths.segments[i], dt, rc);
            self.lo[i] = lo;
            self.hi[i] = hi;
            extents.push((hi - lo).max());
        }
        let max_extent = extents.iter().copied().fold(0.0, f64::max);
        for (k, per) in geom.period.iter().enumerate() {
            if let Some(l) = per {
                if max_extent >= 0.5 * l {
                    return Err(too_long(max_extent, *l, k));
                }
            }
        }
        let n_big = if n < 64 {
            0
        } else {
            ((n as f64).sqrt() as usize).min(n - 1)
        };
        let h = if n_big == 0 {
            max_extent
        } else {
            let k = n - 1 - n_big;
            *extents.select_nth_unstable_by(k, f64::total_cmp).1
        };
        let h = h.max(f64::MIN_POSITIVE);
        self.grid = Grid::new(&bounds, periodic, h, 16 * n + 64);
        Work::add(&ctx.env.work.cell_list_builds, 1);

        // cell keys: home cell of the box centre; big particles after every cell
        let cells = self.grid.count();
        self.keys.clear();
        for i in 0..n {
            let c = 0.5 * (self.lo[i] + self.hi[i]);
            let ext = self.hi[i] - self.lo[i];
            let mut inside = true;
            let mut cc = [0usize; 3];
            for k in 0..3 {
                let (x, ok) = self.grid.coord(k, c[k]);
                cc[k] = x;
                inside &= ok && ext[k] <= self.grid.width[k];
            }
            self.keys.push(if inside {
                self.grid.index(cc) as u32
            } else {
                cells as u32
            });
        }
        // counting sort by key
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
            let mut next = self.cell_start.clone();
            for (i, &k) in self.keys.iter().enumerate() {
                self.order[next[k as usize] as usize] = i as u32;
                next[k as usize] += 1;
            }
        }
        p.permute(&self.order, &mut self.scratch);
        permute_vec(&mut paths.segments, &self.order, &mut self.seg_scratch);
        let mut tmp = Vec::new();
        permute_vec(&mut paths.omega0, &self.order, &mut tmp);
        permute_vec(&mut self.lo, &self.order, &mut tmp);
        permute_vec(&mut self.hi, &self.order, &mut tmp);
        permute_vec(&mut paths.temp0, &self.order, &mut Vec::new());
        // per-particle state
        self.t0.clear();
        self.t0.resize(n, 0.0);
        self.count.clear();
        self.count.resize(n, 0);
        self.home.clear();
        self.home.resize(n, u32::MAX);
        self.big.clear();
        self.big.resize(n, false);
        for c in 0..cells {
            for s in self.cell_start[c]..self.cell_start[c + 1] {
                self.home[s as usize] = c as u32;
            }
        }
        let first_big = self.cell_start[cells] as usize;
        for i in first_big..n {
            self.big[i] = true;
        }
        self.bigs = n - first_big;
        self.build_big_grid(&bounds, periodic, max_extent.max(2.0 * h));
        if self.params.tc > 0.0 {
            self.last.clear();
            let now = ctx.time;
            let tc = self.params.tc;
            self.recent.retain(|_, t| now - *t < tc);
            self.last.extend(
                p.id.iter()
                    .map(|id| self.recent.get(id).copied().unwrap_or(f64::NEG_INFINITY)),
            );
        }

        // 2. initial predictions: every pair once
        self.heap.clear();
        let mut tests = 0usize;
        for i in 0..n {
            tests += self.predict_all(p, paths, &geom, i, 0.0, true);
        }

        // 3. events
        let cap = (self.params.max_events * n as f64).clamp(1.0, u64::MAX as f64) as u64;
        let mut events = 0u64;
        let mut popped = 0usize;
        while let Some(ev) = self.heap.pop() {
            popped += 1;
            let (i, j) = (ev.i as usize, ev.j as usize);
            if self.count[i] != ev.ci || self.count[j] != ev.cj {
                continue;
            }
            events += 1;
            if events > cap {
                Work::add(&ctx.env.work.pair_tests, tests);
                Work::add(&ctx.env.work.events, popped);
                return Err(self.collapse_error(ctx, p, cap));
            }
            self.collide(ctx, p, paths, &geom, i, j, ev.t);
            tests += self.predict_all(p, paths, &geom, i, ev.t, false);
            tests += self.predict_all_except(p, paths, &geom, j, ev.t, i);
        }
        Work::add(&ctx.env.work.pair_tests, tests);
        Work::add(&ctx.env.work.events, popped);
        if self.params.tc > 0.0 {
            for i in 0..n {
                if self.last[i] > f64::NEG_INFINITY {
                    self.recent.insert(p.id[i], self.last[i]);
                }
            }
        }
        Ok(())
    }

    /// The coarse grid of big particles (cell width at least `w`).
    fn build_big_grid(&mut self, bounds: &Aabb, periodic: [bool; 3], w: f64) {
        for c in &mut self.big_cells {
            c.clear();
        }
        self.big_home.clear();
        self.big_home.resize(self.big.len(), u32::MAX);
        self.big_grid = Grid::new(bounds, periodic, w, 4 * self.bigs + 64);
        let cells = self.big_grid.count();
        if self.big_cells.len() != cells {
            self.big_cells = vec![Vec::new(); cells];
        }
        for i in 0..self.big.len() {
            if self.big[i] {
                self.insert_big(i);
            }
        }
    }

    fn insert_big(&mut self, i: usize) {
        let c = 0.5 * (self.lo[i] + self.hi[i]);
        let cc: [usize; 3] = std::array::from_fn(|k| self.big_grid.coord(k, c[k]).0);
        let idx = self.big_grid.index(cc);
        self.big_cells[idx].push(i as u32);
        self.big_home[i] = idx as u32;
    }

    fn remove_big(&mut self, i: usize) {
        let idx = self.big_home[i] as usize;
        if let Some(pos) = self.big_cells[idx].iter().position(|&x| x as usize == i) {
            self.big_cells[idx].swap_remove(pos);
        }
        self.big_home[i] = u32::MAX;
    }

    /// Whether the box of `i` lies in cell `c` of `grid` grown by half a cell, in the
    /// image of its centre.
    fn fits(grid: &Grid, lo: &Vec3, hi: &Vec3, c: [usize; 3]) -> bool {
        let (glo, ghi) = grid.grown(c);
        let centre = 0.5 * (lo + hi);
        (0..3).all(|k| {
            let mut shift = 0.0;
            if grid.periodic[k] {
                let l = grid.width[k] * grid.n[k] as f64;
                let cc = grid.coord(k, centre[k]).0;
                // image of the centre that falls in cell cc
                shift = grid.origin[k] + (cc as f64 + 0.5) * grid.width[k] - centre[k];
                shift = l * round(shift / l);
            }
            lo[k] + shift >= glo[k] && hi[k] + shift <= ghi[k]
        })
    }

    /// Predicts the contacts of `i` from time `t`; with `half`, only with partners of
    /// higher index among small particles (the initial pass, each pair once).
    #[allow(clippy::too_many_arguments)]
    fn predict_all(
        &mut self,
        p: &Particles,
        paths: &StepPaths,
        g: &StepGeom,
        i: usize,
        t: f64,
        half: bool,
    ) -> usize {
        self.predict_all_except(
            p,
            paths,
            g,
            i,
            t,
            if half { usize::MAX - 1 } else { usize::MAX },
        )
    }

    /// As `predict_all`, skipping partner `skip` (`usize::MAX - 1` means the half pass).
    #[allow(clippy::too_many_arguments)]
    fn predict_all_except(
        &mut self,
        p: &Particles,
        paths: &StepPaths,
        g: &StepGeom,
        i: usize,
        t: f64,
        skip: usize,
    ) -> usize {
        let half = skip == usize::MAX - 1;
        let mut tests = 0;
        let mut found = std::mem::take(&mut self.found);
        found.clear();
        let rci = self.rc(p, i);
        // small partners
        let mut ranges = std::mem::take(&mut self.ranges);
        if !self.big[i] {
            let c = self.home[i] as usize;
            let cc = [
                c / (self.grid.n[1] * self.grid.n[2]),
                (c / self.grid.n[2]) % self.grid.n[1],
                c % self.grid.n[2],
            ];
            for (k, r) in ranges.iter_mut().enumerate() {
                self.grid.neighbours(k, cc[k], r);
            }
        } else {
            let m = 0.5 * self.grid.width;
            let centre = 0.5 * (self.lo[i] + self.hi[i]);
            for k in 0..3 {
                let half_ext = 0.5 * (self.hi[i][k] - self.lo[i][k]) + m[k];
                self.grid.range(
                    k,
                    centre[k] - half_ext,
                    centre[k] + half_ext,
                    &mut ranges[k],
                );
            }
        }
        for &x in &ranges[0] {
            for &y in &ranges[1] {
                for &z in &ranges[2] {
                    let c = self.grid.index([x, y, z]);
                    let (a, b) = (self.cell_start[c] as usize, self.cell_start[c + 1] as usize);
                    for j in a..b {
                        if j == i || j == skip || (half && j < i) || self.big[j] {
                            continue;
                        }
                        tests += 1;
                        if let Some(s) = self.pair(p, paths, g, i, j, rci, t) {
                            found.push((s, j as u32));
                        }
                    }
                }
            }
        }
        // big partners
        if self.bigs > 0 {
            let m = 0.5 * self.big_grid.width;
            let centre = 0.5 * (self.lo[i] + self.hi[i]);
            for k in 0..3 {
                let half_ext = 0.5 * (self.hi[i][k] - self.lo[i][k]) + m[k];
                self.big_grid.range(
                    k,
                    centre[k] - half_ext,
                    centre[k] + half_ext,
                    &mut ranges[k],
                );
            }
            for &x in &ranges[0] {
                for &y in &ranges[1] {
                    for &z in &ranges[2] {
                        let c = self.big_grid.index([x, y, z]);
                        for &j in &self.big_cells[c] {
                            let j = j as usize;
                            if j == i || j == skip || (half && self.big[i] && j < i) {
                                continue;
                            }
                            tests += 1;
                            if let Some(s) = self.pair(p, paths, g, i, j, rci, t) {
                                found.push((s, j as u32));
                            }
                        }
                    }
                }
            }
        }
        self.ranges = ranges;
        for &(s, j) in &found {
            self.heap.push(Event {
                t: s,
                i: i as u32,
                j,
                ci: self.count[i],
                cj: self.count[j as usize],
            });
        }
        self.found = found;
        tests
    }

    /// The contact time of `i` and `j` after `t`, if their boxes overlap.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn pair(
        &self,
        p: &Particles,
        paths: &StepPaths,
        g: &StepGeom,
        i: usize,
        j: usize,
        rci: f64,
        t: f64,
    ) -> Option<f64> {
        let (li, hi_, lj, hj) = (&self.lo[i], &self.hi[i], &self.lo[j], &self.hi[j]);
        let mut shift = Vec3::zeros();
        for k in 0..3 {
            let d = (lj[k] + hj[k]) - (li[k] + hi_[k]); // twice the centre distance
            let mut d = 0.5 * d;
            if let Some(l) = g.period[k] {
                let s = -l * round(d / l);
                shift[k] = s;
                d += s;
            }
            if d.abs() > 0.5 * ((hi_[k] - li[k]) + (hj[k] - lj[k])) {
                return None;
            }
        }
        let (si, sj) = (&paths.segments[i], &paths.segments[j]);
        let (ui, uj) = (t - self.t0[i], t - self.t0[j]);
        let a0 = sj.position(uj) + shift - si.position(ui);
        let (vi, vj) = (si.velocity(ui), sj.velocity(uj));
        let a1 = vj - vi;
        let a2 = sj.r2 - si.r2;
        let d = rci + self.rc(p, j);
        // an approach slower than 1e-10 of the speeds cannot be resolved by a collision
        let v_eps = 1e-10 * (vi.abs().max() + vj.abs().max());
        contact_time(a0, a1, a2, d, g.dt - t, v_eps).map(|s| t + s)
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
        let u = t - self.t0[i];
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
        let (xi, vi, wi, ti) = self.state_at(ctx, p, paths, i, t);
        let (mut xj, vj, wj, tj) = self.state_at(ctx, p, paths, j, t);
        // minimum image of j relative to i, from the box centres
        for k in 0..3 {
            if let Some(l) = g.period[k] {
                let d = 0.5 * ((self.lo[j][k] + self.hi[j][k]) - (self.lo[i][k] + self.hi[i][k]));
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
        let mut im = [Impact {
            n,
            v1: vi,
            v2: vj,
            w1: wi,
            w2: wj,
            m1: si.mass,
            m2: sj.mass,
            a1: si.radius,
            a2: sj.radius,
            force_elastic: elastic,
            dissipated: 0.0,
        }];
        self.model.collide(&mut im);
        let im = im[0];
        let g_rel = vi - vj;
        let speed = g_rel.norm();
        ctx.log.pair(PairEvent {
            time: now,
            i,
            j,
            position: xi + 0.5 * d,
            cos_angle: if speed > 0.0 {
                n.dot(&g_rel) / speed
            } else {
                1.0
            },
            relative_speed: speed,
            dissipated: p.weight * im.dissipated,
        });
        if self.params.tc > 0.0 {
            self.last[i] = now;
            self.last[j] = now;
        }
        self.restart(ctx, p, paths, i, t, xi, im.v1, im.w1, ti);
        self.restart(ctx, p, paths, j, t, xj, im.v2, im.w2, tj);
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
        let rest = ctx.dt - t;
        let (mut xa, mut va, mut wa, mut ta) = ([x], [v], [w], [temp]);
        let mut seg = [Segment::default()];
        {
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
        }
        Work::add(&ctx.env.work.particle_advances, 1);
        p.pos[i] = xa[0];
        p.vel[i] = va[0];
        if !p.omega.is_empty() {
            p.omega[i] = wa[0];
            paths.omega0[i] = w;
        }
        if !p.temp.is_empty() {
            p.temp[i] = ta[0];
            paths.temp0[i] = temp;
        }
        paths.segments[i] = seg[0];
        self.t0[i] = t;
        self.count[i] += 1;
        let rc = self.rc(p, i);
        let (lo, hi) = path_box(&seg[0], rest, rc);
        self.lo[i] = lo;
        self.hi[i] = hi;
        if self.big[i] {
            // keep the big grid's invariant
            let c = self.big_home[i] as usize;
            let cc = [
                c / (self.big_grid.n[1] * self.big_grid.n[2]),
                (c / self.big_grid.n[2]) % self.big_grid.n[1],
                c % self.big_grid.n[2],
            ];
            if !Self::fits(&self.big_grid, &lo, &hi, cc) {
                self.remove_big(i);
                if !self.ensure_big_width(i) {
                    self.insert_big(i);
                }
            }
        } else {
            let c = self.home[i] as usize;
            let cc = [
                c / (self.grid.n[1] * self.grid.n[2]),
                (c / self.grid.n[2]) % self.grid.n[1],
                c % self.grid.n[2],
            ];
            if !Self::fits(&self.grid, &lo, &hi, cc) {
                self.big[i] = true;
                self.bigs += 1;
                if !self.ensure_big_width(i) {
                    self.insert_big(i);
                }
            }
        }
    }

    /// Grows (rebuilds, with every big particle) the big grid if the box of `i` is wider
    /// than its cells or the grid is too fine for the number of big particles; true if it
    /// was rebuilt.
    fn ensure_big_width(&mut self, i: usize) -> bool {
        let ext = (self.hi[i] - self.lo[i]).max();
        let crowded = self.bigs > 2 * self.big_grid.count();
        if !crowded && (0..3).all(|k| ext <= self.big_grid.width[k]) {
            return false;
        }
        let size = Vec3::from_fn(|k, _| self.big_grid.width[k] * self.big_grid.n[k] as f64);
        let bounds = Aabb::new(self.big_grid.origin, self.big_grid.origin + size);
        let periodic = self.big_grid.periodic;
        let w = (2.0 * ext).max(self.big_grid.width.min());
        self.build_big_grid(&bounds, periodic, w);
        true
    }

    /// The error for too many collisions in a step.
    fn collapse_error(&self, ctx: &StepCtx<'_>, p: &Particles, cap: u64) -> RunError {
        let mut worst: Vec<(u32, u64)> = (0..p.len()).map(|i| (self.count[i], p.id[i])).collect();
        worst.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
        let list: Vec<String> = worst
            .iter()
            .take(5)
            .map(|(c, id)| format!("id {id} ({c} collisions)"))
            .collect();
        RunError::new(format!(
            "more than {cap} collisions in step {} (t = {:e} s): inelastic collapse or a far \
             too long step; most collisions: {}. Set `tc` (the TC model, e.g. a tenth of the \
             step) in [collisions], shorten dt, or raise `max_events` if the step really needs them",
            ctx.step,
            ctx.time,
            list.join(", ")
        ))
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

fn too_long(extent: f64, l: f64, k: usize) -> RunError {
    RunError::new(format!(
        "the step is too long for the periodic box: a particle's path over one step plus its \
         contact diameter spans {extent:e} m, at least half the period {l:e} m along axis {}; \
         shorten dt or enlarge the box",
        ["x", "y", "z"][k]
    ))
}
