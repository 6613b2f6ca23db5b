//! `uniform`: the same gas state everywhere.
//!
//! The state comes either from the International Standard Atmosphere at `altitude`
//! (geopotential, m) or from `temperature` and `pressure` (or `density`); the velocity
//! either as `velocity` or as `mach` times the sound speed along `direction` (default +x).
//! Viscosity follows Sutherland's law unless given; conductivity is mu c_p / Pr.

use super::{FreeStreamKeys, default_gamma, default_gas_constant, default_prandtl};
use dusty_core::Vec3;
use dusty_core::air;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{GasField, GasFieldConfig, GasState};
use dusty_core::units::{
    Density, Length, Pressure, Ratio, SpecificHeat, Speed, Temperature, Viscosity,
};
use serde::{Deserialize, Serialize};

/// Config of gas `uniform`.
///
/// ```toml
/// [gas]
/// type = "uniform"
/// altitude = "10 km"   # ISA: T = 223.15 K, p = 26436 Pa
/// mach = 6.0           # along direction, default [1, 0, 0]
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UniformGasConfig {
    /// Geopotential altitude in the ISA (m), instead of temperature and pressure.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub altitude: Option<Length>,
    /// Temperature (K).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature: Option<Temperature>,
    /// Pressure (Pa).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure: Option<Pressure>,
    /// Density (kg/m^3), instead of pressure.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density: Option<Density>,
    /// Velocity (m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[Speed; 3]>,
    /// Mach number, instead of velocity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mach: Option<Ratio>,
    /// Direction of the flow for `mach` (normalised; default +x).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<[Ratio; 3]>,
    /// Dynamic viscosity (Pa s); default Sutherland's law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscosity: Option<Viscosity>,
    /// Ratio of specific heats.
    #[serde(default = "default_gamma")]
    pub gamma: Ratio,
    /// Specific gas constant (J/(kg K)).
    #[serde(default = "default_gas_constant")]
    pub gas_constant: SpecificHeat,
    /// Prandtl number.
    #[serde(default = "default_prandtl")]
    pub prandtl: Ratio,
}

#[typetag::serde(name = "uniform")]
impl GasFieldConfig for UniformGasConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Option<Box<dyn GasField>>, ParamError> {
        let super::PerfectGas {
            gamma,
            r,
            prandtl: pr,
        } = super::gas_constants(ctx, self.gamma, self.gas_constant, self.prandtl)?;
        let (t, p) = FreeStreamKeys {
            altitude: self.altitude,
            temperature: self.temperature,
            pressure: self.pressure,
            density: self.density,
        }
        .temperature_pressure(ctx, r)?;
        let mu = match self.viscosity {
            Some(m) => ctx.positive("viscosity", m.si())?,
            None => air::sutherland(t),
        };
        let mut state = air::perfect_gas(t, p, Vec3::zeros(), gamma, r, pr, mu);
        state.velocity = match (self.velocity, self.mach) {
            (Some(v), None) => Vec3::from_fn(|k, _| v[k].si()),
            (None, Some(m)) => {
                let m = ctx.non_negative("mach", m.si())?;
                let d = self
                    .direction
                    .map_or(Vec3::x(), |d| Vec3::from_fn(|k, _| d[k].si()));
                if d.norm() == 0.0 {
                    return Err(ctx.error("direction", "must not be the zero vector"));
                }
                m * state.sound_speed * d.normalize()
            }
            (Some(_), Some(_)) => {
                return Err(ctx.error("mach", "give `velocity` or `mach`, not both"));
            }
            (None, None) => Vec3::zeros(),
        };
        Ok(Some(Box::new(UniformGas { state })))
    }
}
dusty_core::register_plugin!(
    GasField,
    "uniform",
    "the same gas everywhere: ISA altitude and Mach, or temperature, pressure, velocity"
);

/// A gas in the same state everywhere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UniformGas {
    /// The state.
    pub state: GasState,
}

impl GasField for UniformGas {
    fn sample(&self, _points: &[Vec3], out: &mut [GasState]) {
        out.fill(self.state);
    }

    fn uniform_state(&self) -> Option<GasState> {
        Some(self.state)
    }

    fn free_stream(&self) -> GasState {
        self.state
    }
}
