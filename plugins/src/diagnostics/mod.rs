//! Diagnostics: `energy` (time series), `collision_angles` (histogram), `surface`
//! (impacts on the obstacle per polar-angle band).

mod collision_angles;
mod energy;
mod surface;

pub use collision_angles::{CollisionAngles, CollisionAnglesConfig};
pub use energy::{Energy, EnergyConfig};
pub use surface::{Surface, SurfaceConfig};
