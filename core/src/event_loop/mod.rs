//! The event loop of the discrete element method: exact contact times on the particles'
//! path polynomials, one chronological event queue per step with lazy invalidation.
//! `engine.rs` runs a step ([`Dem`]; the rotated images of a `sector` in `engine/images.rs`, the hits on the body and the faces in `engine/bounds.rs`), `plug.rs` declares its plug points (contact
//! prediction, the broad phase's cell size, what a pair event does), `contact.rs` solves
//! contact times, `broad_phase.rs` holds the grid of the paths' boxes, `queue.rs` orders a
//! step's events, `regions.rs` cuts the box into regions and `batches.rs` models speculative
//! batches, the two studies of parallel event processing. The collision plugins `dem_exact` and `dem_probe` (crate
//! `dusty-plugins`) are configurations of this loop.

pub mod batches;
mod broad_phase;
mod contact;
mod engine;
pub mod plug;
mod queue;
pub mod regions;

pub use broad_phase::path_box;
pub use contact::{contact_time, curved, curved_eps, linear, linear_eps};
pub use engine::{Dem, DemParams, set_speculative_batches, set_speculative_batches_from};
pub use plug::{
    CellSizing, Collide, ContactPrediction, EventAction, FastestAsBig, PolynomialContact,
};
