//! Drag on a sphere particle.
//!
//! The force on a particle of diameter d at relative velocity w = u - v is
//! `F = 0.5 rho_g C_D (pi d^2 / 4) |w| w = 3 pi mu d f w` with the correction factor
//! `f = C_D Re / 24` (f = 1 is Stokes drag). Laws return f, which stays finite as Re -> 0.

use crate::build::{BuildCtx, ParamError};
use std::fmt;

/// The flow around one particle, as a drag law needs it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DragInput {
    /// Particle Reynolds number Re = rho_g |w| d / mu.
    pub re: f64,
    /// Relative Mach number M = |w| / a_g.
    pub mach: f64,
    /// Temperature ratio T_p / T_g.
    pub temp_ratio: f64,
    /// Ratio of specific heats of the gas.
    pub gamma: f64,
}

/// A drag law: correction factors f = C_D Re / 24 for a batch of particles.
pub trait DragLaw: Send + Sync + fmt::Debug {
    /// f for each input into `out` (same length).
    fn correction(&self, inputs: &[DragInput], out: &mut [f64]);

    /// True if f = 1 for every input (Stokes drag): the drag is linear in w, and an
    /// integrator may skip computing Re and M.
    fn is_stokes(&self) -> bool {
        false
    }
}

/// Config of a [`DragLaw`] (`[forces] drag`).
#[typetag::serde(tag = "type")]
pub trait DragLawConfig: fmt::Debug + Send + Sync {
    /// Builds the law.
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn DragLaw>, ParamError>;
}
super::plugin_kind!(DragLawConfig, DragLaw);
