//! The scene: every physics object of a run, built from a resolved [`Case`].
//!
//! Only what the case contains is built: no gas means no gas field and no drag law; no
//! `[obstacle]` means no obstacle; the step loop then skips those stages entirely.

use crate::build::{BuildCtx, FreeStream, ParamError, SceneInfo};
use crate::fill::RANDOM_CLOSE_PACKING;
use crate::input::{Case, FillConfig, InflowConfig, SpeciesConfig};
use crate::math::{Aabb, Vec3};
use crate::plugin::{
    CollisionDetector, Diagnostic, Domain, DragLaw, ForceEnv, GasField, HeatLaw, Obstacle,
    ObstacleParts, ParticleIntegrator, Radiation, SteadyPlacement,
};
use crate::species::{Material, Species, SpeciesTable};
use crate::work::Work;
use std::path::{Path, PathBuf};

/// Default particle temperature without gas (K).
pub const DEFAULT_TEMPERATURE: f64 = 293.15;

/// Initial fill of one species.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FillSpec {
    /// Volume fraction of real particles.
    pub volume_fraction: f64,
    /// Speed (m/s).
    pub speed: f64,
    /// Drift velocity (m/s).
    pub drift: Vec3,
    /// Computational particles to place: C_V (V_domain - V_obstacle) / (V_particle F), with
    /// V_obstacle the part of the body inside the domain ([`volume_inside`]),
    /// rounded.
    pub count: usize,
}

/// Inflow of one species.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InflowSpec {
    /// Volume fraction C_V0 of real particles in the stream.
    pub volume_fraction: f64,
    /// Velocity of incoming particles (m/s).
    pub velocity: Vec3,
}

/// Particles of one species entering through one face.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Injector {
    /// Species index.
    pub species: u16,
    /// The face's axis.
    pub axis: usize,
    /// Whether it is the face at the axis' upper end.
    pub upper: bool,
    /// Velocity of entering particles (m/s).
    pub velocity: Vec3,
    /// Their temperature (K).
    pub temperature: f64,
    /// Computational particles entering per second: n_c (u.n) A.
    pub rate: f64,
}

/// The densities a particle material may have (kg/m^3): aerogel-like 0.1 to 1e5, past
/// osmium's 22 590.
pub const DENSITY_RANGE: (f64, f64) = (0.1, 1e5);

/// The specific heats a particle material may have (J/(kg K)).
pub const HEAT_CAPACITY_RANGE: (f64, f64) = (1.0, 1e5);

/// The particle diameters dusty takes (m): 1 nm to 10 cm.
pub const DIAMETER_RANGE: (f64, f64) = (1e-9, 0.1);

/// The speeds (m/s) of particles and gas dusty takes: up to 1e5, past the 72 km/s of the
/// fastest meteors.
pub const SPEED_MAX: f64 = 1e5;

/// The end of every error about `[run] max_particles`: what raising it costs.
pub const RAISE_MAX_PARTICLES: &str =
    "raise max_particles if the memory (up to about 300 bytes a particle) is there";

/// The resident memory a computational particle may take at the peak of a run (bytes),
/// the bound the memory check at load uses: the store (about 60), the step's paths, the
/// collision method's cell lists or event queue and the fill's grid. Measured at 1e6
/// particles (`cargo bench --bench dsmc`, `--bench dem`): the fill peaks at about 100,
/// DSMC steps at about 71, the DEM at 228-236; 300 leaves a margin over the DEM.
pub const PEAK_BYTES_PER_PARTICLE: f64 = 300.0;

/// The memory a run may take (bytes) and where that figure comes from:
/// `DUSTY_MEMORY_LIMIT` if set (a number of bytes), else the system's available memory
/// (`MemAvailable` of `/proc/meminfo`); `None` where neither is known.
pub fn memory_limit() -> Option<(f64, &'static str)> {
    if let Some(v) = std::env::var("DUSTY_MEMORY_LIMIT")
        .ok()
        .and_then(|v| v.trim().parse::<f64>().ok())
    {
        return Some((v, "DUSTY_MEMORY_LIMIT"));
    }
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some((kb * 1024.0, "MemAvailable"))
}

/// Where the particles of one species come from.
#[derive(Clone, Debug, PartialEq)]
pub struct Source {
    /// Species index.
    pub species: u16,
    /// Initial temperature (K).
    pub temperature: f64,
    /// Initial fill, if any.
    pub fill: Option<FillSpec>,
    /// Inflow, if any.
    pub inflow: Option<InflowSpec>,
    /// Particles from a file, if any (placed as given, before the fill).
    pub file: Option<std::sync::Arc<crate::input::InitialParticles>>,
}

