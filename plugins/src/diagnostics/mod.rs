//! Diagnostics: `energy` (time series), `collision_angles` (histogram), `surface`
//! (impacts on the obstacle per polar-angle band, and `surface.vtp`), `concentration`
//! (particle density on a grid of cells), `vtk` (particle snapshots and the gas field for
//! ParaView).

mod collision_angles;
mod concentration;
mod energy;
mod surface;
mod vtk;

pub use collision_angles::{CollisionAngles, CollisionAnglesConfig};
pub use concentration::{CellGeometry, Concentration, ConcentrationConfig};
pub use energy::{Energy, EnergyConfig};
pub use surface::{Surface, SurfaceConfig};
pub use vtk::{Vtk, VtkConfig};
