//! Collision detection over a step: which pairs collide, when, in what order.

use crate::build::{BuildCtx, ParamError};
use crate::error::RunError;
use crate::error::StateError;
use crate::events::EventLog;
use crate::math::Vec3;
use crate::particles::Particles;
use crate::plugin::{Domain, ForceEnv, Obstacle, ParticleIntegrator, Segment, WallModel};
use std::fmt;

/// Everything a detector may use during one step.
pub struct StepCtx<'a> {
    /// Step number n (the step runs from t_n to t_n + dt).
    pub step: u64,
    /// t_n (s).
    pub time: f64,
    /// The step dt (s).
    pub dt: f64,
    /// The run's seed (random streams are keyed by it).
    pub seed: u64,
    /// The domain.
    pub domain: &'a dyn Domain,
    /// The obstacle, if any.
    pub obstacle: Option<&'a dyn Obstacle>,
    /// The obstacle's wall model, if there is an obstacle.
    pub wall: Option<&'a dyn WallModel>,
    /// The integrator, for re-integrating particles after a collision.
    pub integrator: &'a dyn ParticleIntegrator,
    /// The forces, for the integrator.
    pub env: ForceEnv<'a>,
    /// Where events are recorded.
    pub log: &'a mut EventLog,
}

/// The particles' paths over the current step, for event-driven detectors: one entry per
/// particle, in store order.
#[derive(Clone, Debug, Default)]
pub struct StepPaths {
    /// Path of each particle from the step start (`r0` its start position, `r1` its start
    /// velocity).
    pub segments: Vec<Segment>,
    /// Angular velocities at the step start; empty unless rotation is tracked.
    pub omega0: Vec<Vec3>,
    /// Temperatures at the step start; empty unless temperatures are tracked.
    pub temp0: Vec<f64>,
}

/// What a collision detector needs of the step loop, declared once
/// ([`CollisionDetector::needs`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DetectorNeeds {
    /// `resolve` needs the particles' paths over the step (event-driven methods).
    pub segments: bool,
    /// It puts wall hits in its own event queue. If false and the scene has an obstacle,
    /// the core handles wall hits during advection, before `resolve`.
    pub walls: bool,
    /// Its collision model changes or reads spins (friction): the scene then tracks
    /// particle rotation.
    pub spin: bool,
}

/// A collision detector. The core has already advanced every particle to the step end
/// when `resolve` is called; if it needs segments ([`DetectorNeeds::segments`]) it also
/// passes each particle's path over the step and its start spin and temperature, so that
/// the detector can find contacts in time, re-integrate the particles that collide and
/// rewrite their end states.
///
/// A detector may reorder the particle store (for memory locality); it must then reorder
/// the paths alike. Particle ids keep their identity. (`Any`: a study reaches the engine
/// behind the box by downcasting, as the `dem` benchmark's `--regions` does.)
pub trait CollisionDetector: Send + fmt::Debug + std::any::Any {
    /// What it needs of the step loop (default: nothing).
    fn needs(&self) -> DetectorNeeds {
        DetectorNeeds::default()
    }

    /// Real particles per computational particle, F (1 for full-scale methods).
    fn weight(&self) -> f64 {
        1.0
    }

    /// The state it carries from step to step, for checkpoints (JSON, every f64 exact);
    /// `Null` for a detector that carries none. A restart restores it with
    /// [`load_state`](CollisionDetector::load_state) before the next step.
    fn save_state(&self) -> serde_json::Value {
        serde_json::Value::Null
    }

    /// Restores what [`save_state`](CollisionDetector::save_state) gave.
    fn load_state(&mut self, state: &serde_json::Value) -> Result<(), StateError> {
        let _ = state;
        Ok(())
    }

    /// The width (m) of its collision cells in a domain of bounding box `bounds`, if it
    /// has cells a particle should not cross in one step (DSMC); for the warnings of
    /// `Scene::warnings`.
    fn cell_width(&self, bounds: &crate::math::Aabb) -> Option<f64> {
        let _ = bounds;
        None
    }

    /// Factor on the particle radius for the collision distance and for the no-overlap
    /// rule of initial fills: sqrt(F) for probe particles, 1 otherwise.
    fn contact_scale(&self) -> f64 {
        1.0
    }

    /// Bytes of working memory the detector holds now (for benchmarks).
    fn memory_bytes(&self) -> usize {
        0
    }

    /// The most bytes of the transient buffers of the detector's last step, held only
    /// while it ran (the ring and side table of a reordering of the store, say); not in
    /// [`memory_bytes`](CollisionDetector::memory_bytes). The peak of a step is the sum of the two.
    fn transient_bytes(&self) -> usize {
        0
    }

    /// Finds and applies the collisions of the step. Default: none (a method without
    /// collisions between particles).
    fn resolve(
        &mut self,
        ctx: &mut StepCtx<'_>,
        particles: &mut Particles,
        paths: &mut StepPaths,
    ) -> Result<(), RunError> {
        let _ = (ctx, particles, paths);
        Ok(())
    }
}

/// Config of a [`CollisionDetector`] (`[collisions]`).
#[typetag::serde(tag = "type")]
pub trait CollisionDetectorConfig: fmt::Debug + Send + Sync {
    /// Builds the detector.
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn CollisionDetector>, ParamError>;

    /// For a steady method, whose particles stand for rates (their weight is in real
    /// particles per second, and surface statistics need no sampling time): how it places
    /// them. `None` (the default) for an unsteady method fed by the scene's inflow.
    fn steady(&self, ctx: &BuildCtx) -> Result<Option<Box<dyn SteadyPlacement>>, ParamError> {
        let _ = ctx;
        Ok(None)
    }
}

/// The placement of a steady method's particles (discrete trajectories): all at t = 0,
/// instead of the scene's inflow, and the end of the run when they are gone.
pub trait SteadyPlacement: Send + fmt::Debug {
    /// Places the run's particles at t = 0 from the scene's inflow (its `injectors`, on
    /// the faces of `domain`) and sets their weight (real particles per second); the core
    /// then injects nothing.
    fn initial_particles(
        &mut self,
        injectors: &[crate::scene::Injector],
        domain: &dyn crate::plugin::Domain,
        particles: &mut Particles,
    );

    /// Whether the run is over before its last step (every particle has left).
    fn finished(&self, particles: &Particles) -> bool;
}
super::plugin_kind!(CollisionDetectorConfig, CollisionDetector);
