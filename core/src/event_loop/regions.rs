//! A spatial decomposition of the event loop into regions, and the parallelism that the
//! dependences between regions leave to a step's events (docs/theory.md section 13).
//!
//! The domain's box is cut into `r_x r_y r_z` blocks; a particle belongs to the block of its
//! home cell's centre. Within a step a particle's box stays inside its *reach*, its home
//! cell grown by half a cell (the broad phase's invariant; for a particle in the grid of big
//! particles, its big cell grown by half a big cell), so two particles can meet only if
//! their reaches overlap. A particle *waits on* the regions of the partners it can meet
//! ([`Decomposition::waits`]). An event at step time `t` computes the bits of the
//! one-thread loop if, when it is processed,
//!
//! 1. every earlier event of its particles' regions is done, and
//! 2. every earlier event of each region it waits on is done.
//!
//! A region cannot check 2 from its neighbours' queues: an earlier event of a neighbour may
//! not be predicted yet, and may come through a chain of collisions from anywhere with no
//! lower bound on the time between links. So an exact parallel method speculates and undoes,
//! or commits speculative results in the queue's order (theory.md section 13); this module
//! gives the bound on what either can reach on a decomposition.
//!
//! [`schedule`] takes a recorded sequence of events (in the one queue's order,
//! [`super::Dem::record_events`]), with every event known in advance, and computes when each
//! would start and end under 1 and 2 on a given number of threads, with a unit cost an event
//! and no cost for waiting or undoing: the speed-up of the event phase that the dependences
//! between regions allow, and how many events wait on another region.

use crate::Vec3;

/// The box a particle's path stays inside for the rest of a step (m): its home cell grown
/// by half a cell on every side, from the broad phase's grid (the big grid's for a big
/// particle).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reach {
    /// Lower corner (m).
    pub lo: Vec3,
    /// Upper corner (m).
    pub hi: Vec3,
    /// Whether the particle is in the grid of big particles.
    pub big: bool,
}

impl Reach {
    /// The centre of the home cell (m), which decides the particle's region.
    pub fn centre(&self) -> Vec3 {
        0.5 * (self.lo + self.hi)
    }
}

/// A reach as its centre and half-extent per axis (m), and whether its particle is big.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Span {
    c: [f64; 3],
    e: [f64; 3],
    big: bool,
}

impl Span {
    /// The span of the reach `r`.
    pub(crate) fn of(r: &Reach) -> Self {
        Self {
            c: (0.5 * (r.lo + r.hi)).into(),
            e: (0.5 * (r.hi - r.lo)).into(),
            big: r.big,
        }
    }
}

/// When two reaches lie too near for their particles' events to be computed side by side.
pub(crate) struct Apart {
    /// A small partner's extent beyond a reach (m): a small cell.
    small: [f64; 3],
    /// Where either particle is big: the larger of a big cell and one and a half small ones.
    big: [f64; 3],
    length: [f64; 3],
    periodic: [bool; 3],
}

impl Apart {
    /// The test for grids of cells `cell` and big cells `big_cell` (m) over a box of edges
    /// `length` (m), periodic on the axes `periodic`.
    pub(crate) fn new(
        cell: [f64; 3],
        big_cell: [f64; 3],
        length: [f64; 3],
        periodic: [bool; 3],
    ) -> Self {
        Self {
            small: cell,
            big: std::array::from_fn(|k| big_cell[k].max(1.5 * cell[k])),
            length,
            periodic,
        }
    }

    /// Whether the reaches `a` and `b` come within a partner's extent of each other, on
    /// periodic axes through the nearest image: then an event of one may read what an event
    /// of the other writes. (A prediction reads the particles whose home cells meet its
    /// particle's box grown by half a cell, all within its reach grown by that extent.)
    #[inline]
    pub(crate) fn meets(&self, a: &Span, b: &Span) -> bool {
        let grow = if a.big || b.big {
            &self.big
        } else {
            &self.small
        };
        (0..3).all(|k| {
            let mut d = (a.c[k] - b.c[k]).abs();
            if self.periodic[k] {
                d = d.min(self.length[k] - d);
            }
            d <= a.e[k] + b.e[k] + grow[k]
        })
    }
}

/// Serial time over parallel time (1 where nothing ran in parallel).
pub(crate) fn speed_up(serial: f64, parallel: f64) -> f64 {
    if parallel > 0.0 {
        serial / parallel
    } else {
        1.0
    }
}

