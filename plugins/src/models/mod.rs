//! Collision models: `hard_sphere` (restitution and Coulomb friction, docs/theory.md section 6).

pub mod hard_sphere;

pub use hard_sphere::{HardSphere, HardSphereConfig, Restitution};
