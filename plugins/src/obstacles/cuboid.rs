//! `cuboid`: a box with half extents (hx, hy, hz) about `center`, rotated by the
//! axis-angle vector `rotation` (rad).

use super::placement::{BodyShape, placed_obstacle};
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{ObstacleConfig, ObstacleParts};
use dusty_core::units::Length;
use parry3d_f64::math::Vector;
use parry3d_f64::shape::{Cuboid, SharedShape};

placed_obstacle! {
    /// Config of `cuboid`.
    ///
    /// ```toml
    /// [obstacle]
    /// type = "cuboid"
    /// half_extents = ["1 cm", "2 cm", "2 cm"]
    /// center = [0, 0, 0]
    /// rotation = [0, 0, 0]       # axis-angle (rad)
    /// wall = { type = "restitution", normal = 0.5 }
    /// ```
    pub struct CuboidConfig {
        /// Half extents along the body's axes (m).
        pub half_extents: [Length; 3],
    }
}

#[typetag::serde(name = "cuboid")]
impl ObstacleConfig for CuboidConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<ObstacleParts, ParamError> {
        let mut h = [0.0; 3];
        for (k, x) in h.iter_mut().enumerate() {
            *x = ctx.positive(&format!("half_extents[{k}]"), self.half_extents[k].si())?;
        }
        let c = Cuboid::new(Vector::new(h[0], h[1], h[2]));
        let surface = c.to_trimesh();
        let volume = 8.0 * h[0] * h[1] * h[2];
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
    "cuboid",
    "a box: half_extents, center, rotation (parry3d-f64)"
);
