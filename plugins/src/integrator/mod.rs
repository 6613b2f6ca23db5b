//! Integrators: `exponential` (exact for linear drag over a step; stiff-stable).

mod exponential;

pub use exponential::{Exponential, ExponentialConfig, phi1, phi2};
