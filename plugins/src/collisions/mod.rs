//! Collision detectors: `none` (no inter-particle collisions), `dem_exact` and `dem_probe`
//! (event-driven DEM: the event loop is `dusty_core::event_loop`), `dsmc_ntc` (NTC DSMC: the loop is `dusty_core::ntc`),
//! `trajectories` (the steady discrete trajectories method).

mod dem_exact;
mod dem_probe;
mod dsmc_ntc;
mod none;
mod trajectories;

pub use dem_exact::DemExactConfig;
pub use dem_probe::DemProbeConfig;
pub use dsmc_ntc::DsmcNtcConfig;
pub use none::{NoCollisions, NoCollisionsConfig};
pub use trajectories::{Trajectories, TrajectoriesConfig};
