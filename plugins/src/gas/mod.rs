//! Gas fields: `none` (vacuum: no drag, no sampling), `uniform`, `shock_layer` (an
//! analytic flow around a sphere), `grid` (a tabulated field from a file; its readers
//! in `grid_io`), and `euler_hll` (the flow around the sphere solved by `euler`, cached).

pub mod euler;
mod euler_hll;
mod grid;
pub mod grid_io;
mod none;
mod shock_layer;
mod uniform;

pub use euler_hll::{EulerHllConfig, FluxChoice};
pub use grid::{GridGas, GridGasConfig, GridGeometry};
pub use none::NoGasConfig;
pub use shock_layer::{ShockLayer, ShockLayerConfig};
pub use uniform::{UniformGas, UniformGasConfig};

use dusty_core::air;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::units::{Density, Length, Pressure, Ratio, SpecificHeat, Temperature};

/// Default ratio of specific heats: air's, 1.4.
pub(crate) fn default_gamma() -> Ratio {
    Ratio::new(air::GAMMA)
}

/// Default specific gas constant: air's, 287.05 J/(kg K).
pub(crate) fn default_gas_constant() -> SpecificHeat {
    SpecificHeat::new(air::R_AIR)
}

/// Default Prandtl number: air's, 0.72.
pub(crate) fn default_prandtl() -> Ratio {
    Ratio::new(air::PRANDTL)
}

/// The perfect gas's constants of a config, checked: (gamma > 1, R > 0 (J/(kg K)),
/// Pr > 0), from its keys `gamma`, `gas_constant` and `prandtl`.
pub(crate) fn gas_constants(
    ctx: &BuildCtx,
    gamma: Ratio,
    gas_constant: SpecificHeat,
    prandtl: Ratio,
) -> Result<PerfectGas, ParamError> {
    Ok(PerfectGas {
        gamma: ctx.above("gamma", gamma.si(), 1.0)?,
        r: ctx.positive("gas_constant", gas_constant.si())?,
        prandtl: ctx.positive("prandtl", prandtl.si())?,
    })
}

/// The constants of a perfect gas: p = rho R T, c_p = gamma R / (gamma - 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerfectGas {
    /// gamma, the ratio of specific heats (> 1).
    pub gamma: f64,
    /// R, the specific gas constant (J/(kg K)).
    pub r: f64,
    /// The Prandtl number Pr = mu c_p / k.
    pub prandtl: f64,
}

impl PerfectGas {
    /// Dry air: gamma 1.4, R 287.05 J/(kg K), Pr 0.72 ([`dusty_core::air`]).
    pub const AIR: PerfectGas = PerfectGas {
        gamma: dusty_core::air::GAMMA,
        r: dusty_core::air::R_AIR,
        prandtl: dusty_core::air::PRANDTL,
    };
}

/// The keys that give a free stream's thermodynamic state: the International Standard
/// Atmosphere at a geopotential `altitude`, or `temperature` with `pressure` or `density`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FreeStreamKeys {
    /// Geopotential altitude (m).
    pub altitude: Option<Length>,
    /// Temperature (K).
    pub temperature: Option<Temperature>,
    /// Pressure (Pa).
    pub pressure: Option<Pressure>,
    /// Density (kg/m^3), instead of pressure: p = rho R T.
    pub density: Option<Density>,
}

impl FreeStreamKeys {
    /// The free stream's (T (K), p (Pa)), with `r` the gas constant (J/(kg K)) for a
    /// state given by its density; an error naming the key where the keys are missing,
    /// contradict each other or lie out of range.
    pub fn temperature_pressure(&self, ctx: &BuildCtx, r: f64) -> Result<(f64, f64), ParamError> {
        match (self.altitude, self.temperature, self.pressure, self.density) {
            (Some(h), None, None, None) => isa(ctx, h),
            (Some(_), ..) => Err(ctx.error(
                "altitude",
                "give either `altitude` or `temperature` with `pressure` or `density`, not both",
            )),
            (None, Some(t), Some(p), None) => Ok((
                ctx.positive("temperature", t.si())?,
                ctx.positive("pressure", p.si())?,
            )),
            (None, Some(t), None, Some(rho)) => {
                let t = ctx.positive("temperature", t.si())?;
                Ok((t, ctx.positive("density", rho.si())? * r * t))
            }
            (None, Some(_), Some(_), Some(_)) => {
                Err(ctx.error("density", "give `pressure` or `density`, not both"))
            }
            _ => Err(ctx.error(
                "temperature",
                "missing: give `altitude`, or `temperature` with `pressure` or `density`",
            )),
        }
    }
}

/// (T (K), p (Pa)) of the International Standard Atmosphere at geopotential altitude `h`;
/// an error naming `altitude` outside it.
pub(crate) fn isa(ctx: &BuildCtx, h: Length) -> Result<(f64, f64), ParamError> {
    air::isa(h.si()).ok_or_else(|| {
        ctx.error(
            "altitude",
            format!(
                "must lie in the standard atmosphere, -610 m to {} m, got {}",
                air::ISA_TOP,
                dusty_core::units::shown(h.si())
            ),
        )
    })
}
