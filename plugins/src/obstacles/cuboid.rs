//! `cuboid`: a box with half extents (hx, hy, hz) about `center`, rotated by the
//! axis-angle vector `rotation` (rad).

use super::placement::{parts, pose};
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{ObstacleConfig, ObstacleParts, WallModelConfig};
use dusty_core::registry::Plugin;
use dusty_core::units::{Angle, Length};
use parry3d_f64::math::Vector;
use parry3d_f64::shape::{Cuboid, SharedShape};
use serde::{Deserialize, Serialize};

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
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CuboidConfig {
    /// Half extents along the body's axes (m).
    pub half_extents: [Length; 3],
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
    "cuboid",
    "a box: half_extents, center, rotation (parry3d-f64)"
);
