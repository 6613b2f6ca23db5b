//! `hard_sphere`: the geometric cross-section of two solid spheres, sigma = pi (r_i + r_j)^2,
//! whatever their speed (docs/theory.md section 5): sigma g = pi (r_i + r_j)^2 |v_j - v_i|.

use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{CrossSection, CrossSectionConfig, PairSpeed};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Config of `hard_sphere`: `cross_section = { type = "hard_sphere" }` (no keys).
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HardSphereCrossSectionConfig {}

#[typetag::serde(name = "hard_sphere")]
impl CrossSectionConfig for HardSphereCrossSectionConfig {
    fn build(&self, _ctx: &BuildCtx) -> Result<Box<dyn CrossSection>, ParamError> {
        Ok(Box::new(HardSphereCrossSection))
    }
}
dusty_core::register_plugin!(
    CrossSection,
    "hard_sphere",
    "sigma = pi (r_i + r_j)^2: solid spheres touch when their centres are r_i + r_j apart"
);

/// sigma g = pi (r_i + r_j)^2 g (m^3/s).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HardSphereCrossSection;

impl CrossSection for HardSphereCrossSection {
    fn sigma_g(&self, pairs: &[PairSpeed], out: &mut [f64]) {
        for (p, sg) in pairs.iter().zip(out) {
            *sg = PI * p.contact * p.contact * p.speed;
        }
    }

    /// pi (2 r)^2 g: the pairs' contact distance is at most 2 r.
    fn bound(&self, radius: f64, speed: f64) -> f64 {
        PI * 4.0 * radius * radius * speed
    }
}
