//! Gas fields: `none` (vacuum: no drag, no sampling) and `uniform`.

mod none;
mod uniform;

pub use none::NoGasConfig;
pub use uniform::{UniformGas, UniformGasConfig};
