//! Collision detectors: `none` (no inter-particle collisions), `dem_exact` and `dem_probe`
//! (event-driven DEM, engine in `dem/`).

pub mod dem;
mod dem_exact;
mod dem_probe;
mod none;

pub use dem_exact::{DemDetector, DemExactConfig};
pub use dem_probe::DemProbeConfig;
pub use none::{NoCollisions, NoCollisionsConfig};
