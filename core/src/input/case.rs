//! The case file's schema: what each table holds, its units and defaults.
//!
//! A table with a `type` key selects a plugin by name (its other keys are the plugin's);
//! every other table is fixed here. Unknown keys are rejected everywhere. After
//! [`Case::resolve`] every default is filled in, and serializing the case gives the
//! resolved `case.toml` written with each run (plain SI numbers).

use crate::plugin::{
    CollisionDetectorConfig, DiagnosticConfig, DomainConfig, DragLawConfig, GasFieldConfig,
    HeatLawConfig, IntegratorConfig, ObstacleConfig,
};
use crate::registry::Plugin;
use crate::units::{Acceleration, Density, Length, Ratio, SpecificHeat, Speed, Temperature, Time};
use serde::{Deserialize, Serialize};

/// A whole case file.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// `[run]`: time step, number of steps, seed.
    pub run: RunConfig,
    /// `[domain]`: the box and its boundaries.
    pub domain: Plugin<dyn DomainConfig>,
    /// `[particles]`: the one species of a single-species case.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub particles: Option<SpeciesConfig>,
    /// `[[species]]`: several species (instead of `[particles]`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub species: Vec<SpeciesConfig>,
    /// `[gas]`: the carrying gas; default `none` (vacuum).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gas: Option<Plugin<dyn GasFieldConfig>>,
    /// `[forces]`: drag, heat, radiation, rotation, lift, gravity.
    #[serde(default)]
    pub forces: ForcesConfig,
    /// `[integrator]`: default `exponential`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integrator: Option<Plugin<dyn IntegratorConfig>>,
    /// `[collisions]`: the collision detector; default `none`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub collisions: Option<Plugin<dyn CollisionDetectorConfig>>,
    /// `[obstacle]`: the body; absent for no obstacle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obstacle: Option<Plugin<dyn ObstacleConfig>>,
    /// `[output]`: where and how often.
    #[serde(default)]
    pub output: OutputConfig,
    /// `[[diagnostics]]`: default `energy` and `collision_angles`, and `surface` with an
    /// obstacle and an inflow.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diagnostics: Option<Vec<Plugin<dyn DiagnosticConfig>>>,
    /// `[coupling]`: one-way (default: the gas acts on the particles only) or two-way
    /// (the particles' drag and heat act on a solved gas too).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coupling: Option<CouplingConfig>,
}

/// How the particles and the gas act on each other.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CouplingMode {
    /// The gas acts on the particles; the particles leave the gas as it is.
    #[default]
    OneWay,
    /// The particles' momentum and energy exchange with the gas are sources of the gas's
    /// equations, iterated with the particle run to a fixed point (docs/theory.md
    /// section 14). Needs a gas that is solved here (`euler_hll`).
    TwoWay,
}

/// `[coupling]`.
///
/// ```toml
/// [coupling]
/// mode = "two_way"
/// start = "110 us"     # the sources are averaged from here to the run's end
/// relaxation = 0.5     # S <- S + 0.5 (S_new - S)
/// tolerance = 0.05     # converged when the sources and the surface rates change less
/// iterations = 8       # particle runs at most
/// ```
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingConfig {
    /// `one_way` or `two_way`.
    pub mode: CouplingMode,
    /// Start of the window over which the particles' sources are averaged (s); default half
    /// the run (with a `surface` diagnostic, its start).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<Time>,
    /// Under-relaxation w of the sources, in (0, 1]: S_(k+1) = S_k + w (S_new - S_k).
    #[serde(default = "default_relaxation")]
    pub relaxation: Ratio,
    /// Converged when the relative change of the sources (their root mean square over the
    /// cells) and of the surface's real impact rate and energy rate are all below it
    /// (default 0.05). The sources' change has a floor, the particles' statistical noise:
    /// about 0.048 in the README's main scene (probe DEM, F = 1000, 180 x 180 cells).
    #[serde(default = "default_coupling_tolerance")]
    pub tolerance: Ratio,
    /// The most particle runs (the first is the one-way run); not converged by then is a
    /// warning, and the outputs are the last run's.
    #[serde(default = "default_coupling_iterations")]
    pub iterations: u32,
}

fn default_relaxation() -> Ratio {
    Ratio::new(0.5)
}

fn default_coupling_tolerance() -> Ratio {
    Ratio::new(0.05)
}

fn default_coupling_iterations() -> u32 {
    8
}

/// `[run]`.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// Time step dt (s).
    pub dt: Time,
    /// Number of steps (at least 1).
    pub steps: u64,
    /// Seed of every random stream (default 1).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// The most computational particles the run may hold (default 1e8, about 6 GB); a
    /// fill, or one step's inflow, that would exceed it is an error at load, and an inflow
    /// that outgrows it during the run stops the run with an error (and the outputs of the
    /// steps before), not an out-of-memory crash.
    #[serde(default = "default_max_particles")]
    pub max_particles: u64,
}

fn default_seed() -> u64 {
    1
}

/// The default of `[run] max_particles`: 1e8 computational particles.
pub const MAX_PARTICLES: u64 = 100_000_000;

fn default_max_particles() -> u64 {
    MAX_PARTICLES
}

