//! The carrying phase solved in dusty (issue 8, in progress): finite volumes for the
//! Euler equations of a perfect gas. `flux`: HLL and HLLC fluxes and the exact Riemann
//! solution that tests them (a 1-D Sod shock tube in its unit tests). The axisymmetric
//! solver and the `euler_hll` gas field that will use them are not written yet.

pub mod flux;
pub mod solver;
