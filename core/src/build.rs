//! Building physics objects from their configs, and the errors that name the key at fault.
//!
//! A plugin config (deserialized from a case-file table) turns into its physics object in
//! `build(&self, ctx)`. The [`BuildCtx`] knows the dotted key path of the table being built
//! (`collisions.model`), so a plugin reports a bad parameter as
//! `ctx.error("restitution", "must lie in [0, 1], got 1.5")` and the loader turns the path
//! into the file's line. Plugins never see TOML.

use crate::math::{Aabb, Vec3};
use crate::species::SpeciesTable;
use std::fmt;
use std::path::Path;

/// A parameter that cannot be used: its full dotted key path and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    /// Dotted key path from the top of the case file (`collisions.model.restitution`).
    pub key: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "key `{}`: {}", self.key, self.message)
    }
}

impl std::error::Error for ParamError {}

/// The undisturbed particle stream of a scene with inflow (for normalisations).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FreeStream {
    /// Velocity of the incoming particles (m/s).
    pub velocity: Vec3,
    /// Volume fraction C_V0 of real particles.
    pub volume_fraction: f64,
    /// Number density of real particles n (1/m^3).
    pub number_density: f64,
    /// Mass of one particle (kg).
    pub mass: f64,
    /// Particle mass per volume of mixture, rho_p,inf = C_V0 rho_material (kg/m^3).
    pub density: f64,
}

impl FreeStream {
    /// Impact flux on a surface normal to the stream, N_inf = n V_inf (1/(m^2 s)).
    pub fn impact_flux(&self) -> f64 {
        self.number_density * self.velocity.norm()
    }

    /// Kinetic energy flux, Q_inf = 0.5 rho_p,inf V_inf^3 (W/m^2).
    pub fn energy_flux(&self) -> f64 {
        0.5 * self.density * self.velocity.norm().powi(3)
    }
}

/// What is known about the scene when a plugin is built.
#[derive(Clone, Debug)]
pub struct SceneInfo {
    /// Time step (s).
    pub dt: f64,
    /// Number of steps.
    pub steps: u64,
    /// The species table.
    pub species: SpeciesTable,
    /// The domain's bounding box (m), once the domain is built.
    pub bounds: Option<Aabb>,
    /// Whether the scene has a gas.
    pub has_gas: bool,
    /// Whether the scene has an obstacle.
    pub has_obstacle: bool,
    /// The particle stream at the inflow, if a species has one.
    pub free_stream: Option<FreeStream>,
    /// Whether the method is steady (weights are rates, 1/s).
    pub steady: bool,
    /// The most computational particles the run may hold (`[run] max_particles`).
    pub max_particles: u64,
    /// The domain's part of a full turn about the x axis (1 but for a `sector`), once the
    /// domain is built.
    pub angular_fraction: f64,
    /// The obstacle's geometry, once it is built (before the gas: a gas field may solve
    /// the flow around it).
    pub obstacle: Option<std::sync::Arc<dyn crate::plugin::Obstacle>>,
}

impl SceneInfo {
    /// A scene of `steps` steps of `dt` (s) of which nothing else is known yet: no
    /// species, domain, gas, obstacle or inflow, not steady, a full turn, and the default
    /// `max_particles` ([`crate::input::MAX_PARTICLES`]). The rest is set with the
    /// struct update syntax: `SceneInfo { has_gas: true, ..SceneInfo::new(1e-7, 1) }`.
    pub fn new(dt: f64, steps: u64) -> Self {
        Self {
            dt,
            steps,
            species: SpeciesTable::default(),
            bounds: None,
            has_gas: false,
            has_obstacle: false,
            free_stream: None,
            steady: false,
            max_particles: crate::input::MAX_PARTICLES,
            angular_fraction: 1.0,
            obstacle: None,
        }
    }
}

/// Context handed to `build`: where in the case file the config sits, and the scene so far.
#[derive(Clone, Debug)]
pub struct BuildCtx<'a> {
    path: String,
    /// The folder of the case file: relative file names in parameters are relative to it.
    pub case_dir: &'a Path,
    /// The scene so far.
    pub scene: &'a SceneInfo,
    /// True for `dusty check`: validate everything, build nothing heavy (no mesh loading,
    /// no flow solution).
    pub check_only: bool,
    /// The particles' sources for the gas, in a two-way coupled run after its first
    /// particle run (`None` otherwise); only the `[gas]` table sees them.
    pub particle_sources: Option<&'a crate::exchange::GasSources>,
}

impl<'a> BuildCtx<'a> {
    /// A context for the table at dotted path `path`.
    pub fn new(path: &str, case_dir: &'a Path, scene: &'a SceneInfo, check_only: bool) -> Self {
        Self {
            path: path.to_string(),
            case_dir,
            scene,
            check_only,
            particle_sources: None,
        }
    }

    /// The same context, with the particles' sources for the gas.
    pub fn with_sources(self, sources: Option<&'a crate::exchange::GasSources>) -> Self {
        Self {
            particle_sources: sources,
            ..self
        }
    }

