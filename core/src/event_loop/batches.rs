//! A model of processing a step's earliest events in speculative batches: the queue's
//! earliest events computed on several threads at once, their results kept in the queue's
//! order (docs/theory.md section 13).
//!
//! A batch is gathered from the head of the queue, in its order, while the next event is
//! already queued and meets no event of the batch: its particles' reaches, grown by a
//! partner's extent ([`super::regions::Apart`], the engine's own test), meet no
//! reach of the batch's particles, so that no event of the batch reads what another
//! writes. The batch's updates and predictions are computed on the threads; the results
//! are then kept one by one in the queue's order, each queueing its predictions. An event
//! that one of the batch's own events queues cannot be in the batch (it did not exist when
//! the batch was gathered): the batch ends before it, and what the one-thread loop does is
//! done. The events popped and queueing are on one thread.
//!
//! [`batches`] replays a recorded step ([`super::Dem::record_events`], with each event's
//! creator and its measured costs) through this scheme: the speed-up of the event phase on
//! a thread count, with a cost for each batch's hand-over to the threads, and the mean batch.

use super::regions::{Apart, Span, StepTrace, speed_up};

/// What [`batches`] gives.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BatchSchedule {
    /// Events replayed.
    pub events: usize,
    /// Batches.
    pub batches: usize,
    /// Time of the event phase on one thread (ns, as measured).
    pub serial: f64,
    /// Time under the scheme (ns): popping and queueing on one thread, updates and
    /// predictions on the threads, a hand-over a batch.
    pub parallel: f64,
    /// Batches ended by an event that one of their own events queued.
    pub ended_by_creation: usize,
    /// Batches ended by an event that meets one of their events.
    pub ended_by_conflict: usize,
}

impl BatchSchedule {
    /// The speed-up of the event phase: serial time over parallel time.
    pub fn speed_up(&self) -> f64 {
        speed_up(self.serial, self.parallel)
    }

    /// The mean events a batch.
    pub fn mean_batch(&self) -> f64 {
        self.events as f64 / self.batches.max(1) as f64
    }
}

