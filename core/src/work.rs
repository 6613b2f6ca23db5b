//! Counters of the work a run does, so that tests can check that a scene pays only for
//! what it contains ("no gas: no gas sampling; collisions `none`: no cell list").
//!
//! Counters are added per batch, not per particle, and are reported in `summary.json`
//! under `work`.

use serde::Serialize;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

/// Work counters of a run. All counts are totals since the start of the run.
#[derive(Debug, Default)]
pub struct Work {
    /// Points at which the gas field was sampled.
    pub gas_samples: AtomicU64,
    /// Drag-law evaluations.
    pub drag_evaluations: AtomicU64,
    /// Heat-law evaluations.
    pub heat_evaluations: AtomicU64,
    /// Particle advances by the integrator (one per particle and call).
    pub particle_advances: AtomicU64,
    /// Cell lists built (broad phase of DEM, DSMC cells).
    pub cell_list_builds: AtomicU64,
    /// Narrow-phase pair tests (contact-time solves, DSMC trials).
    pub pair_tests: AtomicU64,
    /// Particle-obstacle queries.
    pub wall_queries: AtomicU64,
    /// Events taken from an event queue.
    pub events: AtomicU64,
}

/// A copy of [`Work`] for output.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct WorkCounts {
    /// See [`Work::gas_samples`].
    pub gas_samples: u64,
    /// See [`Work::drag_evaluations`].
    pub drag_evaluations: u64,
    /// See [`Work::heat_evaluations`].
    pub heat_evaluations: u64,
    /// See [`Work::particle_advances`].
    pub particle_advances: u64,
    /// See [`Work::cell_list_builds`].
    pub cell_list_builds: u64,
    /// See [`Work::pair_tests`].
    pub pair_tests: u64,
    /// See [`Work::wall_queries`].
    pub wall_queries: u64,
    /// See [`Work::events`].
    pub events: u64,
}

impl Work {
    /// Adds `n` to a counter.
    #[inline]
    pub fn add(counter: &AtomicU64, n: usize) {
        counter.fetch_add(n as u64, Relaxed);
    }

    /// The counts now.
    pub fn counts(&self) -> WorkCounts {
        WorkCounts {
            gas_samples: self.gas_samples.load(Relaxed),
            drag_evaluations: self.drag_evaluations.load(Relaxed),
            heat_evaluations: self.heat_evaluations.load(Relaxed),
            particle_advances: self.particle_advances.load(Relaxed),
            cell_list_builds: self.cell_list_builds.load(Relaxed),
            pair_tests: self.pair_tests.load(Relaxed),
            wall_queries: self.wall_queries.load(Relaxed),
            events: self.events.load(Relaxed),
        }
    }

    /// Sets the counters (restart from a checkpoint).
    pub fn restore(&self, c: &WorkCounts) {
        self.gas_samples.store(c.gas_samples, Relaxed);
        self.drag_evaluations.store(c.drag_evaluations, Relaxed);
        self.heat_evaluations.store(c.heat_evaluations, Relaxed);
        self.particle_advances.store(c.particle_advances, Relaxed);
        self.cell_list_builds.store(c.cell_list_builds, Relaxed);
        self.pair_tests.store(c.pair_tests, Relaxed);
        self.wall_queries.store(c.wall_queries, Relaxed);
        self.events.store(c.events, Relaxed);
    }
}
