//! Collision detectors: `none` (no inter-particle collisions).

mod none;

pub use none::{NoCollisions, NoCollisionsConfig};
