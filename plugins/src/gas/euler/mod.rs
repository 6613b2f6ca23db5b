//! The carrying phase solved in dusty: finite volumes for the Euler equations of a
//! perfect gas, used by the `euler_hll` gas field (`gas/euler_hll.rs`).
//!
//! - `flux`: HLL and HLLC fluxes and the exact Riemann solution that tests them (a 1-D
//!   Sod shock tube in its unit tests).
//! - `solver`: the steady axisymmetric (x, r) solver: MUSCL with van Albada's limiter,
//!   Heun's stages at local time steps, a ghost-cell immersed boundary for a body of
//!   revolution, grid sequencing; its tests check the sphere against Rayleigh's pitot
//!   formula, Billig's standoff and Rankine-Hugoniot on three grids.

pub mod flux;
pub mod solver;
