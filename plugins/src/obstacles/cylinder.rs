//! `cylinder`: a circular cylinder of `radius` and `half_height` along its own y axis,
//! at `center`, rotated by `rotation` (axis-angle, rad; `[0, 0, "90 deg"]` puts the axis
//! along the stream, a flat face towards it).

use super::placement::{BodyShape, placed_obstacle};
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{ObstacleConfig, ObstacleParts};
use dusty_core::units::Length;
use parry3d_f64::shape::{Cylinder, SharedShape};

placed_obstacle! {
    /// Config of `cylinder`.
    pub struct CylinderConfig {
        /// Radius (m).
        pub radius: Length,
        /// Half the height along the body's y axis (m).
        pub half_height: Length,
    }
}

#[typetag::serde(name = "cylinder")]
impl ObstacleConfig for CylinderConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<ObstacleParts, ParamError> {
        let r = ctx.positive("radius", self.radius.si())?;
        let h = ctx.positive("half_height", self.half_height.si())?;
        let c = Cylinder::new(h, r);
        let surface = c.to_trimesh(256);
        let volume = std::f64::consts::PI * r * r * 2.0 * h;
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
    "cylinder",
    "a circular cylinder: radius, half_height, center, rotation (parry3d-f64)"
);
