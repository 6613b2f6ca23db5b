//! Drag laws (correction factor f = C_D Re / 24): `stokes`.

mod stokes;

pub use stokes::{Stokes, StokesConfig};