/// A built scene.
#[derive(Debug)]
pub struct Scene {
    /// Time step (s).
    pub dt: f64,
    /// Number of steps.
    pub steps: u64,
    /// Seed of all random streams.
    pub seed: u64,
    /// Steps between time-series rows.
    pub output_every: u64,
    /// Output folder.
    pub output_dir: PathBuf,
    /// The most computational particles the run may hold.
    pub max_particles: u64,
    /// Species.
    pub species: SpeciesTable,
    /// Where particles come from, per species.
    pub sources: Vec<Source>,
    /// Inflow faces, one per species and face.
    pub injectors: Vec<Injector>,
    /// The particle stream at the inflow, if any species has one.
    pub free_stream: Option<FreeStream>,
    /// The domain.
    pub domain: Box<dyn Domain>,
    /// The gas, if any.
    pub gas: Option<Box<dyn GasField>>,
    /// The drag law (with a gas).
    pub drag: Option<Box<dyn DragLaw>>,
    /// The heat law (if temperatures are tracked).
    pub heat: Option<Box<dyn HeatLaw>>,
    /// Radiative exchange.
    pub radiation: Option<Radiation>,
    /// Body acceleration (m/s^2).
    pub gravity: Vec3,
    /// Whether rotation is tracked.
    pub rotation: bool,
    /// Whether the Rubinow-Keller lift acts (with rotation and a gas).
    pub lift: bool,
    /// The integrator.
    pub integrator: Box<dyn ParticleIntegrator>,
    /// The collision detector.
    pub detector: Box<dyn CollisionDetector>,
    /// How a steady method places its particles (`None`: the inflow feeds the run).
    pub steady: Option<Box<dyn SteadyPlacement>>,
    /// The obstacle and its wall model.
    pub obstacle: Option<ObstacleParts>,
    /// The diagnostics.
    pub diagnostics: Vec<Box<dyn Diagnostic>>,
    /// Advice on the inputs: a step that lets particles cross more than one collision
    /// cell, or that spans many drag relaxation times (each with the step to take).
    pub warnings: Vec<String>,
}

impl Scene {
    /// Builds the scene of a resolved case ([`Case::resolve`] first). `case_dir` is the
    /// case file's folder; `check_only` builds nothing heavy.
    pub fn build(case: &Case, case_dir: &Path, check_only: bool) -> Result<Scene, ParamError> {
        Self::build_with(case, case_dir, check_only, None)
    }

    /// [`Scene::build`] with the particles' sources for the gas (a two-way coupled run's
    /// iterations after the first; `None`: the gas without them).
    pub fn build_with(
        case: &Case,
        case_dir: &Path,
        check_only: bool,
        gas_sources: Option<&crate::exchange::GasSources>,
    ) -> Result<Scene, ParamError> {
        let top = info_before_build(case);
        let ctx0 = BuildCtx::new("", case_dir, &top, check_only);
        let (dt, every) = run_keys(case, &ctx0)?;
        let gas_cfg = case.gas.as_ref().expect("resolved case");
        let has_gas = gas_cfg.typetag_name() != "none";

        let (configs, species) = species_table(case, &ctx0)?;
        let mut info = SceneInfo {
            dt,
            steps: case.run.steps,
            species: species.clone(),
            has_gas,
            ..info_before_build(case)
        };

        let domain = case
            .domain
            .build(&BuildCtx::new("domain", case_dir, &info, check_only))?;
        info.bounds = Some(domain.bounds());
        info.angular_fraction = domain.angular_fraction();
        let obstacle = match &case.obstacle {
            Some(o) => Some(o.build(&BuildCtx::new("obstacle", case_dir, &info, check_only))?),
            None => None,
        };
        info.obstacle = obstacle.as_ref().map(|o| o.body.clone());
        let ctx = |path: &str| BuildCtx::new(path, case_dir, &info, check_only);

        // a field to be solved is solved last, once every other table is checked
        let gas_ctx = || ctx("gas").with_sources(gas_sources);
        let gas_plan = gas_cfg.plan(&gas_ctx())?;
        let free_stream = gas_plan.free_stream();
        if let Some(g) = &free_stream {
            check_free_stream(&ctx("gas"), g)?;
        }
        let (drag, heat, radiation) = forces(case, &ctx, free_stream.is_some(), &configs)?;
        coupling_keys(case, &ctx0, dt * case.run.steps as f64, radiation.is_some())?;
        let integrator = case
            .integrator
            .as_ref()
            .expect("resolved case")
            .build(&ctx("integrator"))?;
        let det_cfg = case.collisions.as_ref().expect("resolved case");
        let detector = det_cfg.build(&ctx("collisions"))?;
        let steady = det_cfg.steady(&ctx("collisions"))?;

        // Sources.
        let weight = detector.weight();
        let free_volume = domain.volume()
            - obstacle
                .as_ref()
                .map_or(0.0, |o| volume_inside(o.body.as_ref(), domain.as_ref()));
        let mut sources_of = SourcesBuilder {
            species: &species,
            domain: domain.as_ref(),
            obstacle: obstacle.as_ref(),
            weight,
            free_volume,
            free_stream,
            dt,
            max_particles: case.run.max_particles,
            steady: steady.is_some(),
            case_dir,
            total: 0.0,
            injectors: Vec::new(),
            free: None,
        };
        let sources = configs
            .iter()
            .enumerate()
            .map(|(k, (path, s))| sources_of.source(&ctx(path), k, s))
            .collect::<Result<Vec<_>, _>>()?;
        let SourcesBuilder {
            total,
            injectors,
            free,
            ..
        } = sources_of;

        // The particles placed at the start must fit in memory, estimated before any is
        // allocated, and the fills below random close packing
        let first_step = injected_per_step(&injectors, dt, steady.is_some());
        let fills = Fills {
            configs: &configs,
            sources: &sources,
            species: &species,
        };
        fills.check_memory(&ctx, total + first_step)?;
        fills.check_packing(&ctx, detector.contact_scale(), free_volume)?;

        // Diagnostics, which may normalise by the free stream.
        info.free_stream = free;
        info.steady = steady.is_some();
        let ctx = |path: &str| BuildCtx::new(path, case_dir, &info, check_only);
        let diagnostics = case
            .diagnostics
            .as_ref()
            .expect("resolved case")
            .iter()
            .enumerate()
            .map(|(k, d)| d.build(&ctx(&format!("diagnostics[{k}]"))))
            .collect::<Result<Vec<_>, _>>()?;
        let gas = gas_plan.field(&ctx("gas").with_sources(gas_sources))?;

        let mut scene = Scene {
            warnings: Vec::new(),
            dt,
            steps: case.run.steps,
            seed: case.run.seed,
            output_every: every,
            max_particles: case.run.max_particles,
            output_dir: PathBuf::from(case.output.dir.clone().unwrap_or_else(|| "out".into())),
            species,
            sources,
            injectors,
            free_stream: free,
            domain,
            gas,
            drag,
            heat,
            radiation,
            gravity: Vec3::from_fn(|i, _| case.forces.gravity[i].si()),
            lift: case.forces.lift,
            rotation: case.forces.rotation
                || case.forces.lift
                || detector.needs().spin
                || obstacle.as_ref().is_some_and(|o| o.wall.uses_spin()),
            integrator,
            detector,
            steady,
            obstacle,
            diagnostics,
        };
        scene.warnings = scene.advice(scene.steady.is_some());
        Ok(scene)
    }

