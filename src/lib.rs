//! dusty: particle dynamics in supersonic dusty flows around an obstacle.
//!
//! This facade re-exports the core ([`core`], also at the top level) and links the
//! built-in plugins ([`plugins`]), so that a program or an out-of-tree plugin crate needs
//! only `dusty` as a dependency:
//!
//! ```
//! // Every built-in collision detector is registered once `dusty` is linked.
//! let names = dusty::registry::names(dusty::registry::Kind::CollisionDetector);
//! assert!(names.contains(&"none"));
//! ```
//!
//! An out-of-tree plugin implements a config trait of [`plugin`] with
//! `#[dusty::typetag::serde(name = "...")]` and registers its summary with
//! [`register_plugin!`]; see `examples/` and the README.

pub mod cli;
pub mod plot;
pub mod sweep;

pub use dusty_core as core;
pub use dusty_core::*;
pub use dusty_plugins as plugins;

use std::path::Path;

/// Makes sure the built-in plugins are linked; called by every entry point here.
pub fn init() {
    dusty_plugins::link();
}

/// Reads, resolves and validates a case file without running it (what `dusty check`
/// does).
pub fn check(path: &Path) -> Result<runner::Prepared, error::Error> {
    init();
    let loaded = input::load(path)?;
    runner::prepare(loaded, &runner::RunOptions::default(), true)
}

/// The most computational particles a scene may start with for [`try_first_step`] to
/// run its first step (a larger one is only checked at load).
pub const CHECK_STEP_PARTICLES: f64 = 1e6;

/// What [`try_first_step`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FirstStep {
    /// The first step ran (in memory, nothing written) with this many particles at its end.
    Ran(usize),
    /// The scene starts with this many particles, above [`CHECK_STEP_PARTICLES`]: not tried.
    TooBig(f64),
}

/// Sets up a checked scene and runs its first step in memory, so that `dusty check`
/// finds what the run would refuse at step 0 (a fill above random close packing at the
/// contact radius, a step too long for a periodic box, a particle cap per step, a
/// non-finite state): the same error as `dusty run` gives. Scenes that start with more
/// than [`CHECK_STEP_PARTICLES`] particles are not stepped.
pub fn try_first_step(prepared: runner::Prepared) -> Result<FirstStep, error::Error> {
    let scene = prepared.scene;
    let start = scene.start_particles();
    if start > CHECK_STEP_PARTICLES {
        return Ok(FirstStep::TooBig(start));
    }
    let mut sim = sim::Simulation::new(scene)?;
    sim.step()?;
    Ok(FirstStep::Ran(sim.particles.len()))
}

/// Runs a case file to its end and writes its outputs (what `dusty run` does, without the
/// progress display). Runs on the current rayon pool.
pub fn run(path: &Path, opts: &runner::RunOptions) -> Result<runner::RunReport, error::Error> {
    init();
    let loaded = input::load(path)?;
    let prepared = runner::prepare(loaded, opts, false)?;
    runner::run(prepared, &mut |_, _| {})
}
