//! Convective heat exchange of a sphere particle.
//!
//! `q_c = pi d k_g Nu (T_g - T_p)` (W); a law gives the Nusselt number Nu.

use crate::build::{BuildCtx, ParamError};
use std::fmt;

/// The flow around one particle, as a heat law needs it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HeatInput {
    /// Particle Reynolds number.
    pub re: f64,
    /// Relative Mach number.
    pub mach: f64,
    /// Prandtl number of the gas.
    pub prandtl: f64,
}

/// A heat law: Nusselt numbers for a batch of particles.
pub trait HeatLaw: Send + Sync + fmt::Debug {
    /// Nu for each input into `out` (same length).
    fn nusselt(&self, inputs: &[HeatInput], out: &mut [f64]);
}

/// Config of a [`HeatLaw`] (`[forces] heat`).
#[typetag::serde(tag = "type")]
pub trait HeatLawConfig: fmt::Debug + Send + Sync {
    /// Builds the law.
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn HeatLaw>, ParamError>;
}
super::plugin_kind!(HeatLawConfig, HeatLaw);
