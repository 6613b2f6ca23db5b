//! Diagnostics: `energy` (time series) and `collision_angles` (histogram).

mod collision_angles;
mod energy;

pub use collision_angles::{CollisionAngles, CollisionAnglesConfig};
pub use energy::{Energy, EnergyConfig};
