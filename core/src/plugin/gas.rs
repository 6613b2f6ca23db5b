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

    /// The cells on which the field takes the particles' sources, for a field solved here
    /// with them (two-way coupling: [`crate::exchange::GasSources`]); `None` (the default)
    /// for a field that cannot take them.
    fn source_grid(&self) -> Option<crate::exchange::RingGrid> {
        None
    }

    /// The field's state on each cell of [`GasField::source_grid`] (density (kg/m^3),
    /// axial and radial velocity (m/s), pressure (Pa)), from which the next solve of a
    /// coupled run starts; `None` (the default) where there is none.
    fn cell_states(&self) -> Option<Vec<[f64; 4]>> {
        None
    }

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

    /// Whether the field is solved here with the particles' sources of a two-way coupled
    /// run ([`crate::build::BuildCtx::particle_sources`]); false by default (a given
    /// field).
    fn takes_sources(&self) -> bool {
        false
    }

    /// What the scene builds first: the field, or, where it must be solved (a CFD solve,
    /// minutes), what will solve it. The scene solves it once every other table of the
    /// case has been built and checked, so that no input error waits on a solve. By
    /// default the field itself ([`GasFieldConfig::build`]).
    fn plan(&self, ctx: &BuildCtx) -> Result<GasPlan, ParamError> {
        Ok(match self.build(ctx)? {
            Some(g) => GasPlan::Ready(g),
            None => GasPlan::Vacuum,
        })
    }
}

/// A gas field to be solved: its parameters are checked, its free stream known.
pub trait GasSolve: fmt::Debug + Send {
    /// The free stream of the field to come.
    fn free_stream(&self) -> GasState;

    /// Solves the field; errors at `ctx` (the `[gas]` table).
    fn solve(self: Box<Self>, ctx: &BuildCtx) -> Result<Box<dyn GasField>, ParamError>;
}

/// What [`GasFieldConfig::plan`] gives.
#[derive(Debug)]
pub enum GasPlan {
    /// No gas (vacuum).
    Vacuum,
    /// The field, built.
    Ready(Box<dyn GasField>),
    /// The field, to be solved.
    Solve(Box<dyn GasSolve>),
}

impl GasPlan {
    /// The free stream of the field (built or to be solved); `None` in vacuum.
    pub fn free_stream(&self) -> Option<GasState> {
        match self {
            GasPlan::Vacuum => None,
            GasPlan::Ready(g) => Some(g.free_stream()),
            GasPlan::Solve(s) => Some(s.free_stream()),
        }
    }

    /// The field, solved now where it is to be solved; `None` in vacuum.
    pub fn field(self, ctx: &BuildCtx) -> Result<Option<Box<dyn GasField>>, ParamError> {
        match self {
            GasPlan::Vacuum => Ok(None),
            GasPlan::Ready(g) => Ok(Some(g)),
            GasPlan::Solve(s) => s.solve(ctx).map(Some),
        }
    }
}
super::plugin_kind!(GasFieldConfig, GasField);
