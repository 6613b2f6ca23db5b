//! What a hit on the obstacle does to a particle.

use crate::build::{BuildCtx, ParamError};
use crate::math::Vec3;
use std::fmt;

/// One hit of a sphere on the obstacle, updated in place by the wall model.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WallImpact {
    /// Unit normal pointing into the wall (minus the body's outward normal).
    pub n: Vec3,
    /// Velocity (m/s); v.n > 0 for a particle moving into the wall.
    pub v: Vec3,
    /// Angular velocity (rad/s).
    pub w: Vec3,
    /// Mass (kg).
    pub m: f64,
    /// Radius (m).
    pub a: f64,
    /// Output: kinetic energy lost (J), one real particle.
    pub dissipated: f64,
}

/// A wall model: reflects a batch of wall impacts.
pub trait WallModel: Send + Sync + fmt::Debug {
    /// Updates velocity and spin of every impact, setting `dissipated`.
    fn reflect(&self, impacts: &mut [WallImpact]);

    /// Whether the model uses angular velocities.
    fn uses_spin(&self) -> bool {
        false
    }
}

/// Config of a [`WallModel`] (`wall` of an obstacle).
#[typetag::serde(tag = "type")]
pub trait WallModelConfig: fmt::Debug + Send + Sync {
    /// Builds the model.
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn WallModel>, ParamError>;
}
super::plugin_kind!(WallModelConfig, WallModel);
