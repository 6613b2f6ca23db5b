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

/// A parry shape in its own frame: the shape, its surface triangulation (vertices,
/// triangles) and its volume (m^3).
pub struct BodyShape {
    /// The shape.
    pub shape: SharedShape,
    /// The surface as triangles, for the diagnostics.
    pub surface: (Vec<Vector>, Vec<[u32; 3]>),
    /// The enclosed volume (m^3).
    pub volume: f64,
}

/// The keys of a placed parry body: where it sits and what its wall does. Every config
/// that [`placed_obstacle`] declares has them.
pub struct Placement<'a> {
    /// Position of the body's origin (m).
    pub center: &'a [Length; 3],
    /// Axis-angle rotation (rad).
    pub rotation: &'a [Angle; 3],
    /// Centre of polar angles (m); default `center`.
    pub reference: &'a Option<[Length; 3]>,
    /// What a hit does.
    pub wall: &'a Plugin<dyn WallModelConfig>,
}

impl Placement<'_> {
    /// Builds the obstacle parts of `body` placed here.
    pub fn parts(&self, ctx: &BuildCtx, body: BodyShape) -> Result<ObstacleParts, ParamError> {
        parts(
            ctx,
            body,
            pose(self.center, self.rotation),
            self.reference,
            self.wall,
        )
    }
}

/// Builds the obstacle parts of a parry body at `pose`: the reference length is half the
/// body's width across the stream (the larger of its y and z extents), the centre of
/// polar angles `reference` or the body's position.
pub fn parts(
    ctx: &BuildCtx,
    body: BodyShape,
    pose: Pose,
    reference: &Option<[Length; 3]>,
    wall: &Plugin<dyn WallModelConfig>,
) -> Result<ObstacleParts, ParamError> {
    let BodyShape {
        shape,
        surface,
        volume,
    } = body;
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

/// Declares the config of a placed parry body: the struct as written (its shape's keys),
/// followed by the keys every placed body shares, `center`, `rotation`, `reference` and
/// `wall` (see [`Placement`]), and its `placement()`.
macro_rules! placed_obstacle {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $( $(#[$field_meta:meta])* pub $field:ident : $ty:ty, )*
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            $( $(#[$field_meta])* pub $field: $ty, )*
            /// Position (m).
            #[serde(default)]
            pub center: [dusty_core::units::Length; 3],
            /// Axis-angle rotation (rad).
            #[serde(default)]
            pub rotation: [dusty_core::units::Angle; 3],
            /// Centre of polar angles (m); default `center`.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub reference: Option<[dusty_core::units::Length; 3]>,
            /// What a hit does.
            pub wall: dusty_core::registry::Plugin<dyn dusty_core::plugin::WallModelConfig>,
        }

        impl $name {
            /// Its placement keys.
            fn placement(&self) -> $crate::obstacles::placement::Placement<'_> {
                $crate::obstacles::placement::Placement {
                    center: &self.center,
                    rotation: &self.rotation,
                    reference: &self.reference,
                    wall: &self.wall,
                }
            }
        }
    };
}
pub(crate) use placed_obstacle;