/// Replays the recorded `steps` through speculative batches of at most `max_batch` events on
/// `threads` threads, with `handover` ns for each batch's hand-over to the threads. An
/// event's update and predictions go to the thread that is least loaded in the batch (in
/// the batch's order); its pop (the step's pop time, stale events included, shared evenly
/// over its events) and its queueing stay on one thread.
pub fn batches(
    steps: &[StepTrace],
    threads: usize,
    max_batch: usize,
    handover: f64,
) -> BatchSchedule {
    let mut s = BatchSchedule::default();
    let threads = threads.max(1);
    let mut load = vec![0.0f64; threads];
    for step in steps {
        let ev = &step.events;
        let n = ev.len();
        if n == 0 {
            continue;
        }
        let work: f64 = ev.iter().map(|e| e.cost.iter().sum::<f32>() as f64).sum();
        let serial = (step.seconds[1] * 1e9).max(work);
        let pop = (serial - work) / n as f64;
        let apart = Apart::new(step.cell, step.big_cell, step.length, step.periodic);
        let spans: Vec<Vec<Span>> = ev
            .iter()
            .map(|e| std::iter::once(&e.a).chain(&e.b).map(Span::of).collect())
            .collect();
        let meets = |x: usize, y: usize| {
            spans[x]
                .iter()
                .any(|a| spans[y].iter().any(|b| apart.meets(a, b)))
        };
        let mut first = 0;
        while first < n {
            let mut end = first + 1;
            while end < n && end - first < max_batch {
                if ev[end]
                    .creator
                    .is_some_and(|c| (first..end).contains(&(c as usize)))
                {
                    s.ended_by_creation += 1;
                    break;
                }
                if (first..end).any(|x| meets(x, end)) {
                    s.ended_by_conflict += 1;
                    break;
                }
                end += 1;
            }
            load.iter_mut().for_each(|l| *l = 0.0);
            let mut queueing = 0.0;
            for e in &ev[first..end] {
                let least = (0..threads)
                    .min_by(|&x, &y| load[x].total_cmp(&load[y]))
                    .unwrap_or(0);
                load[least] += (e.cost[0] + e.cost[1]) as f64;
                queueing += e.cost[2] as f64;
            }
            let handed = if threads > 1 { handover } else { 0.0 };
            s.parallel += (end - first) as f64 * pop
                + load.iter().copied().fold(0.0, f64::max)
                + queueing
                + handed;
            s.batches += 1;
            first = end;
        }
        s.events += n;
        s.serial += serial;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;
    use crate::event_loop::regions::{Reach, TracedEvent};

    /// A unit periodic box with cells of 0.1; events of cost 10 (update), 80 (predictions)
    /// and 10 (queueing) ns at the cells whose lower corners are `at`, `creator` as given;
    /// the step's event phase measured at exactly their sum.
    fn step(at: &[([f64; 3], Option<u32>)]) -> StepTrace {
        let events: Vec<TracedEvent> = at
            .iter()
            .map(|&(c, creator)| {
                let c = Vec3::from(c);
                let r = Reach {
                    lo: c.add_scalar(-0.05),
                    hi: c.add_scalar(0.15),
                    big: false,
                };
                TracedEvent {
                    t: 0.0,
                    a: r,
                    b: None,
                    creator,
                    cost: [10.0, 80.0, 10.0],
                }
            })
            .collect();
        StepTrace {
            origin: Vec3::zeros(),
            length: [1.0; 3],
            periodic: [true; 3],
            cell: [0.1; 3],
            big_cell: [0.2; 3],
            bigs: Vec::new(),
            seconds: [0.0, 100e-9 * events.len() as f64],
            events,
        }
    }

    #[test]
    fn four_distant_events_on_two_threads_take_two_updates_and_four_queueings() {
        // four events far apart, none queued by another: one batch; on two threads the
        // updates and predictions take 2 x 90 ns, the queueing 4 x 10: 400 / 220
        let st = step(&[
            ([0.1, 0.1, 0.1], None),
            ([0.6, 0.1, 0.1], None),
            ([0.1, 0.6, 0.1], None),
            ([0.6, 0.6, 0.6], None),
        ]);
        let s = batches(&[st], 2, 64, 0.0);
        assert_eq!(
            (s.batches, s.ended_by_conflict, s.ended_by_creation),
            (1, 0, 0)
        );
        assert_eq!(s.serial, 400.0);
        assert_eq!(s.parallel, 220.0);
        // one thread: the scheme is the one-thread loop
        assert_eq!(
            batches(&[step(&[([0.1; 3], None); 3])], 1, 64, 5.0).speed_up(),
            1.0
        );
    }

    #[test]
    fn a_batch_ends_before_an_event_it_queued_or_one_that_meets_it() {
        // the second event was queued by the first: two batches of one
        let s = batches(
            &[step(&[([0.1; 3], None), ([0.6; 3], Some(0))])],
            2,
            64,
            0.0,
        );
        assert_eq!((s.batches, s.ended_by_creation), (2, 1));
        assert_eq!(s.parallel, s.serial);
        // the second lies a cell from the first (reaches 0.05 apart, within a cell)
        let s = batches(
            &[step(&[([0.1; 3], None), ([0.3, 0.1, 0.1], None)])],
            2,
            64,
            0.0,
        );
        assert_eq!((s.batches, s.ended_by_conflict), (2, 1));
        // across the periodic face: 0.0 and 0.9 are neighbours
        let s = batches(
            &[step(&[([0.0; 3], None), ([0.9, 0.0, 0.0], None)])],
            2,
            64,
            0.0,
        );
        assert_eq!((s.batches, s.ended_by_conflict), (2, 1));
        // four cells apart: one batch
        let s = batches(
            &[step(&[([0.1; 3], None), ([0.5, 0.1, 0.1], None)])],
            2,
            64,
            0.0,
        );
        assert_eq!(s.batches, 1);
        // the hand-over is paid once a batch
        let s = batches(
            &[step(&[([0.1; 3], None), ([0.5, 0.1, 0.1], None)])],
            2,
            64,
            7.0,
        );
        assert_eq!(s.parallel, 90.0 + 20.0 + 7.0);
    }
}
