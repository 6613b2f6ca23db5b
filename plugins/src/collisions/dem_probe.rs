//! `dem_probe`: the DEM with probe particles. One computational particle stands for F
//! real ones; it moves like one real particle, and two probes collide at the distance
//! sqrt(F) (r_i + r_j), so that a probe meets others as often as a real particle does
//! (collision frequency n sigma g: n / F times F sigma). Totals (dissipation, surface
//! fluxes) count each computational event F times.

use super::dem_exact::{engine, max_events, no_tc};
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{CollisionDetector, CollisionDetectorConfig, CollisionModelConfig};
use dusty_core::registry::Plugin;
use dusty_core::units::{Ratio, Time};
use serde::{Deserialize, Serialize};

/// Config of `dem_probe`.
///
/// ```toml
/// [collisions]
/// type = "dem_probe"
/// factor = 8          # F, real particles per probe particle, >= 1
/// model = { type = "hard_sphere", restitution = 0.5 }
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemProbeConfig {
    /// F >= 1.
    pub factor: Ratio,
    /// The collision model.
    pub model: Plugin<dyn CollisionModelConfig>,
    /// TC model time (s); 0 is off.
    #[serde(default = "no_tc")]
    pub tc: Time,
    /// The most collisions per particle in a step.
    #[serde(default = "max_events")]
    pub max_events: Ratio,
}

#[typetag::serde(name = "dem_probe")]
impl CollisionDetectorConfig for DemProbeConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn CollisionDetector>, ParamError> {
        let f = ctx.at_least("factor", self.factor.si(), 1.0)?;
        Ok(Box::new(engine(
            ctx,
            f,
            &self.model,
            self.tc,
            self.max_events,
        )?))
    }
}
dusty_core::register_plugin!(
    CollisionDetector,
    "dem_probe",
    "event-driven DEM with probe particles: F real per computational, contact distance x sqrt(F)"
);
