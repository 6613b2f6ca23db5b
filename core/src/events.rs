//! What happened during a step: the collision events a detector reports, and the running
//! counts of the run. Diagnostics read them in batch at the end of each step.

use crate::math::Vec3;
use serde::{Deserialize, Serialize};

/// One collision of two particles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairEvent {
    /// Time of contact (s since the start of the run).
    pub time: f64,
    /// Index of the first particle in the store (valid during the step only: a detector
    /// may reorder the store, and the boundaries remove particles).
    pub i: usize,
    /// Index of the second particle.
    pub j: usize,
    /// Id of the first particle (`Particles::id`, valid for the whole run).
    pub id_i: u64,
    /// Id of the second particle.
    pub id_j: u64,
    /// Midpoint of the two centres at contact (m).
    pub position: Vec3,
    /// Cosine of the angle between the relative velocity v_i - v_j before the collision and
    /// the unit normal n from i to j (the line of centres, or the sampled n in DSMC);
    /// in [0, 1] for an approaching pair.
    pub cos_angle: f64,
    /// Relative speed |v_i - v_j| before the collision (m/s).
    pub relative_speed: f64,
    /// Kinetic energy dissipated, for the real particles the pair stands for (J).
    pub dissipated: f64,
}

/// One hit of a particle on the obstacle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallEvent {
    /// Time of contact (s since the start of the run).
    pub time: f64,
    /// Index of the particle in the store (valid during the step only).
    pub i: usize,
    /// Id of the particle (`Particles::id`).
    pub id: u64,
    /// Contact point on the surface (m).
    pub point: Vec3,
    /// Outward unit normal of the surface at the contact point.
    pub normal: Vec3,
    /// Normal velocity towards the wall before the hit, -v.n >= 0 (m/s).
    pub normal_speed: f64,
    /// Speed before the hit (m/s).
    pub speed: f64,
    /// Mass of one particle (kg).
    pub mass: f64,
    /// Real particles this computational particle stands for.
    pub weight: f64,
    /// Kinetic energy dissipated by the hit, for the real particles (J).
    pub dissipated: f64,
}

/// A particle's change of state at an event of the step (a collision with another
/// particle, a wall or a reflecting face), per unit mass: what the balance of its exchange
/// with the gas leaves out ([`crate::exchange`]). Recorded only where the scene measures
/// that exchange ([`EventLog::keep_kicks`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kick {
    /// The particle: its id, or, where a detector reorders the store after its events,
    /// its place in the reordered store until the detector puts the id in.
    pub id: u64,
    /// Velocity change v+ - v- (m/s).
    pub dv: Vec3,
    /// Change of the specific energy e = |v|^2 / 2 + (I/m) |omega|^2 / 2 + c T (J/kg),
    /// I/m = d^2 / 10 for a solid sphere.
    pub de: f64,
}

impl Kick {
    /// The kick of particle `id` from velocity and spin (`before`) to (`after`), with
    /// I/m = `inertia` (m^2). No event changes a particle's temperature, so de has no
    /// heat term.
    #[inline]
    pub fn new(id: u64, before: (Vec3, Vec3), after: (Vec3, Vec3), inertia: f64) -> Self {
        Kick {
            id,
            dv: after.0 - before.0,
            de: 0.5 * (after.0.norm_squared() - before.0.norm_squared())
                + 0.5 * inertia * (after.1.norm_squared() - before.1.norm_squared()),
        }
    }
}

/// The events of the current step. A detector records into it; what is not needed by any
/// diagnostic is not kept (`keep_pairs`, `keep_walls`), but always counted.
#[derive(Clone, Debug, Default)]
pub struct EventLog {
    /// Pair collisions of the step, in the order they were processed.
    pub pairs: Vec<PairEvent>,
    /// Wall hits of the step.
    pub walls: Vec<WallEvent>,
    /// Whether pair events are kept.
    pub keep_pairs: bool,
    /// Whether wall events are kept.
    pub keep_walls: bool,
    /// The particles' changes of state at the step's events, where the exchange with the
    /// gas is measured (`keep_kicks`).
    pub kicks: Vec<Kick>,
    /// Whether kicks are recorded.
    pub keep_kicks: bool,
    /// Counts of this step.
    pub step: StepCounts,
}

/// Counts of one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepCounts {
    /// Pair collisions between computational particles.
    pub pair_collisions: u64,
    /// Wall hits of computational particles.
    pub wall_collisions: u64,
    /// Kinetic energy dissipated by pair collisions, real particles (J).
    pub dissipated_pairs: f64,
    /// Kinetic energy dissipated by wall hits, real particles (J).
    pub dissipated_walls: f64,
}

impl EventLog {
    /// Clears the events and counts of the last step.
    pub fn clear(&mut self) {
        self.pairs.clear();
        self.walls.clear();
        self.kicks.clear();
        self.step = StepCounts::default();
    }

    /// Records a particle's kick, where kicks are kept.
    #[inline]
    pub fn kick_with(&mut self, make: impl FnOnce() -> Kick) {
        if self.keep_kicks {
            self.kicks.push(make());
        }
    }

    /// Records a pair collision.
    #[inline]
    pub fn pair(&mut self, e: PairEvent) {
        self.step.pair_collisions += 1;
        self.step.dissipated_pairs += e.dissipated;
        if self.keep_pairs {
            self.pairs.push(e);
        }
    }

    /// Records a pair collision whose event `make` builds only if events are kept (a
    /// method that collides millions of pairs a step saves the loads of ids and
    /// positions when no diagnostic asks for them).
    #[inline]
    pub fn pair_with(&mut self, dissipated: f64, make: impl FnOnce() -> PairEvent) {
        self.step.pair_collisions += 1;
        self.step.dissipated_pairs += dissipated;
        if self.keep_pairs {
            self.pairs.push(make());
        }
    }

    /// Records a wall hit.
    #[inline]
    pub fn wall(&mut self, e: WallEvent) {
        self.step.wall_collisions += 1;
        self.step.dissipated_walls += e.dissipated;
        if self.keep_walls {
            self.walls.push(e);
        }
    }

    /// Appends the events and counts of another log (a parallel part of this step).
    pub fn merge(&mut self, other: &EventLog) {
        self.pairs.extend_from_slice(&other.pairs);
        self.walls.extend_from_slice(&other.walls);
        self.kicks.extend_from_slice(&other.kicks);
        self.step.pair_collisions += other.step.pair_collisions;
        self.step.wall_collisions += other.step.wall_collisions;
        self.step.dissipated_pairs += other.step.dissipated_pairs;
        self.step.dissipated_walls += other.step.dissipated_walls;
    }
}

/// Running totals of a run, since its start.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunCounts {
    /// Pair collisions between computational particles.
    pub pair_collisions: u64,
    /// Wall hits of computational particles.
    pub wall_collisions: u64,
    /// Kinetic energy dissipated by pair collisions, real particles (J).
    pub dissipated_pairs: f64,
    /// Kinetic energy dissipated by wall hits, real particles (J).
    pub dissipated_walls: f64,
    /// Particles injected at inflow faces.
    pub injected: u64,
    /// Particles that left through outflow faces.
    pub removed: u64,
}

impl RunCounts {
    /// Adds a step's counts.
    pub fn add(&mut self, s: &StepCounts) {
        self.pair_collisions += s.pair_collisions;
        self.wall_collisions += s.wall_collisions;
        self.dissipated_pairs += s.dissipated_pairs;
        self.dissipated_walls += s.dissipated_walls;
    }
}