    /// Advice on the inputs, what is allowed but probably not meant: an obstacle outside
    /// the domain, an inflow that brings no particle, a step that crosses more than one
    /// collision cell or spans many drag relaxation times (each with the step to take).
    /// `steady`: the method's weights are rates (the inflow check does not apply).
    fn advice(&self, steady: bool) -> Vec<String> {
        let dt = self.dt;
        let gas_free_stream = self.gas.as_ref().map(|g| g.free_stream());
        let gas_speed = gas_free_stream.map_or(0.0, |g| g.velocity.norm());
        let mut warnings = Vec::new();
        if let Some(o) = &self.obstacle {
            let (b, d) = (o.body.aabb(), self.domain.bounds());
            if (0..3).any(|k| b.max[k] <= d.min[k] || b.min[k] >= d.max[k]) {
                warnings.push(format!(
                    "the obstacle's box, from ({:e}, {:e}, {:e}) to ({:e}, {:e}, {:e}) m, lies wholly outside the domain's, from ({:e}, {:e}, {:e}) to ({:e}, {:e}, {:e}) m: no particle can reach it; move its `center` into the domain",
                    b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z,
                    d.min.x, d.min.y, d.min.z, d.max.x, d.max.y, d.max.z
                ));
            }
        }
        let entering: f64 =
            self.injectors.iter().map(|i| i.rate).sum::<f64>() * dt * self.steps as f64;
        if !self.injectors.is_empty() && entering < 1.0 && !steady {
            warnings.push(format!(
                "the inflow brings {entering:.3e} computational particles in the whole run \
                 ({} steps of {dt:e} s): none may enter; lower the factor F of the collision \
                 method, raise the volume fraction, or run longer",
                self.steps
            ));
        }
        let v_max = self
            .sources
            .iter()
            .map(|s| {
                let f = s.fill.map_or(0.0, |f| f.speed + f.drift.norm());
                let i = s.inflow.map_or(0.0, |i| i.velocity.norm());
                let p = s
                    .file
                    .as_ref()
                    .map_or(0.0, |p| p.vel.iter().map(|v| v.norm()).fold(0.0, f64::max));
                f.max(i).max(p)
            })
            .fold(gas_speed, f64::max);
        if let Some(h) = self.detector.cell_width(&self.domain.bounds()) {
            let cross = v_max * dt / h;
            if cross > 1.0 {
                warnings.push(format!(
                    "a particle at {v_max:.4e} m/s crosses {cross:.3} collision cells of {h:.4e} m per step of {dt:e} s: pairs are then chosen from cells the particles only pass through; take dt <= {:.3e} s",
                    h / v_max
                ));
            }
        }
        if let (Some(g), true) = (gas_free_stream, self.drag.is_some()) {
            for sp in self.species.iter() {
                // Stokes relaxation time in the free stream
                let tau = sp.material.density * sp.diameter * sp.diameter / (18.0 * g.viscosity);
                if dt > 10.0 * tau {
                    warnings.push(format!(
                        "the step of {dt:e} s spans {:.3e} Stokes relaxation times of the {:.3e} m particles (tau = {tau:.3e} s in the free stream): the exponential integrator stays stable, but paths within a step are resolved only to first order; take dt <= {tau:.3e} s to resolve them",
                        dt / tau,
                        sp.diameter
                    ));
                }
            }
        }
        warnings
    }