/// One species: `[particles]` or an entry of `[[species]]`.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeciesConfig {
    /// Name used in outputs (default `particles`, or `species<k>`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The material.
    pub material: MaterialConfig,
    /// Particle diameter d (m).
    pub diameter: Length,
    /// Initial and inflow temperature (K); default 293.15 K, or the gas temperature.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature: Option<Temperature>,
    /// Initial fill of the domain.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fill: Option<FillConfig>,
    /// Inflow through the domain's `inflow` face.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inflow: Option<InflowConfig>,
    /// Initial particles from a CSV file (relative to the case file): one computational
    /// particle per row, header `x,y,z,vx,vy,vz` (m, m/s); see `input::read_particles`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
}

/// `material = { ... }` of a species.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialConfig {
    /// Density rho_p (kg/m^3).
    pub density: Density,
    /// Specific heat capacity c_p (J/(kg K)).
    pub heat_capacity: SpecificHeat,
    /// Grey-body emissivity in [0, 1]; required when radiation is on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub emissivity: Option<Ratio>,
    /// Melting temperature (K).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub melting_point: Option<Temperature>,
}

/// How initial velocity directions are drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Directions {
    /// Uniform on the unit sphere.
    #[default]
    Isotropic,
}

/// `fill = { ... }`: particles placed uniformly at random without overlaps at t = 0, with
/// equal speeds.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FillConfig {
    /// Volume fraction C_V of real particles, in (0, 0.64] (random close packing).
    pub volume_fraction: Ratio,
    /// Speed of every particle (m/s).
    pub speed: Speed,
    /// Directions of the velocities.
    #[serde(default)]
    pub directions: Directions,
    /// A velocity added to every particle (m/s).
    #[serde(default)]
    pub drift: [Speed; 3],
}

/// `inflow = { ... }`: particles entering through the `inflow` face.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InflowConfig {
    /// Volume fraction C_V0 of real particles in the incoming stream.
    pub volume_fraction: Ratio,
    /// Velocity of the incoming particles (m/s); default the gas's free stream.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[Speed; 3]>,
}

/// `[forces]`.
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForcesConfig {
    /// Drag law; default `stokes` when the scene has a gas, nothing in vacuum.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drag: Option<Plugin<dyn DragLawConfig>>,
    /// Heat law; given, particle temperatures are tracked.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heat: Option<Plugin<dyn HeatLawConfig>>,
    /// Radiative exchange with surroundings; needs `heat`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radiation: Option<RadiationConfig>,
    /// Track particle rotation (torque from the gas, spin in collisions); default false
    /// unless a collision or wall model uses spin.
    #[serde(default)]
    pub rotation: bool,
    /// Rubinow-Keller lift F = pi a^3 rho_g (Omega_rel x (u - v)) on spinning particles;
    /// turns rotation on; needs a gas. Default false.
    #[serde(default)]
    pub lift: bool,
    /// Uniform body acceleration, e.g. gravity (m/s^2); default zero.
    #[serde(default)]
    pub gravity: [Acceleration; 3],
}

/// `radiation = { ... }` of `[forces]`.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RadiationConfig {
    /// Temperature of the surroundings (K).
    pub environment_temperature: Temperature,
}

/// `[output]`.
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// Output folder, relative to the working directory; default `out/<case name>`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dir: Option<String>,
    /// Steps between rows of time series (`energy.csv`); default steps / 100, at least 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub every: Option<u64>,
}

impl Case {
    /// The species configs, from `[particles]` or `[[species]]`, with their key paths.
    pub fn species_configs(&self) -> Vec<(String, &SpeciesConfig)> {
        match &self.particles {
            Some(p) => vec![("particles".to_string(), p)],
            None => self
                .species
                .iter()
                .enumerate()
                .map(|(k, s)| (format!("species[{k}]"), s))
                .collect(),
        }
    }

    /// Fills in every default, so that the case can be written back whole. `stem` is the
    /// case file's name without extension (for the default output folder).
    pub fn resolve(&mut self, stem: &str) -> Result<(), crate::build::ParamError> {
        let err = |key: &str, message: String| crate::build::ParamError {
            key: key.to_string(),
            message,
        };
        if self.gas.is_none() {
            self.gas = Some(Plugin::default_named("none").map_err(|m| err("gas", m))?);
        }
        if self.integrator.is_none() {
            self.integrator =
                Some(Plugin::default_named("exponential").map_err(|m| err("integrator", m))?);
        }
        if self.collisions.is_none() {
            self.collisions =
                Some(Plugin::default_named("none").map_err(|m| err("collisions", m))?);
        }
        let has_gas = self
            .gas
            .as_ref()
            .is_some_and(|g| g.typetag_name() != "none");
        if has_gas && self.forces.drag.is_none() {
            self.forces.drag =
                Some(Plugin::default_named("stokes").map_err(|m| err("forces.drag", m))?);
        }
        if self.diagnostics.is_none() {
            let mut names = vec!["energy", "collision_angles"];
            // `surface` normalises by the incoming stream: only with an inflow
            let inflow = self
                .particles
                .iter()
                .chain(&self.species)
                .any(|s| s.inflow.is_some());
            if self.obstacle.is_some() && inflow {
                names.push("surface");
            }
            let list = names
                .into_iter()
                .map(Plugin::default_named)
                .collect::<Result<Vec<_>, _>>()
                .map_err(|m| err("diagnostics", m))?;
            self.diagnostics = Some(list);
        }
        if self.output.dir.is_none() {
            self.output.dir = Some(format!("out/{stem}"));
        }
        if self.output.every.is_none() {
            self.output.every = Some((self.run.steps / 100).max(1));
        }
        Ok(())
    }
}