/// One processed event: its step time (s) and the reaches of its particles (one for a hit
/// on the body or a face).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TracedEvent {
    /// Step time of the event (s).
    pub t: f64,
    /// The first particle's reach.
    pub a: Reach,
    /// The partner's reach (`None` for a hit on the body or a face).
    pub b: Option<Reach>,
    /// The index, among the step's events, of the event whose predictions queued this one
    /// (`None`: the step's first pass queued it).
    pub creator: Option<u32>,
    /// What processing it cost (ns): its update (the collision or hit and the
    /// re-integrations), its predictions, and their queueing.
    pub cost: [f32; 3],
}

/// The processed events of one step, in the order the chronological queue took them, with
/// the geometry of the step's grids.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepTrace {
    /// Lower corner of the grids' box (m).
    pub origin: Vec3,
    /// Edges of the grids' box (m).
    pub length: [f64; 3],
    /// Periodic axes.
    pub periodic: [bool; 3],
    /// Width of the cells of the small grid, per axis (m).
    pub cell: [f64; 3],
    /// Width of the cells of the big grid, per axis (m).
    pub big_cell: [f64; 3],
    /// The reaches of the particles in the big grid at the step's start.
    pub bigs: Vec<Reach>,
    /// The events.
    pub events: Vec<TracedEvent>,
    /// Seconds the step took before its events (boxes, sort, first predictions) and in
    /// them, on the thread count it ran with.
    pub seconds: [f64; 2],
}

/// The box cut into `blocks[k]` equal regions along each axis `k`, with the regions that
/// the big particles of other regions can reach from each small cell (the halo).
#[derive(Clone, Debug)]
pub struct Decomposition {
    /// Regions per axis.
    pub blocks: [usize; 3],
    origin: Vec3,
    length: [f64; 3],
    periodic: [bool; 3],
    cell: [f64; 3],
    big_cell: [f64; 3],
    /// Small cells per axis.
    cells: [usize; 3],
    /// Per small cell, the regions (bits) of the big particles whose reach meets it.
    halo: Vec<u128>,
}

impl Decomposition {
    /// The most regions a decomposition may have (the halo's bits).
    pub const MAX_REGIONS: usize = 128;

    /// The decomposition of a step's box into `blocks` regions per axis (at most
    /// [`Self::MAX_REGIONS`] in all), with the halo of the step's big particles.
    pub fn new(step: &StepTrace, blocks: [usize; 3]) -> Self {
        let blocks = blocks.map(|b| b.max(1));
        assert!(blocks.iter().product::<usize>() <= Self::MAX_REGIONS);
        let cells =
            std::array::from_fn(|k| ((step.length[k] / step.cell[k]).round() as usize).max(1));
        let mut d = Self {
            blocks,
            origin: step.origin,
            length: step.length,
            periodic: step.periodic,
            cell: step.cell,
            big_cell: std::array::from_fn(|k| step.big_cell[k].max(step.cell[k])),
            cells,
            halo: vec![0; cells.iter().product()],
        };
        let mut idx = Vec::new();
        for b in &step.bigs {
            let bit = 1u128 << d.owner(b);
            d.cells_of(b, &mut idx);
            for &c in &idx {
                d.halo[c] |= bit;
            }
        }
        d
    }

    /// The number of regions.
    pub fn count(&self) -> usize {
        self.blocks.iter().product()
    }

    /// The blocks (of `n` along axis `k`, each `len / n` long) that meet [lo, hi] (m):
    /// wrapped on a periodic axis, clamped on a closed one; at most all of them.
    fn span(&self, k: usize, n: usize, lo: f64, hi: f64, out: &mut Vec<usize>) {
        out.clear();
        let b = n as i64;
        let scale = b as f64 / self.length[k];
        let (a, z) = (
            ((lo - self.origin[k]) * scale).floor() as i64,
            ((hi - self.origin[k]) * scale).floor() as i64,
        );
        if self.periodic[k] {
            for f in a..=z.min(a + b - 1) {
                out.push(f.rem_euclid(b) as usize);
            }
        } else {
            for f in a.clamp(0, b - 1)..=z.clamp(0, b - 1) {
                out.push(f as usize);
            }
        }
        out.sort_unstable();
        out.dedup();
    }

