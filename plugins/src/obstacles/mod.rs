//! Obstacles: `sphere` (analytic, exact contact times on the particles' path polynomials),
//! and parry3d-f64 bodies (`parry_body.rs`): `cuboid`, `cylinder`, `cone`, `compound`,
//! `mesh` (STL/OBJ, read by `mesh_io.rs`), placed by `placement.rs`.

mod compound;
mod cone;
mod cuboid;
mod cylinder;
mod mesh;
pub mod mesh_io;
mod parry_body;
mod placement;
mod sphere;

pub use compound::{CompoundConfig, Part, PartShape};
pub use cone::ConeConfig;
pub use cuboid::CuboidConfig;
pub use cylinder::CylinderConfig;
pub use mesh::MeshConfig;
pub use parry_body::ParryBody;
pub use sphere::{SphereConfig, SphereObstacle};