    /// The computational particles the run holds after its first step's inflow: the
    /// fills, the particle files and one step of every injector (none for a steady
    /// method, whose inflow injects nothing; its trajectories are not counted).
    pub fn start_particles(&self) -> f64 {
        let injected = injected_per_step(&self.injectors, self.dt, self.steady.is_some());
        self.sources
            .iter()
            .map(|s| {
                s.fill.map_or(0.0, |f| f.count as f64)
                    + s.file.as_ref().map_or(0.0, |f| f.pos.len() as f64)
            })
            .sum::<f64>()
            + injected
    }

    /// The forces of the scene, for integrators.
    pub fn env<'a>(&'a self, work: &'a Work) -> ForceEnv<'a> {
        ForceEnv {
            gas: self.gas.as_deref(),
            drag: self.drag.as_deref(),
            heat: self.heat.as_deref(),
            radiation: self.radiation,
            acceleration: self.gravity,
            lift: self.lift,
            species: &self.species,
            work,
        }
    }
}
/// A scene's drag law, heat law and radiation.
type Forces = (
    Option<Box<dyn DragLaw>>,
    Option<Box<dyn HeatLaw>>,
    Option<Radiation>,
);

/// The forces of `[forces]`: the drag law (where there is a gas), the heat law and
/// radiation, each checked against what it needs; `has_gas`: the scene has a gas field.
fn forces<'a>(
    case: &Case,
    ctx: &dyn Fn(&str) -> BuildCtx<'a>,
    has_gas: bool,
    configs: &[(String, &SpeciesConfig)],
) -> Result<Forces, ParamError> {
    let drag = match (has_gas, &case.forces.drag) {
        (true, Some(d)) => Some(d.build(&ctx("forces.drag"))?),
        _ => None,
    };
    if case.forces.lift && !has_gas {
        return Err(ctx("forces").error(
            "lift",
            "the lift force needs a gas: add a [gas] other than `none`, or remove `lift`",
        ));
    }
    let heat = match &case.forces.heat {
        Some(h) => Some(h.build(&ctx("forces.heat"))?),
        None => None,
    };
    let radiation = match &case.forces.radiation {
        Some(r) => {
            let c = ctx("forces.radiation");
            if heat.is_none() {
                return Err(c.error(
                    "",
                    "radiation needs particle temperatures: add a heat law, e.g. heat = { type = \"ranz_marshall\" }",
                ));
            }
            let t = c.positive("environment_temperature", r.environment_temperature.si())?;
            for (path, s) in configs {
                if s.material.emissivity.is_none() {
                    return Err(ctx(path).error(
                        "material.emissivity",
                        "missing: radiation is on, so every material needs an emissivity in [0, 1]",
                    ));
                }
            }
            Some(Radiation {
                environment_temperature: t,
            })
        }
        None => None,
    };
    Ok((drag, heat, radiation))
}

/// The `[run]` and `[output]` keys that every scene needs: the step dt (s) and the steps
/// between outputs.
fn run_keys(case: &Case, ctx0: &BuildCtx) -> Result<(f64, u64), ParamError> {
    let run = ctx0.child("run");
    let dt = run.positive("dt", case.run.dt.si())?;
    if case.run.steps == 0 {
        return Err(run.error("steps", "must be at least 1, got 0"));
    }
    let every = case.output.every.unwrap_or(1);
    if every == 0 {
        return Err(ctx0
            .child("output")
            .error("every", "must be at least 1, got 0"));
    }
    Ok((dt, every))
}

/// The keys of `[coupling]`: two-way needs a gas solved with the particles' sources
/// ([`crate::plugin::GasFieldConfig::takes_sources`]) and no radiation; the relaxation in
/// (0, 1], a positive tolerance, 1 to 100 iterations, a window start within the run of
/// `run_time` (s).
fn coupling_keys(
    case: &Case,
    ctx0: &BuildCtx,
    run_time: f64,
    radiation: bool,
) -> Result<(), ParamError> {
    let Some(c) = &case.coupling else {
        return Ok(());
    };
    let ctx = ctx0.child("coupling");
    if c.mode == crate::input::CouplingMode::OneWay {
        return Ok(());
    }
    let gas = case.gas.as_ref().expect("resolved case");
    if !gas.takes_sources() {
        return Err(ctx.error(
            "mode",
            format!(
                "\"two_way\" needs a gas that is solved here with the particles' sources \
                 ([gas] type = \"euler_hll\"); [gas] type = \"{}\" is a given field: take \
                 \"one_way\"",
                gas.typetag_name()
            ),
        ));
    }
    if radiation {
        return Err(ctx.error(
            "mode",
            "\"two_way\" with radiation: its heat goes to the surroundings, not to the gas, \
             and the exchange with the gas leaves it out; drop [forces] radiation",
        ));
    }
    let w = c.relaxation.si();
    if !(w > 0.0 && w <= 1.0) {
        return Err(ctx.error("relaxation", format!("must lie in (0, 1], got {w}")));
    }
    ctx.positive("tolerance", c.tolerance.si())?;
    if !(1..=100).contains(&c.iterations) {
        return Err(ctx.error(
            "iterations",
            format!("must lie in [1, 100], got {}", c.iterations),
        ));
    }
    if let Some(t) = c.start {
        let t = t.si();
        if !(t >= 0.0 && t < run_time) {
            return Err(ctx.error(
                "start",
                format!("must lie in [0, {run_time:e}) s (the run's length), got {t:e}"),
            ));
        }
    }
    Ok(())
}

