//! The event queue of a step: a two-level calendar queue over the step's time span.

use std::collections::BinaryHeap;

/// A priority queue of the events of one step [0, dt] (times in s from the step start):
/// the span cut into equal buckets, the current bucket a binary heap and the later ones
/// unsorted lists, each made a heap when its turn comes. The many events pushed before
/// the first pop are kept in one list and put in their buckets at once by a counting
/// sort at that pop: pushed one by one, each would land in a list of its own, a cache
/// miss a push.
///
/// An event of time t lies in bucket floor(t B / dt) (clamped to [0, B - 1]); every event
/// of a later bucket is strictly later than every event of the current one, so pops come
/// in exactly the order of one binary heap of all the events (the greatest first in `T`'s
/// order, which must order by time first) as long as no event is pushed into a bucket
/// already left with events of its own still to come: pushes at or after the time of the
/// last pop, as the event loop makes, are such. The gain: the heap being sifted holds
/// the events of one bucket, and stays in the cache however many the step has (one heap
/// of 3e5 events at 1e6 particles spent 14 % of a step in its pops).
#[derive(Debug)]
pub struct TimeQueue<T> {
    /// The events of the buckets loaded so far.
    heap: BinaryHeap<T>,
    /// Staged events (before the first pop), then the staged ones by bucket.
    bulk: Vec<T>,
    /// Where each bucket's staged events start in `bulk` (B + 1 entries once sealed).
    bulk_start: Vec<u32>,
    /// The scatter target of the counting sort (kept for its allocation).
    spare: Vec<T>,
    /// Per bucket, the events pushed after the first pop and before it was loaded.
    later: Vec<Vec<T>>,
    /// Buckets loaded into the heap: 0..loaded.
    loaded: usize,
    inv_w: f64,
    /// Whether the staged events are in their buckets (the first pop has been made).
    sealed: bool,
    /// An event's time (s from the step start).
    time: fn(&T) -> f64,
}

impl<T: Ord + Copy> TimeQueue<T> {
    /// An empty queue of one bucket; `time` gives an event's time (s from the step
    /// start).
    pub fn new(time: fn(&T) -> f64) -> Self {
        Self {
            heap: BinaryHeap::new(),
            bulk: Vec::new(),
            bulk_start: Vec::new(),
            spare: Vec::new(),
            later: vec![Vec::new()],
            loaded: 0,
            inv_w: 0.0,
            sealed: false,
            time,
        }
    }

    /// Empties the queue for a step of `dt` (s) cut into `buckets` buckets (at least one),
    /// keeping its allocations.
    pub fn reset(&mut self, dt: f64, buckets: usize) {
        let buckets = buckets.max(1);
        self.heap.clear();
        self.bulk.clear();
        self.sealed = false;
        self.later.truncate(buckets);
        for b in &mut self.later {
            b.clear();
        }
        self.later.resize_with(buckets, Vec::new);
        self.loaded = 0;
        self.inv_w = if dt > 0.0 { buckets as f64 / dt } else { 0.0 };
    }

    /// The bucket of time `t`; `as` saturates: a negative or NaN time goes to bucket 0,
    /// an infinite one to the last.
    #[inline(always)]
    fn bucket(&self, t: f64) -> usize {
        ((t * self.inv_w) as usize).min(self.later.len() - 1)
    }

    /// Puts the staged events in their buckets: a counting sort of `bulk` by bucket.
    fn seal(&mut self) {
        self.sealed = true;
        let nb = self.later.len();
        self.bulk_start.clear();
        self.bulk_start.resize(nb + 1, 0);
        for e in &self.bulk {
            let b = self.bucket((self.time)(e));
            self.bulk_start[b + 1] += 1;
        }
        for b in 0..nb {
            self.bulk_start[b + 1] += self.bulk_start[b];
        }
        // scatter with bulk_start[b] as bucket b's cursor; each then ends at the start
        // of the next bucket, and one shift restores the starts
        self.spare.clear();
        if let Some(&first) = self.bulk.first() {
            self.spare.resize(self.bulk.len(), first);
        }
        for e in &self.bulk {
            let b = self.bucket((self.time)(e));
            self.spare[self.bulk_start[b] as usize] = *e;
            self.bulk_start[b] += 1;
        }
        self.bulk_start.copy_within(0..nb, 1);
        self.bulk_start[0] = 0;
        std::mem::swap(&mut self.bulk, &mut self.spare);
    }

    /// Adds an event.
    #[inline]
    pub fn push(&mut self, item: T) {
        if !self.sealed {
            self.bulk.push(item);
            return;
        }
        let b = self.bucket((self.time)(&item));
        if b < self.loaded {
            self.heap.push(item);
        } else {
            self.later[b].push(item);
        }
    }

