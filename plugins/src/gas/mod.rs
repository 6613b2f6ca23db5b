//! Gas fields: `none` (vacuum: no drag, no sampling), `uniform`, `shock_layer` (an
//! analytic flow around a sphere), `grid` (a tabulated field from a file; its readers
//! in `grid_io`), and `euler_hll` (the flow around the sphere solved by `euler`, cached).

pub mod euler;
mod euler_hll;
mod grid;
pub mod grid_io;
mod none;
mod shock_layer;
mod uniform;

pub use euler_hll::{EulerHllConfig, FluxChoice};
pub use grid::{GridGas, GridGasConfig, GridGeometry};
pub use none::NoGasConfig;
pub use shock_layer::{ShockLayer, ShockLayerConfig};
pub use uniform::{UniformGas, UniformGasConfig};
