//! `cone`: a cone of base `radius` and `half_height`, apex towards its own +y, at `center`
//! (the middle of its height), rotated by `rotation` (axis-angle, rad; `[0, 0, "90 deg"]`
//! turns the apex upstream, towards -x).

use super::placement::{parts, pose};
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{ObstacleConfig, ObstacleParts, WallModelConfig};
use dusty_core::registry::Plugin;
use dusty_core::units::{Angle, Length};
use parry3d_f64::shape::{Cone, SharedShape};
use serde::{Deserialize, Serialize};

/// Config of `cone`.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConeConfig {
    /// Base radius (m).
    pub radius: Length,
    /// Half the height (m).
    pub half_height: Length,
    /// Position (m).
    #[serde(default)]
    pub center: [Length; 3],
    /// Axis-angle rotation (rad).
    #[serde(default)]
    pub rotation: [Angle; 3],
    /// Centre of polar angles (m); default `center`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<[Length; 3]>,
    /// What a hit does.
    pub wall: Plugin<dyn WallModelConfig>,
}

#[typetag::serde(name = "cone")]
impl ObstacleConfig for ConeConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<ObstacleParts, ParamError> {
        let r = ctx.positive("radius", self.radius.si())?;
        let h = ctx.positive("half_height", self.half_height.si())?;
        let c = Cone::new(h, r);
        let surface = c.to_trimesh(256);
        let volume = std::f64::consts::PI * r * r * 2.0 * h / 3.0;
        parts(
            ctx,
            SharedShape::new(c),
            pose(&self.center, &self.rotation),
            surface,
            volume,
            &self.reference,
            &self.wall,
        )
    }
}
dusty_core::register_plugin!(
    Obstacle,
    "cone",
    "a cone: radius, half_height, center, rotation (parry3d-f64)"
);