    /// Pushes every item of `items`, in order ([`TimeQueue::push`]).
    #[inline]
    pub fn extend_from(&mut self, items: &[T]) {
        for &item in items {
            self.push(item);
        }
    }

    /// Removes and returns the earliest event.
    #[inline]
    pub fn pop(&mut self) -> Option<T> {
        if !self.sealed {
            self.seal();
        }
        loop {
            if let Some(x) = self.heap.pop() {
                return Some(x);
            }
            let c = self.loaded;
            if c == self.later.len() {
                return None;
            }
            self.loaded += 1;
            // the next bucket's staged and pushed events become the heap, in the heap's
            // own (empty) storage
            let mut v = std::mem::take(&mut self.heap).into_vec();
            let (a, b) = (self.bulk_start[c] as usize, self.bulk_start[c + 1] as usize);
            v.extend_from_slice(&self.bulk[a..b]);
            v.append(&mut self.later[c]);
            self.heap = BinaryHeap::from(v);
        }
    }

    /// The earliest event of the current bucket (None where it is spent, even if later
    /// buckets hold events): a look ahead, for prefetching.
    #[inline]
    pub fn peek_current(&self) -> Option<&T> {
        self.heap.peek()
    }

    /// Bytes allocated.
    pub fn memory_bytes(&self) -> usize {
        let item = size_of::<T>();
        (self.heap.capacity() + self.bulk.capacity() + self.spare.capacity()) * item
            + self.bulk_start.capacity() * 4
            + self.later.capacity() * size_of::<Vec<T>>()
            + self
                .later
                .iter()
                .map(|b| b.capacity() * item)
                .sum::<usize>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use std::cmp::Reverse;

    /// (time, tie-break) earliest first, as the engine's events order.
    type Ev = Reverse<(u64, u32)>;

    fn ev(t: f64, k: u32) -> Ev {
        Reverse((t.to_bits(), k))
    }

    fn time(e: &Ev) -> f64 {
        f64::from_bits((e.0).0)
    }

    #[test]
    fn pops_come_in_the_order_of_one_heap_with_pushes_after_each_pop() {
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(9);
        let dt = 2.5e-6;
        for buckets in [1, 2, 7, 64, 1000] {
            let mut q = TimeQueue::new(time);
            q.reset(dt, buckets);
            let mut heap = BinaryHeap::new();
            let mut k = 0u32;
            let mut push = |q: &mut TimeQueue<Ev>, heap: &mut BinaryHeap<Ev>, t: f64| {
                k += 1;
                q.push(ev(t, k));
                heap.push(ev(t, k));
            };
            for _ in 0..2000 {
                push(&mut q, &mut heap, dt * rng.random::<f64>());
            }
            // ties and the two ends of the span, an event past its end
            for t in [0.0, 0.0, dt, dt, 3.0 * dt, 0.5 * dt, 0.5 * dt] {
                push(&mut q, &mut heap, t);
            }
            let mut popped = 0;
            while let Some(a) = q.pop() {
                let b = heap.pop().expect("the heap has as many");
                assert_eq!(a, b, "pop {popped} with {buckets} buckets");
                popped += 1;
                // new events at or after the time of the pop, some at it exactly
                let now = f64::from_bits((a.0).0);
                if popped % 3 == 0 && popped < 6000 {
                    let later = now + (dt - now).max(0.0) * rng.random::<f64>().powi(3);
                    push(&mut q, &mut heap, later);
                    push(&mut q, &mut heap, now);
                }
            }
            assert!(heap.is_empty());
            assert!(popped > 2007);
        }
    }

    #[test]
    fn a_reset_queue_is_empty_and_keeps_working() {
        let mut q = TimeQueue::new(time);
        q.reset(1.0, 4);
        q.push(ev(0.9, 1));
        q.push(ev(0.1, 2));
        q.reset(1.0, 3);
        q.push(ev(0.7, 3));
        q.push(ev(0.5, 4));
        // staged until the first pop, then 0.5 lies in bucket 1 of 3 and 0.7 in bucket 2
        assert_eq!(q.peek_current(), None);
        assert_eq!(q.pop(), Some(ev(0.5, 4)));
        assert_eq!(q.pop(), Some(ev(0.7, 3)));
        assert_eq!(q.pop(), None);
        // a spent queue takes every push into its last bucket, still in order
        q.push(ev(0.8, 5));
        q.push(ev(0.75, 6));
        assert_eq!(q.pop(), Some(ev(0.75, 6)));
        assert_eq!(q.pop(), Some(ev(0.8, 5)));
        assert_eq!(q.pop(), None);
    }
}