    /// The dotted path of the table being built.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// The full path of `key` in this table.
    pub fn key(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else if key.is_empty() {
            self.path.clone()
        } else {
            format!("{}.{}", self.path, key)
        }
    }

    /// The context of the nested table `key`.
    pub fn child(&self, key: &str) -> BuildCtx<'a> {
        BuildCtx {
            path: self.key(key),
            ..self.clone()
        }
    }

    /// An error about `key` of this table.
    pub fn error(&self, key: &str, message: impl Into<String>) -> ParamError {
        ParamError {
            key: self.key(key),
            message: message.into(),
        }
    }

    /// `v > 0`, else an error naming `key` and `what` (its unit, say).
    pub fn positive(&self, key: &str, v: f64) -> Result<f64, ParamError> {
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.error(
                key,
                format!("must be positive, got {}", crate::units::shown(v)),
            ))
        }
    }

    /// The start of a diagnostic's sampling window, `t` (s): not negative and, for an
    /// unsteady method, before the run's end at steps x dt (else nothing is sampled and
    /// the output is all zeros); a steady method samples every hit whatever the start.
    pub fn sampling_start(&self, key: &str, t: f64) -> Result<f64, ParamError> {
        let t = self.non_negative(key, t)?;
        let end = self.scene.dt * self.scene.steps as f64;
        if !self.scene.steady && t >= end {
            // the end to 12 digits (300 steps of 1e-7 s end at 2.9999999999999997e-5 s)
            let shown: f64 = format!("{end:.11e}").parse().unwrap_or(end);
            return Err(self.error(
                key,
                format!(
                    "must be before the run's end at {shown:e} s ({} steps of {:e} s), got {t:e} s: nothing would be sampled",
                    self.scene.steps, self.scene.dt
                ),
            ));
        }
        Ok(t)
    }

    /// `v >= 0`.
    pub fn non_negative(&self, key: &str, v: f64) -> Result<f64, ParamError> {
        if v >= 0.0 {
            Ok(v)
        } else {
            Err(self.error(
                key,
                format!("must not be negative, got {}", crate::units::shown(v)),
            ))
        }
    }

    /// `v >= lo` (a factor F of at least 1, say).
    pub fn at_least(&self, key: &str, v: f64, lo: f64) -> Result<f64, ParamError> {
        if v >= lo {
            Ok(v)
        } else {
            Err(self.error(
                key,
                format!("must be at least {lo}, got {}", crate::units::shown(v)),
            ))
        }
    }

    /// `v > lo` (a ratio of specific heats above 1, say).
    pub fn above(&self, key: &str, v: f64, lo: f64) -> Result<f64, ParamError> {
        if v > lo {
            Ok(v)
        } else {
            Err(self.error(
                key,
                format!("must exceed {lo}, got {}", crate::units::shown(v)),
            ))
        }
    }

    /// A physical quantity `v` in the range `[lo, hi]` (`unit` names the SI unit), with
    /// `what` saying why the range is what it is: a value outside it is not a material or
    /// a flow (and numbers far outside it make the arithmetic overflow or crawl through
    /// subnormals).
    pub fn physical(
        &self,
        key: &str,
        v: f64,
        (lo, hi): (f64, f64),
        unit: &str,
        what: &str,
    ) -> Result<f64, ParamError> {
        if (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(self.error(
                key,
                format!(
                    "must lie in [{}, {}] {unit} ({what}), got {}",
                    crate::units::shown(lo),
                    crate::units::shown(hi),
                    crate::units::shown(v)
                ),
            ))
        }
    }

    /// `lo <= v <= hi`.
    pub fn within(&self, key: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ParamError> {
        if (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(self.error(
                key,
                format!("must lie in [{lo}, {hi}], got {}", crate::units::shown(v)),
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn info(dt: f64, steps: u64, steady: bool) -> SceneInfo {
        SceneInfo {
            steady,
            ..SceneInfo::new(dt, steps)
        }
    }

    /// A sampling window must open before the run ends: 300 steps of 0.1 us end at
    /// 30 us (2.9999999999999997e-5 s in f64, shown as 3e-5), so a start at 30 us samples
    /// nothing and is refused, one step earlier is taken; a steady method takes any start.
    #[test]
    fn a_sampling_start_must_come_before_the_run_s_end() {
        let dir = Path::new(".");
        let scene = info(1e-7, 300, false);
        let ctx = BuildCtx::new("diagnostics[0]", dir, &scene, false);
        let e = ctx.sampling_start("start", 3e-5).unwrap_err();
        assert_eq!(e.key, "diagnostics[0].start");
        assert_eq!(
            e.message,
            "must be before the run's end at 3e-5 s (300 steps of 1e-7 s), got 3e-5 s: nothing would be sampled"
        );
        assert_eq!(ctx.sampling_start("start", 2.99e-5).unwrap(), 2.99e-5);
        assert!(ctx.sampling_start("start", -1.0).is_err());
        let steady = info(1e-7, 300, true);
        let ctx = BuildCtx::new("diagnostics[0]", dir, &steady, false);
        assert_eq!(ctx.sampling_start("start", 1.0).unwrap(), 1.0);
    }
}
