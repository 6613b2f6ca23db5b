//! Diagnostics: `energy` (time series), `collision_angles` (histogram), `surface`
//! (impacts on the obstacle per polar-angle band), `concentration` (particle density on a
//! grid of cells).

mod collision_angles;
mod concentration;
mod energy;
mod surface;

pub use collision_angles::{CollisionAngles, CollisionAnglesConfig};
pub use concentration::{CellGeometry, Concentration, ConcentrationConfig};
pub use energy::{Energy, EnergyConfig};
pub use surface::{Surface, SurfaceConfig};