/// The species of `[particles]` or `[[species]]` (one of them, not both): their tables
/// with their paths, and the species table.
#[allow(clippy::type_complexity)]
fn species_table<'c>(
    case: &'c Case,
    ctx0: &BuildCtx,
) -> Result<(Vec<(String, &'c SpeciesConfig)>, SpeciesTable), ParamError> {
    let configs = case.species_configs();
    if case.particles.is_some() && !case.species.is_empty() {
        return Err(ctx0.error(
            "species",
            "give either [particles] (one species) or [[species]] (several), not both",
        ));
    }
    if configs.is_empty() {
        return Err(ctx0.error(
            "particles",
            "missing: a case needs [particles] (or [[species]]) with a material, a diameter and a fill or inflow",
        ));
    }
    let mut list = Vec::new();
    for (k, (path, s)) in configs.iter().enumerate() {
        let c = ctx0.child(path);
        list.push(species_of(&c, s, k, configs.len())?);
    }
    Ok((configs, SpeciesTable::new(list)))
}

/// Refuses a gas whose free-stream speed is not a number or beyond [`SPEED_MAX`].
fn check_free_stream(c: &BuildCtx, g: &crate::plugin::GasState) -> Result<(), ParamError> {
    let u = g.velocity.norm();
    if u.is_nan() || u > SPEED_MAX {
        return Err(c.error(
            "",
            format!(
                "its free-stream speed {} m/s is not below {} m/s (past the fastest \
                 meteors): check the gas velocity or Mach number",
                crate::units::shown(u),
                crate::units::shown(SPEED_MAX)
            ),
        ));
    }
    Ok(())
}

/// The species' sources, for the checks of what the run starts with.
struct Fills<'a, 'c> {
    configs: &'a [(String, &'c SpeciesConfig)],
    sources: &'a [Source],
    species: &'a SpeciesTable,
}

impl Fills<'_, '_> {
    /// The table of the first species with a fill (the first species if none has one).
    fn first_fill(&self) -> usize {
        self.sources
            .iter()
            .position(|s| s.fill.is_some())
            .unwrap_or(0)
    }

