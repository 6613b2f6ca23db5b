//! Wall models: `restitution` (normal and tangential coefficients) and
//! `hard_sphere_wall` (docs/theory.md section 6 with the wall as the second body).

mod hard_sphere_wall;
mod restitution;

pub use hard_sphere_wall::{HardSphereWall, HardSphereWallConfig};
pub use restitution::{RestitutionWall, RestitutionWallConfig};
