//! Gas fields: `none` (vacuum: no drag, no sampling), `uniform`, and `shock_layer` (an
//! analytic flow around a sphere).

mod none;
mod shock_layer;
mod uniform;

pub use none::NoGasConfig;
pub use shock_layer::{ShockLayer, ShockLayerConfig};
pub use uniform::{UniformGas, UniformGasConfig};
