//! Restitution laws: `constant` and `thornton` (elastic-perfectly plastic spheres).

mod constant;
mod thornton;

pub use constant::{Constant, ConstantConfig};
pub use thornton::{Thornton, ThorntonConfig, thornton};
