//! `cone`: a cone of base `radius` and `half_height`, apex towards its own +y, at `center`
//! (the middle of its height), rotated by `rotation` (axis-angle, rad; `[0, 0, "90 deg"]`
//! turns the apex upstream, towards -x).

use super::placement::{BodyShape, placed_obstacle};
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{ObstacleConfig, ObstacleParts};
use dusty_core::units::Length;
use parry3d_f64::shape::{Cone, SharedShape};

placed_obstacle! {
    /// Config of `cone`.
    pub struct ConeConfig {
        /// Base radius (m).
        pub radius: Length,
        /// Half the height (m).
        pub half_height: Length,
    }
}

#[typetag::serde(name = "cone")]
impl ObstacleConfig for ConeConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<ObstacleParts, ParamError> {
        let r = ctx.positive("radius", self.radius.si())?;
        let h = ctx.positive("half_height", self.half_height.si())?;
        let c = Cone::new(h, r);
        let surface = c.to_trimesh(256);
        let volume = std::f64::consts::PI * r * r * 2.0 * h / 3.0;
        self.placement().parts(
            ctx,
            BodyShape {
                shape: SharedShape::new(c),
                surface,
                volume,
            },
        )
    }
}
dusty_core::register_plugin!(
    Obstacle,
    "cone",
    "a cone: radius, half_height, center, rotation (parry3d-f64)"
);