    /// The small cells that the reach `r` meets (indices x-major).
    fn cells_of(&self, r: &Reach, out: &mut Vec<usize>) {
        let mut axes: [Vec<usize>; 3] = Default::default();
        for (k, axis) in axes.iter_mut().enumerate() {
            // the reach's faces lie on cell faces: keep off them
            let e = 1e-6 * self.cell[k];
            self.span(k, self.cells[k], r.lo[k] + e, r.hi[k] - e, axis);
        }
        out.clear();
        for &x in &axes[0] {
            for &y in &axes[1] {
                for &z in &axes[2] {
                    out.push((x * self.cells[1] + y) * self.cells[2] + z);
                }
            }
        }
    }

    /// The region of a particle: the block of its home cell's centre.
    pub fn owner(&self, r: &Reach) -> usize {
        let c = r.centre();
        let [bx, by, bz] = std::array::from_fn(|k| {
            let b = self.blocks[k] as i64;
            let f = ((c[k] - self.origin[k]) * b as f64 / self.length[k]).floor() as i64;
            if self.periodic[k] {
                f.rem_euclid(b) as usize
            } else {
                f.clamp(0, b - 1) as usize
            }
        });
        (bx * self.blocks[1] + by) * self.blocks[2] + bz
    }

    /// The regions whose particles the particle of reach `r` can meet in the rest of the
    /// step, its own included (bits): those that hold the home cell centre of a small
    /// partner whose reach can overlap (within a small cell of `r`), those whose big
    /// particles reach a cell that `r` meets (the halo), and for a big particle those
    /// within a big cell of `r` (a big partner's reach is its big cell grown by half).
    pub fn waits(&self, r: &Reach) -> u128 {
        let grow = if r.big { self.big_cell } else { self.cell };
        let mut axes: [Vec<usize>; 3] = Default::default();
        for (k, axis) in axes.iter_mut().enumerate() {
            self.span(
                k,
                self.blocks[k],
                r.lo[k] - grow[k],
                r.hi[k] + grow[k],
                axis,
            );
        }
        let mut bits = 0u128;
        for &x in &axes[0] {
            for &y in &axes[1] {
                for &z in &axes[2] {
                    bits |= 1 << ((x * self.blocks[1] + y) * self.blocks[2] + z);
                }
            }
        }
        if !r.big {
            let mut idx = Vec::new();
            self.cells_of(r, &mut idx);
            for c in idx {
                bits |= self.halo[c];
            }
        }
        bits
    }
}

/// What the schedule of [`schedule`] gives.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Schedule {
    /// Events scheduled.
    pub events: usize,
    /// Time the events take on one thread (event costs).
    pub serial: f64,
    /// Time they take under 1 and 2 (event costs), summed over the steps (each step's
    /// events start when the last step's are done).
    pub parallel: f64,
    /// Events that a particle's reach makes wait on another region (condition 2 applies).
    pub boundary: usize,
    /// Events with a particle in the grid of big particles.
    pub big: usize,
    /// Events whose particles belong to two regions.
    pub shared: usize,
    /// The events of the busiest region, over the steps.
    pub busiest: usize,
}

impl Schedule {
    /// The speed-up of the event phase: serial time over parallel time.
    pub fn speed_up(&self) -> f64 {
        speed_up(self.serial, self.parallel)
    }
}

