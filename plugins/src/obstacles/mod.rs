//! Obstacles: `sphere` (exact contact times on the particles' path polynomials).

mod sphere;

pub use sphere::{SphereConfig, SphereObstacle};
