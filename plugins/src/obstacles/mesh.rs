//! `mesh`: a closed triangle mesh from an STL or OBJ file (relative to the case file),
//! scaled by `scale` (file units to metres), at `center`, rotated by `rotation`. The mesh
//! is oriented (parry's `TriMeshFlags::ORIENTED`) so that inside tests work; triangles
//! facing inwards (negative enclosed volume) are all flipped.

use super::mesh_io::{check_closed, read_mesh, signed_volume};
use super::parry_body::dv;
use super::placement::{BodyShape, placed_obstacle};
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{ObstacleConfig, ObstacleParts};
use dusty_core::units::Ratio;
use parry3d_f64::math::Vector;
use parry3d_f64::shape::{SharedShape, TriMesh, TriMeshFlags};

fn default_scale() -> Ratio {
    Ratio::new(1.0)
}

placed_obstacle! {
    /// Config of `mesh`.
    ///
    /// ```toml
    /// [obstacle]
    /// type = "mesh"
    /// file = "body.stl"
    /// scale = 1e-3             # the file is in millimetres
    /// wall = { type = "restitution", normal = 0.5 }
    /// ```
    pub struct MeshConfig {
        /// The mesh file, `.stl` or `.obj`.
        pub file: String,
        /// Metres per file unit.
        #[serde(default = "default_scale")]
        pub scale: Ratio,
    }
}

#[typetag::serde(name = "mesh")]
impl ObstacleConfig for MeshConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<ObstacleParts, ParamError> {
        let scale = ctx.positive("scale", self.scale.si())?;
        let path = ctx.case_dir.join(&self.file);
        let (v, mut t) = read_mesh(&path).map_err(|e| ctx.error("file", e))?;
        check_closed(&v, &t).map_err(|e| ctx.error("file", format!("{}: {e}", path.display())))?;
        let v: Vec<_> = v.into_iter().map(|p| p * scale).collect();
        let mut vol = signed_volume(&v, &t);
        if vol < 0.0 {
            for tri in &mut t {
                tri.swap(1, 2);
            }
            vol = -vol;
        }
        if vol == 0.0 {
            return Err(ctx.error(
                "file",
                format!(
                    "{} encloses no volume: a closed surface is needed",
                    path.display()
                ),
            ));
        }
        let vertices: Vec<Vector> = v.iter().map(dv).collect();
        let mesh = TriMesh::with_flags(vertices.clone(), t.clone(), TriMeshFlags::ORIENTED)
            .map_err(|e| {
                ctx.error(
                    "file",
                    format!("{}: not a usable mesh: {e:?}", path.display()),
                )
            })?;
        self.placement().parts(
            ctx,
            BodyShape {
                shape: SharedShape::new(mesh),
                surface: (vertices, t),
                volume: vol,
            },
        )
    }
}
dusty_core::register_plugin!(
    Obstacle,
    "mesh",
    "a closed triangle mesh from an STL or OBJ file (parry3d-f64)"
);
