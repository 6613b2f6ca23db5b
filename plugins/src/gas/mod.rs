//! Gas fields: `none` (vacuum: no drag, no sampling), `uniform`, `shock_layer` (an
//! analytic flow around a sphere), and `grid` (a tabulated field from a file; its readers
//! in `grid_io`).

pub mod euler;
mod grid;
pub mod grid_io;
mod none;
mod shock_layer;
mod uniform;

pub use grid::{GridGas, GridGasConfig, GridGeometry};
pub use none::NoGasConfig;
pub use shock_layer::{ShockLayer, ShockLayerConfig};
pub use uniform::{UniformGas, UniformGasConfig};
