//! Cross-sections of DSMC pairs, sigma g as the NTC trials use it: `hard_sphere` (the
//! default of `dsmc_ntc`).

mod hard_sphere;

pub use hard_sphere::{HardSphereCrossSection, HardSphereCrossSectionConfig};