    /// Refuses a start of `start` computational particles that would not fit in memory,
    /// estimated before any is allocated ([`PEAK_BYTES_PER_PARTICLE`] a particle).
    fn check_memory<'b>(
        &self,
        ctx: &impl Fn(&str) -> BuildCtx<'b>,
        start: f64,
    ) -> Result<(), ParamError> {
        if let Some((limit, source)) = memory_limit() {
            let need = start * PEAK_BYTES_PER_PARTICLE;
            if need > limit {
                let k = self.first_fill();
                return Err(ctx(&self.configs[k].0).error(
                    if self.sources[k].fill.is_some() {
                        "fill.volume_fraction"
                    } else {
                        ""
                    },
                    format!(
                        "the run starts with {start:.3e} computational particles, which need \
                         about {need:.3e} bytes at the peak ({PEAK_BYTES_PER_PARTICLE} a \
                         particle), more than the {limit:.3e} bytes of memory available \
                         ({source}); lower the volume fraction, raise the factor F of the \
                         collision method, or shrink the domain"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Refuses fills that, at the contact radius (radius times `scale` = sqrt(F) for
    /// probe particles), cover more of the `free_volume` (m^3) than random close packing:
    /// checked here, where `dusty check` sees it, as the fill itself would at the first
    /// step.
    fn check_packing<'b>(
        &self,
        ctx: &impl Fn(&str) -> BuildCtx<'b>,
        scale: f64,
        free_volume: f64,
    ) -> Result<(), ParamError> {
        let covered: f64 = self
            .sources
            .iter()
            .filter_map(|s| {
                let f = s.fill?;
                let r = self.species.get(s.species).radius * scale;
                Some(f.count as f64 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
            })
            .sum();
        if let Err(e) = crate::fill::check_packing(covered / free_volume) {
            let k = self.first_fill();
            return Err(ctx(&self.configs[k].0)
                .child("fill")
                .error("volume_fraction", e));
        }
        Ok(())
    }
}

/// What the tables' builders see before any is built: the case's limit on particles and
/// whether it has an obstacle; the rest is filled in as the scene is built.
fn info_before_build(case: &Case) -> SceneInfo {
    SceneInfo {
        has_obstacle: case.obstacle.is_some(),
        max_particles: case.run.max_particles,
        ..SceneInfo::new(0.0, 0)
    }
}

/// The particle sources of a case as they are built, species by species: what every
/// source needs to know, and the running totals of the checks against `max_particles`.
/// The computational particles `injectors` bring in a step of `dt` (s): none for a
/// `steady` method, whose inflow gives its trajectories' discharges and injects nothing.
fn injected_per_step(injectors: &[Injector], dt: f64, steady: bool) -> f64 {
    if steady {
        0.0
    } else {
        injectors.iter().map(|i| i.rate * dt).sum()
    }
}

struct SourcesBuilder<'a> {
    species: &'a SpeciesTable,
    domain: &'a dyn Domain,
    obstacle: Option<&'a ObstacleParts>,
    /// The collision method's weight F.
    weight: f64,
    /// The domain's volume outside the obstacle (m^3).
    free_volume: f64,
    /// The gas's free stream, if there is a gas.
    free_stream: Option<crate::plugin::GasState>,
    dt: f64,
    max_particles: u64,
    /// A steady method: its inflow gives the stream tubes' discharges and injects nothing
    /// (the method checks its own trajectories against `max_particles`).
    steady: bool,
    case_dir: &'a Path,
    /// Computational particles placed so far (fills and files).
    total: f64,
    /// The inflow faces' injectors so far.
    injectors: Vec<Injector>,
    /// The first inflow's free stream of particles.
    free: Option<FreeStream>,
}

impl SourcesBuilder<'_> {
    /// The source of species `k` from its table `s` (at `c`): its temperature (K; the
    /// free stream's, or the default, when not given) and its fill, inflow and file, one
    /// at least.
    fn source(&mut self, c: &BuildCtx, k: usize, s: &SpeciesConfig) -> Result<Source, ParamError> {
        let temperature = match s.temperature {
            Some(t) => c.positive("temperature", t.si())?,
            None => self
                .free_stream
                .map_or(DEFAULT_TEMPERATURE, |g| g.temperature),
        };
        let fill = match &s.fill {
            Some(f) => Some(self.fill(&c.child("fill"), k, f)?),
            None => None,
        };
        let inflow = match &s.inflow {
            Some(f) => Some(self.inflow(&c.child("inflow"), k, f, temperature)?),
            None => None,
        };
        let file = match &s.file {
            None => None,
            Some(name) => Some(self.file(c, k, name)?),
        };
        if fill.is_none() && inflow.is_none() && file.is_none() {
            return Err(c.error(
                "fill",
                "missing: a species needs an initial `fill`, a `file` or an `inflow`",
            ));
        }
        Ok(Source {
            species: k as u16,
            temperature,
            fill,
            inflow,
            file,
        })
    }
}

/// The volume fraction `phi` of a fill or an inflow, checked to lie in (0, random close
/// packing].
fn volume_fraction(fc: &BuildCtx, phi: f64) -> Result<f64, ParamError> {
    if !(phi > 0.0 && phi <= RANDOM_CLOSE_PACKING) {
        return Err(fc.error(
            "volume_fraction",
            format!(
                "must lie in (0, {RANDOM_CLOSE_PACKING}] (random close packing), got {}",
                crate::units::shown(phi)
            ),
        ));
    }
    Ok(phi)
}

impl SourcesBuilder<'_> {
    /// The initial fill of species `k` (`fc`: its `fill` table).
    fn fill(&mut self, fc: &BuildCtx, k: usize, f: &FillConfig) -> Result<FillSpec, ParamError> {
        let (species, weight, free_volume) = (self.species, self.weight, self.free_volume);
        let phi = volume_fraction(fc, f.volume_fraction.si())?;
        let sp = species.get(k as u16);
        let count = (phi * free_volume / (sp.volume() * weight)).round();
        self.total += count;
        let total = self.total;
        if count < 1.0 {
            return Err(fc.error(
                "volume_fraction",
                format!(
                    "gives no particle: {} x {free_volume:e} m^3 / ({:e} m^3 per \
                     particle x F = {}) rounds to 0; raise it or the domain size",
                    crate::units::shown(phi),
                    sp.volume(),
                    crate::units::shown(weight)
                ),
            ));
        }
        if total > self.max_particles as f64 {
            return Err(fc.error(
                "volume_fraction",
                format!(
                    "asks for {total:.3e} computational particles, more than [run] \
                     max_particles = {}; shrink the domain, lower the volume fraction, \
                     raise the factor F of the collision method, or \
                     {RAISE_MAX_PARTICLES}",
                    self.max_particles
                ),
            ));
        }
        Ok(FillSpec {
            volume_fraction: phi,
            speed: fc.physical(
                "speed",
                fc.non_negative("speed", f.speed.si())?,
                (0.0, SPEED_MAX),
                "m/s",
                "past the fastest meteors",
            )?,
            drift: Vec3::from_fn(|i, _| f.drift[i].si()),
            count: count as usize,
        })
    }

    /// The inflow of species `k` at `temperature` (K) through every inflow face of the
    /// domain (`fc`: its `inflow` table): its injectors, checked against the obstacle and
    /// `max_particles`.
    fn inflow(
        &mut self,
        fc: &BuildCtx,
        k: usize,
        f: &InflowConfig,
        temperature: f64,
    ) -> Result<InflowSpec, ParamError> {
        let (species, weight, dt, total) = (self.species, self.weight, self.dt, self.total);
        let (domain, obstacle, free_stream) = (self.domain, self.obstacle, self.free_stream);
        let phi = volume_fraction(fc, f.volume_fraction.si())?;
        let velocity = match (&f.velocity, free_stream) {
            (Some(v), _) => Vec3::from_fn(|i, _| v[i].si()),
            (None, Some(g)) => g.velocity,
            (None, None) => {
                return Err(fc.error(
                    "velocity",
                    "missing: without a gas there is no free stream to take it from",
                ));
            }
        };
        fc.physical(
            "velocity",
            velocity.norm(),
            (0.0, SPEED_MAX),
            "m/s (its magnitude)",
            "past the fastest meteors",
        )?;
        let faces: Vec<(usize, bool)> = (0..3)
            .flat_map(|a| [(a, false), (a, true)])
            .filter(|&(a, u)| domain.boundary(a, u) == crate::plugin::Boundary::Inflow)
            .collect();
        if faces.is_empty() {
            return Err(fc.error(
                "",
                "the domain has no `inflow` face: set one in [domain] faces",
            ));
        }
        let sp = species.get(k as u16);
        let number = phi / (sp.volume() * weight); // computational, 1/m^3
        for (axis, upper) in faces {
            let inward = if upper { -1.0 } else { 1.0 };
            let un = inward * velocity[axis];
            if un <= 0.0 {
                return Err(fc.error(
                    "velocity",
                    format!(
                        "must point into the domain through its inflow face ({}_{}): its component along that axis is {}",
                        ["x", "y", "z"][axis],
                        if upper { "max" } else { "min" },
                        velocity[axis]
                    ),
                ));
            }
            if let Some(o) = &obstacle {
                let a = species.get(k as u16).radius;
                if let Some(p) = face_in_body(domain, o.body.as_ref(), axis, upper, a) {
                    let b = o.body.aabb();
                    return Err(fc.error(
                        "",
                        format!(
                            "the inflow face {}_{} cuts the obstacle: at ({:e}, {:e}, {:e}) m \
                             it lies inside the body (or within a particle radius of it), \
                             and particles would enter there; move the face upstream of the \
                             body's box, from ({:e}, {:e}, {:e}) to ({:e}, {:e}, {:e}) m",
                            ["x", "y", "z"][axis],
                            if upper { "max" } else { "min" },
                            p.x,
                            p.y,
                            p.z,
                            b.min.x,
                            b.min.y,
                            b.min.z,
                            b.max.x,
                            b.max.y,
                            b.max.z,
                        ),
                    ));
                }
            }
            let area = domain.face_area(axis, upper);
            self.injectors.push(Injector {
                species: k as u16,
                axis,
                upper,
                velocity,
                temperature,
                rate: number * un * area,
            });
        }
        // one step's injection must fit, with what is already placed
        let per_step = injected_per_step(&self.injectors, dt, self.steady);
        if total + per_step > self.max_particles as f64 {
            return Err(fc.error(
                "volume_fraction",
                format!(
                    "injects {per_step:.3e} computational particles a step of {dt:e} s \
                     ({:.3e} a second){}, more than [run] max_particles = {}; shorten \
                     the step, lower the volume fraction, raise the factor F of the \
                     collision method, or {RAISE_MAX_PARTICLES}",
                    per_step / dt,
                    if total > 0.0 {
                        format!(" on top of the {total:.3e} placed before")
                    } else {
                        String::new()
                    },
                    self.max_particles
                ),
            ));
        }
        if self.free.is_none() {
            self.free = Some(FreeStream {
                velocity,
                volume_fraction: phi,
                number_density: phi / sp.volume(),
                mass: sp.mass,
                density: phi * sp.material.density,
            });
        }
        Ok(InflowSpec {
            volume_fraction: phi,
            velocity,
        })
    }

    /// The particles of species `k` read from the file `name` (`c`: the species' table),
    /// checked to lie in the domain and outside the obstacle.
    fn file(
        &mut self,
        c: &BuildCtx,
        k: usize,
        name: &str,
    ) -> Result<std::sync::Arc<crate::input::InitialParticles>, ParamError> {
        let (species, domain, obstacle) = (self.species, self.domain, self.obstacle);
        let parts =
            crate::input::read_particles(&self.case_dir.join(name), name, self.max_particles)
                .map_err(|m| c.error("file", m))?;
        let a = species.get(k as u16).radius;
        for (p, line) in parts.pos.iter().zip(&parts.line) {
            if !domain.contains(p) {
                return Err(c.error(
                    "file",
                    format!(
                        "the particle on line {line} of {name} at ({:e}, {:e}, {:e}) m lies outside the domain",
                        p.x, p.y, p.z
                    ),
                ));
            }
            if let Some(o) = &obstacle {
                let depth = a - o.body.signed_distance(p);
                if depth > 0.0 {
                    return Err(c.error(
                        "file",
                        format!(
                            "the particle on line {line} of {name} at ({:e}, {:e}, {:e}) m starts inside the obstacle ({depth:e} m deep): move it at least its radius {a:e} m out of the body",
                            p.x, p.y, p.z
                        ),
                    ));
                }
            }
        }
        self.total += parts.pos.len() as f64;
        Ok(std::sync::Arc::new(parts))
    }
}

fn species_of(c: &BuildCtx, s: &SpeciesConfig, k: usize, n: usize) -> Result<Species, ParamError> {
    let m = c.child("material");
    let material = Material {
        density: m.physical(
            "density",
            m.positive("density", s.material.density.si())?,
            DENSITY_RANGE,
            "kg/m3",
            "from aerogels to the densest metals",
        )?,
        heat_capacity: m.physical(
            "heat_capacity",
            m.positive("heat_capacity", s.material.heat_capacity.si())?,
            HEAT_CAPACITY_RANGE,
            "J/(kg K)",
            "solids and liquids lie in 100-5000",
        )?,
        emissivity: match s.material.emissivity {
            Some(e) => m.within("emissivity", e.si(), 0.0, 1.0)?,
            None => 0.0,
        },
        melting_point: match s.material.melting_point {
            Some(t) => Some(m.positive("melting_point", t.si())?),
            None => None,
        },
    };
    let d = c.physical(
        "diameter",
        c.positive("diameter", s.diameter.si())?,
        DIAMETER_RANGE,
        "m",
        "from nanometre smoke to 10 cm stones",
    )?;
    let name = s.name.clone().unwrap_or_else(|| {
        if n == 1 {
            "particles".into()
        } else {
            format!("species{k}")
        }
    });
    Ok(Species::new(name, material, d))
}

/// Points per side of the grid on an inflow face at which [`face_in_body`] looks for the
/// body.
const FACE_SAMPLES: usize = 128;

/// A point of the inflow face (`axis`, `upper`) of `domain` that lies inside `body` or
/// within `radius` (m) of it, if any: the face is tested where it meets the body's
/// bounding box, on a grid of [`FACE_SAMPLES`]^2 points of the face ([`Domain::face_point`])
/// and the point of the face nearest the body's box centre. A particle entering there
/// would start inside the body.
pub fn face_in_body(
    domain: &dyn Domain,
    body: &dyn Obstacle,
    axis: usize,
    upper: bool,
    radius: f64,
) -> Option<Vec3> {
    let b = body.aabb();
    let x = domain.face_point(axis, upper, [0.5, 0.5])[axis];
    if x < b.min[axis] - radius || x > b.max[axis] + radius {
        return None;
    }
    let n = FACE_SAMPLES;
    let inside = |p: &Vec3| body.signed_distance(p) < radius;
    let centre = (b.min + b.max) * 0.5;
    let mut nearest = centre;
    nearest[axis] = x;
    if domain.contains(&nearest) && inside(&nearest) {
        return Some(nearest);
    }
    (0..n * n).find_map(|k| {
        let u = [
            ((k % n) as f64 + 0.5) / n as f64,
            ((k / n) as f64 + 0.5) / n as f64,
        ];
        let p = domain.face_point(axis, upper, u);
        inside(&p).then_some(p)
    })
}

/// The volume of the obstacle inside the domain (m^3), taken out of the volume a fill
/// spreads its particles in: the body's whole volume where its box lies in the domain's
/// (times the domain's angular fraction, for a wedge about the body's axis), else the
/// body's part of the box's cells inside the domain's, on a grid of 32^3 cells
/// ([`Obstacle::fluid_fraction`]: 6^3 points in a cell the surface crosses); 0 for a body
/// wholly outside. A sphere of R = 3 cm cut 1 cm from its back: within 1e-3 of the exact
/// 4/3 pi R^3 minus the cap.
pub fn volume_inside(body: &dyn Obstacle, domain: &dyn Domain) -> f64 {
    let fraction = domain.angular_fraction();
    let (b, d) = (body.aabb(), domain.bounds());
    if fraction < 1.0 || (0..3).all(|k| b.min[k] >= d.min[k] && b.max[k] <= d.max[k]) {
        return body.volume() * fraction;
    }
    let lo = Vec3::from_fn(|k, _| b.min[k].max(d.min[k]));
    let hi = Vec3::from_fn(|k, _| b.max[k].min(d.max[k]));
    if (0..3).any(|k| lo[k] >= hi[k]) {
        return 0.0;
    }
    const N: usize = 32;
    let h = (hi - lo) / N as f64;
    let mut body_part = crate::math::NeumaierSum::default();
    for i in 0..N {
        for j in 0..N {
            for k in 0..N {
                let min = lo + Vec3::new(i as f64 * h.x, j as f64 * h.y, k as f64 * h.z);
                body_part.add(1.0 - body.fluid_fraction(&Aabb::new(min, min + h)));
            }
        }
    }
    body_part.value() * h.x * h.y * h.z
}
