//! Collision detectors: `none` (no inter-particle collisions), `dem_exact` and `dem_probe`
//! (event-driven DEM, engine in `dem/`), `dsmc_ntc` (NTC DSMC, engine in `dsmc/`),
//! `trajectories` (the steady discrete trajectories method).

pub mod dem;
mod dem_exact;
mod dem_probe;
pub mod dsmc;
mod dsmc_ntc;
mod none;
mod trajectories;

/// Asks the cache for the line at `p`: a hint, with no effect on results (none off
/// x86-64). The engines use it where they know which particles they will read next.
#[inline(always)]
pub(crate) fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: prefetching has no architectural effect and cannot fault.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p as *const i8)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

pub use dem_exact::{DemDetector, DemExactConfig};
pub use dem_probe::DemProbeConfig;
pub use dsmc_ntc::{DsmcDetector, DsmcNtcConfig};
pub use none::{NoCollisions, NoCollisionsConfig};
pub use trajectories::{Trajectories, TrajectoriesConfig};
