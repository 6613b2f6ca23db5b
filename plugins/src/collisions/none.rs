//! `none`: no inter-particle collisions. Particles fly independently (through the gas, if
//! any); hits on an obstacle are handled during advection by the core. Builds no cell list.

use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{CollisionDetector, CollisionDetectorConfig};
use dusty_core::units::Ratio;
use serde::{Deserialize, Serialize};

fn default_factor() -> Ratio {
    Ratio::new(1.0)
}

/// Config of `none`.
///
/// ```toml
/// [collisions]
/// type = "none"
/// factor = 1.0   # real particles per computational particle, F >= 1
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoCollisionsConfig {
    /// Real particles per computational particle, F >= 1.
    #[serde(default = "default_factor")]
    pub factor: Ratio,
}

#[typetag::serde(name = "none")]
impl CollisionDetectorConfig for NoCollisionsConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn CollisionDetector>, ParamError> {
        let f = ctx.at_least("factor", self.factor.si(), 1.0)?;
        Ok(Box::new(NoCollisions { weight: f }))
    }
}
dusty_core::register_plugin!(
    CollisionDetector,
    "none",
    "no inter-particle collisions (collisionless flight; walls only)"
);

/// The detector that finds nothing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoCollisions {
    /// F.
    pub weight: f64,
}

impl CollisionDetector for NoCollisions {
    fn weight(&self) -> f64 {
        self.weight
    }
}
