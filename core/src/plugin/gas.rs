//! The carrying gas: its state at points of space.

use crate::build::{BuildCtx, ParamError};
use crate::math::Vec3;
use std::fmt;

/// The local state of a perfect gas.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GasState {
    /// Velocity u (m/s).
    pub velocity: Vec3,
    /// Density rho_g (kg/m^3).
    pub density: f64,
    /// Temperature T_g (K).
    pub temperature: f64,
    /// Pressure p (Pa).
    pub pressure: f64,
    /// Dynamic viscosity mu (Pa s).
    pub viscosity: f64,
    /// Speed of sound a = sqrt(gamma R T) (m/s).
    pub sound_speed: f64,
    /// Thermal conductivity k = mu c_p / Pr (W/(m K)).
    pub conductivity: f64,
    /// Ratio of specific heats gamma.
    pub gamma: f64,
    /// Prandtl number Pr.
    pub prandtl: f64,
}

/// A gas field. `sample` is called for a batch of points at once.
pub trait GasField: Send + Sync + fmt::Debug {
    /// The gas state at each point of `points` (m) into `out` (same length).
    fn sample(&self, points: &[Vec3], out: &mut [GasState]);

    /// `Some(state)` if the field is the same everywhere: integrators then sample once.
    fn uniform_state(&self) -> Option<GasState> {
        None
    }

    /// The undisturbed upstream state (inflow velocity defaults and normalisations).
    fn free_stream(&self) -> GasState;

    /// Vorticity curl u (1/s) at each point, for particle rotation; zero by default.
    fn vorticity(&self, points: &[Vec3], out: &mut [Vec3]) {
        let _ = points;
        out.fill(Vec3::zeros());
    }
}

/// Config of a [`GasField`] (`[gas]` of a case file).
#[typetag::serde(tag = "type")]
pub trait GasFieldConfig: fmt::Debug + Send + Sync {
    /// Builds the field; `None` means that the scene has no gas (vacuum): the step then
    /// computes no drag and no heat exchange and samples nothing.
    fn build(&self, ctx: &BuildCtx) -> Result<Option<Box<dyn GasField>>, ParamError>;
}
super::plugin_kind!(GasFieldConfig, GasField);
