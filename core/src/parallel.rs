//! Keeping a thread pool's workers awake through a step ([`awake`]).
//!
//! A step is a handful of short parallel stages with serial code between them (advance,
//! the DSMC sort's two passes, the trials, the boundaries). An idle rayon worker sleeps
//! after some tens of microseconds without work and takes tens more to wake, which on a
//! short stage is a large part of its time: [`awake`] keeps the workers spinning between
//! the stages of a step, up to [`IDLE_LIMIT`] (docs/performance.md has the measurements).

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// How long a worker spins without work before it leaves the rest of the step to rayon's
/// own sleep: a serial phase longer than this (the event loop of the DEM, say) would
/// otherwise keep a core busy for nothing, and slow its SMT sibling.
pub const IDLE_LIMIT: Duration = Duration::from_micros(500);

/// Pause instructions between two looks for work of a spinning worker (about a
/// microsecond).
const SPIN: usize = 32;

/// Calls of [`awake`] running now, in the whole process: one at a time has spinners.
/// Two steps run side by side in one pool (simulations in a parallel loop) could
/// otherwise each hold the other's owner in a spinner, until [`IDLE_LIMIT`] ended it.
static ACTIVE: AtomicUsize = AtomicUsize::new(0);

/// Runs `op` on this thread while the other workers of its rayon pool, instead of
/// sleeping between the parallel stages of `op`, spin on the pool's pending work
/// (`rayon::yield_now`), so that each stage starts on every thread at once. Only where
/// this thread is a worker of a pool of two or more (a run under `ThreadPool::install`,
/// as the CLI and the benches run); elsewhere it is `op()`. Results do not change: the
/// work is split as before, only the idle workers wait differently; they burn their
/// cores while `op` runs serial code, and stop when it returns (or unwinds), or after
/// [`IDLE_LIMIT`] without work. While another call runs (in any pool), it is `op()`.
pub fn awake<R>(op: impl FnOnce() -> R) -> R {
    if rayon::current_thread_index().is_none() || rayon::current_num_threads() < 2 {
        return op();
    }
    struct Active;
    impl Drop for Active {
        fn drop(&mut self) {
            ACTIVE.fetch_sub(1, Ordering::AcqRel);
        }
    }
    let _active = Active;
    if ACTIVE.fetch_add(1, Ordering::AcqRel) > 0 {
        return op();
    }
    // set when `op` returns or unwinds, so that the spinners end and the scope can close
    struct Done<'a>(&'a AtomicBool);
    impl Drop for Done<'_> {
        fn drop(&mut self) {
            self.0.store(true, Ordering::Release);
        }
    }
    let done = AtomicBool::new(false);
    let me = std::thread::current().id();
    rayon::in_place_scope(|s| {
        for _ in 1..rayon::current_num_threads() {
            let done = &done;
            s.spawn(move |_| {
                // this thread may pop a spinner while it waits inside `op`: spinning then
                // would keep `op` from ever finishing
                if std::thread::current().id() == me {
                    return;
                }
                let mut idle = Instant::now();
                while !done.load(Ordering::Acquire) {
                    if rayon::yield_now() == Some(rayon::Yield::Executed) {
                        idle = Instant::now();
                    } else if idle.elapsed() > IDLE_LIMIT {
                        return;
                    } else {
                        // a pause between looks at the other deques, whose owners
                        // push and pop on the same cache lines
                        for _ in 0..SPIN {
                            std::hint::spin_loop();
                        }
                    }
                }
            });
        }
        let _done = Done(&done);
        op()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    fn threads(n: usize) -> rayon::ThreadPool {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    }

    #[test]
    fn the_work_inside_is_done_once_and_its_result_returned() {
        let pool = threads(3);
        let sums: Vec<u64> = pool.install(|| {
            (0..50)
                .map(|k| {
                    awake(|| {
                        // stages with serial work between them, nested joins inside
                        let a: u64 = (0..10_000u64).into_par_iter().map(|x| x * k).sum();
                        let b: u64 = (0..1000u64)
                            .into_par_iter()
                            .map(|x| (0..x).into_par_iter().sum::<u64>())
                            .sum();
                        a + b
                    })
                })
                .collect()
        });
        for (k, s) in sums.iter().enumerate() {
            let a = k as u64 * 10_000 * 9_999 / 2;
            let b: u64 = (0..1000u64).map(|x| x * x.saturating_sub(1) / 2).sum();
            assert_eq!(*s, a + b, "k = {k}");
        }
        // outside a pool, and in a pool of one, it is op itself
        assert_eq!(awake(|| 7), 7);
        let one = threads(1);
        assert_eq!(one.install(|| awake(|| 8)), 8);
    }

    #[test]
    fn steps_side_by_side_in_one_pool_finish_and_agree() {
        let pool = threads(2);
        let sums: Vec<u64> = pool.install(|| {
            (0..8u64)
                .into_par_iter()
                .map(|k| {
                    (0..20)
                        .map(|_| {
                            awake(|| (0..20_000u64).into_par_iter().map(|x| x ^ k).sum::<u64>())
                        })
                        .sum()
                })
                .collect()
        });
        for (k, s) in sums.iter().enumerate() {
            let one: u64 = (0..20_000u64).map(|x| x ^ k as u64).sum();
            assert_eq!(*s, 20 * one);
        }
    }

    #[test]
    fn a_panic_inside_reaches_the_caller_and_the_pool_goes_on() {
        let pool = threads(2);
        let r = pool.install(|| {
            std::panic::catch_unwind(|| {
                awake(|| {
                    let _: u64 = (0..1000u64).into_par_iter().sum();
                    panic!("inside")
                })
            })
        });
        assert!(r.is_err());
        let s: u64 = pool.install(|| awake(|| (0..100u64).into_par_iter().sum()));
        assert_eq!(s, 4950);
    }
}
