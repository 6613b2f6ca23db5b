//! The event-driven discrete element method: exact contact times on the particles'
//! path polynomials, one chronological event queue per step with lazy invalidation.
//! `contact.rs` solves contact times, `queue.rs` orders a step's events, `engine.rs` runs
//! a step; the plugins `dem_exact`
//! and `dem_probe` (in `../dem_exact.rs`, `../dem_probe.rs`) configure the engine.

mod broad_phase;
mod contact;
mod engine;
mod queue;

pub use broad_phase::path_box;
pub use contact::{contact_time, curved, curved_eps, linear, linear_eps};
pub use engine::{Dem, DemParams};
