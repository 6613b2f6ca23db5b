//! `dem_exact`: the full-scale event-driven DEM, the paper's reference method. Every
//! computational particle is one real particle.

use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::event_loop::{Dem, DemParams};
use dusty_core::plugin::{CollisionDetector, CollisionDetectorConfig, CollisionModelConfig};
use dusty_core::registry::Plugin;
use dusty_core::units::{Ratio, Time};
use serde::{Deserialize, Serialize};

pub(crate) fn no_tc() -> Time {
    Time::new(0.0)
}

pub(crate) fn max_events() -> Ratio {
    Ratio::new(1000.0)
}

/// Builds the engine, validating the shared parameters.
pub(crate) fn engine(
    ctx: &BuildCtx,
    factor: f64,
    model: &Plugin<dyn CollisionModelConfig>,
    tc: Time,
    max_events: Ratio,
) -> Result<Dem, ParamError> {
    // in a sector, one rotated image of each particle near a side plane covers the pairs
    // across the sides only for an opening angle up to 90 degrees
    let angle = 360.0 * ctx.scene.angular_fraction;
    if ctx.scene.angular_fraction < 1.0 && angle > 90.0 + 1e-9 {
        return Err(ctx.error(
            "type",
            format!(
                "the DEM in a `sector` needs an opening angle of at most 90 deg (one rotated \
                 image of each particle near a side plane then covers the pairs across the \
                 sides), got {angle} deg: take a narrower [domain] angle, or a box"
            ),
        ));
    }
    let model = model.build(&ctx.child("model"))?;
    let tc = ctx.non_negative("tc", tc.si())?;
    let max_events = ctx.positive("max_events", max_events.si())?;
    Ok(Dem::new(
        DemParams {
            factor,
            tc,
            max_events,
        },
        model,
    ))
}

/// Config of `dem_exact`.
///
/// ```toml
/// [collisions]
/// type = "dem_exact"
/// model = { type = "hard_sphere", restitution = 0.5, friction = 0.0 }
/// tc = 0.0            # TC model time (s): elastic if either collided less than tc ago
/// max_events = 1000   # collisions per particle in one step before the run stops
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemExactConfig {
    /// The collision model.
    pub model: Plugin<dyn CollisionModelConfig>,
    /// TC model time (s); 0 is off.
    #[serde(default = "no_tc")]
    pub tc: Time,
    /// The most collisions per particle in a step.
    #[serde(default = "max_events")]
    pub max_events: Ratio,
}

#[typetag::serde(name = "dem_exact")]
impl CollisionDetectorConfig for DemExactConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn CollisionDetector>, ParamError> {
        Ok(Box::new(engine(
            ctx,
            1.0,
            &self.model,
            self.tc,
            self.max_events,
        )?))
    }
}
dusty_core::register_plugin!(
    CollisionDetector,
    "dem_exact",
    "event-driven DEM, full scale: exact contact times, one chronological queue per step"
);