/// The schedule of the recorded `steps` under conditions 1 and 2 of this module's doc, with `blocks`
/// regions per axis, `threads` threads and a cost of one an event, nothing for the waiting
/// itself. Each event depends on the last earlier event of each region it belongs to or
/// waits on (a region's events follow one another, so that one being done means all of
/// them are); at each unit of time the threads take the earliest events (in the queue's
/// order) whose dependencies are done.
pub fn schedule(steps: &[StepTrace], blocks: [usize; 3], threads: usize) -> Schedule {
    let mut s = Schedule::default();
    let threads = threads.max(1);
    for step in steps {
        let dec = Decomposition::new(step, blocks);
        let regions = dec.count();
        let n = step.events.len();
        // per event: the unfinished dependencies; per event, those that depend on it
        let mut pending = vec![0u32; n];
        let mut dependents: Vec<Vec<u32>> = vec![Vec::new(); n];
        let mut last: Vec<Option<u32>> = vec![None; regions];
        let mut load = vec![0usize; regions];
        for (k, e) in step.events.iter().enumerate() {
            let oa = dec.owner(&e.a);
            let ob = e.b.as_ref().map_or(oa, |b| dec.owner(b));
            let own = (1u128 << oa) | (1u128 << ob);
            let all = dec.waits(&e.a) | e.b.as_ref().map_or(0, |b| dec.waits(b)) | own;
            let mut deps: Vec<u32> = (0..regions)
                .filter(|&r| all >> r & 1 == 1)
                .filter_map(|r| last[r])
                .collect();
            deps.sort_unstable();
            deps.dedup();
            pending[k] = deps.len() as u32;
            for d in deps {
                dependents[d as usize].push(k as u32);
            }
            // the event is its owners' latest; the regions it waits on need not wait for it
            last[oa] = Some(k as u32);
            last[ob] = Some(k as u32);
            load[oa] += 1;
            if ob != oa {
                load[ob] += 1;
                s.shared += 1;
            }
            s.boundary += usize::from(all & !own != 0);
            s.big += usize::from(e.a.big || e.b.is_some_and(|b| b.big));
        }
        // rounds of unit time: the earliest ready events, `threads` at a time
        let mut ready: std::collections::BinaryHeap<std::cmp::Reverse<u32>> = (0..n as u32)
            .filter(|&k| pending[k as usize] == 0)
            .map(std::cmp::Reverse)
            .collect();
        let (mut done, mut rounds, mut batch) = (0usize, 0usize, Vec::with_capacity(threads));
        while done < n {
            batch.clear();
            while batch.len() < threads {
                match ready.pop() {
                    Some(std::cmp::Reverse(k)) => batch.push(k),
                    None => break,
                }
            }
            assert!(!batch.is_empty(), "a dependency cycle");
            rounds += 1;
            done += batch.len();
            for &k in &batch {
                for &d in &dependents[k as usize] {
                    pending[d as usize] -= 1;
                    if pending[d as usize] == 0 {
                        ready.push(std::cmp::Reverse(d));
                    }
                }
            }
        }
        s.events += n;
        s.serial += n as f64;
        s.parallel += rounds as f64;
        s.busiest += load.iter().copied().max().unwrap_or(0);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A step of a unit box, periodic on every axis, with cells of 0.1 (big cells 0.2).
    fn step(events: Vec<TracedEvent>) -> StepTrace {
        StepTrace {
            origin: Vec3::zeros(),
            length: [1.0; 3],
            periodic: [true; 3],
            cell: [0.1; 3],
            big_cell: [0.2; 3],
            bigs: Vec::new(),
            events,
            seconds: [0.0; 2],
        }
    }

    /// The reach of a particle whose home cell of width `w` has its lower corner at `c`.
    fn reach(c: [f64; 3], w: f64, big: bool) -> Reach {
        let c = Vec3::from(c);
        Reach {
            lo: c.add_scalar(-0.5 * w),
            hi: c.add_scalar(1.5 * w),
            big,
        }
    }

    fn small(c: [f64; 3]) -> Reach {
        reach(c, 0.1, false)
    }

    fn pair(a: [f64; 3], b: [f64; 3]) -> TracedEvent {
        TracedEvent {
            t: 0.0,
            a: small(a),
            b: Some(small(b)),
            creator: None,
            cost: [1.0; 3],
        }
    }

    #[test]
    fn events_deep_inside_two_slabs_run_side_by_side() {
        // slabs x < 0.5 and x >= 0.5; events alternate between cells at x = 0.2 and 0.7,
        // two cells from either boundary: none waits, two at a time
        let events = (0..100)
            .map(|k| {
                let x = if k % 2 == 0 { 0.2 } else { 0.7 };
                pair([x, 0.5, 0.5], [x, 0.6, 0.5])
            })
            .collect();
        let s = schedule(&[step(events)], [2, 1, 1], 2);
        assert_eq!((s.events, s.boundary, s.shared), (100, 0, 0));
        assert_eq!(s.parallel, 50.0);
        assert_eq!(s.speed_up(), 2.0);
        assert_eq!(s.busiest, 50);
    }

    #[test]
    fn events_across_a_boundary_take_their_turns() {
        // every event across the boundary x = 0.5 (cells at 0.4 and 0.5): the regions
        // take turns, as on one thread
        let events = (0..10)
            .map(|_| pair([0.4, 0.5, 0.5], [0.5, 0.5, 0.5]))
            .collect();
        let s = schedule(&[step(events)], [2, 1, 1], 2);
        assert_eq!((s.events, s.shared, s.boundary), (10, 10, 0));
        assert_eq!(s.parallel, 10.0);
    }

    #[test]
    fn a_particle_a_cell_from_the_boundary_waits_and_one_two_cells_away_does_not() {
        // slabs x < 0.5 and x >= 0.5. The reach of the cell [0.3, 0.4) is [0.25, 0.45];
        // a partner's home centre lies within a cell of it, [0.15, 0.55], which meets
        // region 1. The cell [0.2, 0.3) gives [0.05, 0.45]: region 0 only
        let d = Decomposition::new(&step(vec![]), [2, 1, 1]);
        assert_eq!(d.waits(&small([0.3, 0.5, 0.5])), 0b11);
        assert_eq!(d.waits(&small([0.2, 0.5, 0.5])), 0b01);
        // across the periodic boundary at x = 0: the cell [0.0, 0.1) waits on region 1
        assert_eq!(d.waits(&small([0.0, 0.5, 0.5])), 0b11);
        assert_eq!(d.owner(&small([0.4, 0.5, 0.5])), 0);
        assert_eq!(d.owner(&small([0.5, 0.5, 0.5])), 1);
        // a big particle reaches a big cell further: from [0.2, 0.4) its reach is
        // [0.1, 0.5], grown by 0.2 to [-0.1, 0.7]
        assert_eq!(d.waits(&reach([0.2, 0.5, 0.5], 0.2, true)), 0b11);
    }

    #[test]
    fn a_big_particle_makes_the_cells_it_reaches_wait_on_its_region() {
        // cells of 0.05, big cells of 0.2, slabs x < 0.5 and x >= 0.5. The small cell
        // [0.3, 0.35) reaches [0.275, 0.375] and waits, through its small partners, on
        // the regions within a cell of that, [0.225, 0.425]: its own only. A big
        // particle of region 1 (big cell [0.45, 0.65), centre 0.55, reach [0.35, 0.75])
        // meets the small cell [0.35, 0.4) that the reach [0.275, 0.375] meets: with it,
        // the cell waits on region 1 too. Moved to [0.5, 0.7) (reach from 0.4) it does not
        let mut st = step(vec![]);
        st.cell = [0.05; 3];
        let x = small_in(&st, [0.3, 0.5, 0.5]);
        assert_eq!(Decomposition::new(&st, [2, 1, 1]).waits(&x), 0b01);
        st.bigs.push(reach([0.45, 0.5, 0.5], 0.2, true));
        assert_eq!(Decomposition::new(&st, [2, 1, 1]).waits(&x), 0b11);
        st.bigs[0] = reach([0.5, 0.5, 0.5], 0.2, true);
        assert_eq!(Decomposition::new(&st, [2, 1, 1]).waits(&x), 0b01);
    }

    /// The reach of a small particle of the step's grid whose home cell starts at `c`.
    fn small_in(st: &StepTrace, c: [f64; 3]) -> Reach {
        reach(c, st.cell[0], false)
    }

    #[test]
    fn a_waiting_event_starts_after_the_neighbour_s_earlier_events() {
        // region 1 has three events deep inside (first in the queue); region 0 then one
        // near the boundary, which waits for all three: 4 rounds on 2 threads. Deep
        // inside instead, it runs beside the first: 3 rounds
        let inner: Vec<_> = (0..3)
            .map(|_| pair([0.7, 0.5, 0.5], [0.7, 0.6, 0.5]))
            .collect();
        let mut near = inner.clone();
        near.push(pair([0.3, 0.5, 0.5], [0.3, 0.6, 0.5]));
        let s = schedule(&[step(near)], [2, 1, 1], 2);
        assert_eq!((s.boundary, s.parallel), (1, 4.0));
        let mut deep = inner;
        deep.push(pair([0.2, 0.5, 0.5], [0.2, 0.6, 0.5]));
        let s = schedule(&[step(deep)], [2, 1, 1], 2);
        assert_eq!((s.boundary, s.parallel), (0, 3.0));
        // on one thread, whatever the decomposition, one round an event
        let apart = step(vec![pair([0.2; 3], [0.7; 3]); 5]);
        assert_eq!(schedule(&[apart], [2, 2, 2], 1).parallel, 5.0);
    }
}
