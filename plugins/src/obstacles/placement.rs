//! Placement of a parry body: position, axis-angle rotation, the centre of polar angles.

use super::parry_body::{ParryBody, dv};
use dusty_core::Vec3;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{ObstacleParts, WallModelConfig};
use dusty_core::registry::Plugin;
use dusty_core::units::{Angle, Length};
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::shape::SharedShape;

/// The pose from a position and an axis-angle vector (rad).
pub fn pose(center: &[Length; 3], rotation: &[Angle; 3]) -> Pose {
    let c = Vec3::from_fn(|k, _| center[k].si());
    let r = Vec3::from_fn(|k, _| rotation[k].si());
    Pose::new(dv(&c), dv(&r))
}

/// Builds the obstacle parts of a parry body: the reference length is half the body's
/// width across the stream (the larger of its y and z extents), the centre of polar
/// angles `reference` or the body's position.
#[allow(clippy::too_many_arguments)]
pub fn parts(
    ctx: &BuildCtx,
    shape: SharedShape,
    pose: Pose,
    surface: (Vec<Vector>, Vec<[u32; 3]>),
    volume: f64,
    reference: &Option<[Length; 3]>,
    wall: &Plugin<dyn WallModelConfig>,
) -> Result<ObstacleParts, ParamError> {
    let bb = shape.compute_aabb(&pose);
    let length = 0.5 * (bb.maxs.y - bb.mins.y).max(bb.maxs.z - bb.mins.z);
    let r = match reference {
        Some(r) => Vec3::from_fn(|k, _| r[k].si()),
        None => Vec3::new(pose.translation.x, pose.translation.y, pose.translation.z),
    };
    let wall = wall.build(&ctx.child("wall"))?;
    Ok(ObstacleParts {
        body: std::sync::Arc::new(ParryBody::new(shape, pose, surface, volume, length, r)),
        wall,
    })
}
