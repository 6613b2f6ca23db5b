//! `compound`: a union of simple shapes (`ball`, `cuboid`, `cylinder`, `cone`), each with
//! its own position and rotation, sharing one wall model. The volume is the sum of the
//! parts' (overlaps count twice: keep parts apart or accept the error in fill counts).

use super::placement::{BodyShape, parts, pose};
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{ObstacleConfig, ObstacleParts, WallModelConfig};
use dusty_core::registry::Plugin;
use dusty_core::units::{Angle, Length};
use parry3d_f64::math::Vector;
use parry3d_f64::shape::{Ball, Cone, Cuboid, Cylinder, SharedShape};
use serde::{Deserialize, Serialize};

/// The kinds of part.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PartShape {
    /// A ball: `radius`.
    Ball,
    /// A box: `half_extents`.
    Cuboid,
    /// A cylinder along the part's y axis: `radius`, `half_height`.
    Cylinder,
    /// A cone, apex towards the part's +y: `radius`, `half_height`.
    Cone,
}

/// One part: its shape, the shape's sizes, and its placement.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Part {
    /// The shape.
    pub shape: PartShape,
    /// Radius (m) of a ball, cylinder or cone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<Length>,
    /// Half extents (m) of a cuboid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_extents: Option<[Length; 3]>,
    /// Half height (m) of a cylinder or cone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_height: Option<Length>,
    /// Position (m).
    #[serde(default)]
    pub center: [Length; 3],
    /// Axis-angle rotation (rad).
    #[serde(default)]
    pub rotation: [Angle; 3],
}

/// Config of `compound`.
///
/// ```toml
/// [obstacle]
/// type = "compound"
/// parts = [
///   { shape = "ball", radius = "3 cm" },
///   { shape = "cylinder", radius = "3 cm", half_height = "4 cm", center = ["4 cm", 0, 0], rotation = [0, 0, "90 deg"] },
/// ]
/// wall = { type = "restitution", normal = 0.5 }
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompoundConfig {
    /// The parts.
    pub parts: Vec<Part>,
    /// Centre of polar angles (m); default the origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<[Length; 3]>,
    /// What a hit does.
    pub wall: Plugin<dyn WallModelConfig>,
}

#[typetag::serde(name = "compound")]
impl ObstacleConfig for CompoundConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<ObstacleParts, ParamError> {
        if self.parts.is_empty() {
            return Err(ctx.error("parts", "needs at least one part"));
        }
        let mut shapes = Vec::new();
        let mut vertices: Vec<Vector> = Vec::new();
        let mut tris: Vec<[u32; 3]> = Vec::new();
        let mut volume = 0.0;
        for (k, part) in self.parts.iter().enumerate() {
            let c = ctx.child(&format!("parts[{k}]"));
            let p = pose(&part.center, &part.rotation);
            let need = |x: Option<Length>, key: &str| -> Result<f64, ParamError> {
                match x {
                    Some(v) => c.positive(key, v.si()),
                    None => Err(c.error(
                        key,
                        format!("missing: a {:?} part needs `{key}`", part.shape),
                    )),
                }
            };
            let (shape, (v, t), vol) = match part.shape {
                PartShape::Ball => {
                    let r = need(part.radius, "radius")?;
                    let b = Ball::new(r);
                    (
                        SharedShape::new(b),
                        b.to_trimesh(64, 64),
                        4.0 / 3.0 * std::f64::consts::PI * r.powi(3),
                    )
                }
                PartShape::Cuboid => {
                    let he = part.half_extents.ok_or_else(|| {
                        c.error(
                            "half_extents",
                            "missing: a cuboid part needs `half_extents`",
                        )
                    })?;
                    let h: Vec<f64> = (0..3)
                        .map(|i| c.positive(&format!("half_extents[{i}]"), he[i].si()))
                        .collect::<Result<_, _>>()?;
                    let b = Cuboid::new(Vector::new(h[0], h[1], h[2]));
                    (
                        SharedShape::new(b),
                        b.to_trimesh(),
                        8.0 * h[0] * h[1] * h[2],
                    )
                }
                PartShape::Cylinder => {
                    let (r, h) = (
                        need(part.radius, "radius")?,
                        need(part.half_height, "half_height")?,
                    );
                    let b = Cylinder::new(h, r);
                    (
                        SharedShape::new(b),
                        b.to_trimesh(128),
                        std::f64::consts::PI * r * r * 2.0 * h,
                    )
                }
                PartShape::Cone => {
                    let (r, h) = (
                        need(part.radius, "radius")?,
                        need(part.half_height, "half_height")?,
                    );
                    let b = Cone::new(h, r);
                    (
                        SharedShape::new(b),
                        b.to_trimesh(128),
                        std::f64::consts::PI * r * r * 2.0 * h / 3.0,
                    )
                }
            };
            let base = vertices.len() as u32;
            vertices.extend(v.into_iter().map(|x| p.transform_point(x)));
            tris.extend(
                t.into_iter()
                    .map(|[a, b, c]| [a + base, b + base, c + base]),
            );
            volume += vol;
            shapes.push((p, shape));
        }
        let shape = SharedShape::compound(shapes);
        let identity = pose(&Default::default(), &Default::default());
        parts(
            ctx,
            BodyShape {
                shape,
                surface: (vertices, tris),
                volume,
            },
            identity,
            &self.reference,
            &self.wall,
        )
    }
}
dusty_core::register_plugin!(
    Obstacle,
    "compound",
    "a union of balls, cuboids, cylinders and cones (parry3d-f64)"
);
