//! The step loop.
//!
//! Each step [t_n, t_n + dt] runs, in this order, only the stages the scene has:
//!
//! 1. inject particles at inflow faces (if a species has an inflow);
//! 2. advance every particle through the gas (in parallel, in fixed chunks), keeping its
//!    path polynomial if the detector or the obstacle needs it;
//! 3. resolve collisions with the scene's detector (wall hits during advection first, for
//!    detectors that do not queue them);
//! 4. apply the domain's boundaries (wrap, reflect, remove);
//! 5. hand the step to the diagnostics.

use crate::error::RunError;
use crate::events::{EventLog, RunCounts};
use crate::exchange::{Exchange, ExchangeMeter};
use crate::fill::{FillRequest, fill};
use crate::math::{CHUNK, Vec3};
use crate::particles::{Particles, Totals};
use crate::plugin::{ForceEnv, Frame, Needs, Segment, StepCtx, StepPaths};
use crate::scene::Scene;
use crate::work::Work;
use rayon::prelude::*;

/// A running simulation.
#[derive(Debug)]
pub struct Simulation {
    /// The scene.
    pub scene: Scene,
    /// The particles.
    pub particles: Particles,
    /// Steps done.
    pub step: u64,
    /// Totals since the start.
    pub counts: RunCounts,
    /// Work counters.
    pub work: Work,
    /// Kinetic energy and momentum at t = 0.
    pub initial: Totals,
    /// Computational particles at t = 0.
    pub initial_count: usize,
    log: EventLog,
    paths: StepPaths,
    left: Vec<u32>,
    needs: Needs,
    /// Fractional particles carried per injector (starts at U(0, 1)).
    inflow_carry: Vec<f64>,
    /// The detector placed the particles itself (a steady method): no inflow.
    steady_start: bool,
    /// Each step's exchange with the gas, where [`Simulation::measure_exchange`] asked.
    exchange: Option<ExchangeMeter>,
}

impl Simulation {
    /// Sets up the run: fills the domain and records the frame at t = 0.
    pub fn new(scene: Scene) -> Result<Self, RunError> {
        let weight = scene.detector.weight();
        let rotation = scene.rotation;
        let temperature = scene.heat.is_some();
        let mut particles = Particles::new(weight, rotation, temperature);
        for s in &scene.sources {
            if let Some(f) = &s.file {
                particles.reserve(f.pos.len());
                for (p, v) in f.pos.iter().zip(&f.vel) {
                    particles.push(crate::particles::ParticleState {
                        pos: *p,
                        vel: *v,
                        omega: Vec3::zeros(),
                        temp: s.temperature,
                        species: s.species,
                    });
                }
            }
        }
        let scale = scene.detector.contact_scale();
        let bounds = scene.domain.bounds();
        let requests: Vec<FillRequest> = scene
            .sources
            .iter()
            .filter_map(|s| {
                let f = s.fill?;
                Some(FillRequest {
                    species: s.species,
                    count: f.count,
                    contact_radius: scene.species.get(s.species).radius * scale,
                    speed: f.speed,
                    drift: f.drift,
                    temperature: s.temperature,
                })
            })
            .collect();
        let periodic = scene.domain.periods().map(|p| p.is_some());
        fill(
            &mut particles,
            &requests,
            &bounds,
            periodic,
            scene.obstacle.as_ref().map(|o| o.body.as_ref()),
            Some(scene.domain.as_ref()),
            scene.seed,
        )
        .map_err(RunError::new)?;
        let mut scene = scene;
        let steady_start = match scene.steady.as_mut() {
            Some(s) => {
                s.initial_particles(&scene.injectors, scene.domain.as_ref(), &mut particles);
                true
            }
            None => false,
        };
        let needs = scene
            .diagnostics
            .iter()
            .fold(Needs::default(), |n, d| n.or(d.needs()));
        let log = EventLog {
            keep_pairs: needs.pair_events,
            keep_walls: needs.wall_events,
            ..Default::default()
        };
        let initial = particles.totals(&scene.species);
        let mut sim = Simulation {
            initial_count: particles.len(),
            scene,
            particles,
            step: 0,
            counts: RunCounts::default(),
            work: Work::default(),
            initial,
            log,
            paths: StepPaths::default(),
            left: Vec::new(),
            needs,
            inflow_carry: Vec::new(),
            steady_start,
            exchange: None,
        };
        sim.inflow_carry = (0..sim.scene.injectors.len())
            .map(|k| {
                use rand::RngExt;
                crate::rng::stream(
                    sim.scene.seed,
                    0,
                    crate::rng::Purpose::Inflow,
                    (1 << 32) + k as u64,
                )
                .random::<f64>()
            })
            .collect();
        sim.record(true, Some(initial));
        Ok(sim)
    }

    /// Bytes held by the particle store, the step's paths and the detector (capacities,
    /// for benchmarks).
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        let p = &self.particles;
        let store = p.pos.capacity() * size_of::<crate::Vec3>()
            + p.vel.capacity() * size_of::<crate::Vec3>()
            + p.omega.capacity() * size_of::<crate::Vec3>()
            + p.temp.capacity() * 8
            + p.species.capacity() * 2
            + p.id.bytes();
        let paths = self.paths.segments.capacity() * size_of::<Segment>()
            + self.paths.omega0.capacity() * size_of::<crate::Vec3>()
            + self.paths.temp0.capacity() * 8;
        store + paths + self.left.capacity() * 4 + self.scene.detector.memory_bytes()
    }

    /// The peak bytes of the last step: [`memory_bytes`](Simulation::memory_bytes) plus the
    /// detector's transient buffers (for benchmarks).
    pub fn peak_bytes(&self) -> usize {
        self.memory_bytes() + self.scene.detector.transient_bytes()
    }

    /// The events of the last step.
    pub fn log(&self) -> &EventLog {
        &self.log
    }

    /// Time now (s).
    pub fn time(&self) -> f64 {
        self.step as f64 * self.scene.dt
    }

    /// Whether every step is done.
    pub fn done(&self) -> bool {
        self.step >= self.scene.steps
            || (self.step > 0
                && (self.scene.steady.as_ref()).is_some_and(|s| s.finished(&self.particles)))
    }

    /// The fractional particles carried per injector.
    pub fn inflow_carry(&self) -> &[f64] {
        &self.inflow_carry
    }

    /// Sets the carried fractions (a restart).
    pub fn set_inflow_carry(&mut self, carry: Vec<f64>) {
        self.inflow_carry = carry;
    }

    /// Whether the run is steady: the detector placed the particles itself and their
    /// weights are rates (1/s), so sums of F-weighted quantities are rates too.
    pub fn is_steady(&self) -> bool {
        self.steady_start
    }

    /// From the next step on, measures what every particle exchanges with the gas over
    /// each step ([`crate::exchange`]; [`Simulation::exchange`] gives the last step's):
    /// the detectors then record the particles' kicks at their events. Refused with
    /// radiation, which is not an exchange with the gas.
    pub fn measure_exchange(&mut self) -> Result<(), RunError> {
        if self.scene.radiation.is_some() {
            return Err(RunError::new(
                "the exchange of momentum and energy with the gas is not measured with                  radiation (its heat goes to the surroundings, not to the gas): leave out                  `radiation` in [forces] for two-way coupling"
                    .to_string(),
            ));
        }
        self.log.keep_kicks = true;
        self.exchange.get_or_insert_default();
        Ok(())
    }

    /// The last step's exchange with the gas, one entry a particle, where
    /// [`Simulation::measure_exchange`] asked for it.
    pub fn exchange(&self) -> Option<&[Exchange]> {
        self.exchange.as_ref().map(|m| m.last())
    }

    /// Runs one step (with the pool's workers kept awake through it: [`crate::parallel`]).
    pub fn step(&mut self) -> Result<(), RunError> {
        crate::parallel::awake(|| self.stages())
    }

    /// The particles the inflow faces bring in this step (none at a steady start): each
    /// face's rate times dt plus its carried fraction, rounded down, at uniform points of
    /// the face, each moved back by a uniform fraction of the step along its velocity (it
    /// crosses the face within the step). Refused before any enters if they would pass
    /// `max_particles`.
    fn inflow(&mut self) -> Result<(), RunError> {
        let scene = &self.scene;
        if scene.injectors.is_empty() || self.steady_start {
            return Ok(());
        }
        let (dt, t0) = (scene.dt, self.time());
        let particles = &mut self.particles;
        use rand::RngExt;
        // what this step brings in must fit under max_particles, checked before any
        // particle enters (the store is then as the last step left it)
        let entering: f64 = scene
            .injectors
            .iter()
            .zip(&self.inflow_carry)
            .map(|(inj, c)| (inj.rate * dt + c).floor())
            .sum();
        if particles.len() as f64 + entering > scene.max_particles as f64 {
            return Err(RunError::new(format!(
                "step {} (t = {t0:e} s): the inflow would bring the particles held from {} \
                 to {:.0}, more than [run] max_particles = {}; lower the inflow's volume \
                 fraction, raise the factor F of the collision method, shrink the domain, \
                 or {}",
                self.step,
                particles.len(),
                particles.len() as f64 + entering,
                scene.max_particles,
                crate::scene::RAISE_MAX_PARTICLES
            )));
        }
        for (k, inj) in scene.injectors.iter().enumerate() {
            let expected = inj.rate * dt + self.inflow_carry[k];
            let count = expected.floor();
            self.inflow_carry[k] = expected - count;
            let mut rng =
                crate::rng::stream(scene.seed, self.step, crate::rng::Purpose::Inflow, k as u64);
            particles.reserve(count as usize);
            for _ in 0..count as usize {
                let u = [rng.random::<f64>(), rng.random::<f64>()];
                let p = scene.domain.face_point(inj.axis, inj.upper, u);
                // it crosses the face at a uniform time within the step
                let tau = dt * rng.random::<f64>();
                particles.push(crate::particles::ParticleState {
                    pos: p - tau * inj.velocity,
                    vel: inj.velocity,
                    omega: Vec3::zeros(),
                    temp: inj.temperature,
                    species: inj.species,
                });
            }
            self.counts.injected += count as u64;
        }
        Ok(())
    }

    /// The stages of a step: advance, collisions, boundaries, diagnostics.
    fn stages(&mut self) -> Result<(), RunError> {
        let dt = self.scene.dt;
        let t0 = self.time();
        self.log.clear();
        let clock = std::time::Instant::now();
        // 1. inflow
        self.inflow()?;
        if let Some(m) = &mut self.exchange {
            m.start(&self.particles, &self.scene.species);
        }
        let scene = &mut self.scene;
        let particles = &mut self.particles;
        let work = &self.work;
        let n = particles.len();
        // 2. advance
        let needs = scene.detector.needs();
        let need_segments = needs.segments || (scene.obstacle.is_some() && !needs.walls);
        // The forces, borrowed field by field so that the detector can be borrowed mutably.
        let env = ForceEnv {
            gas: scene.gas.as_deref(),
            drag: scene.drag.as_deref(),
            heat: scene.heat.as_deref(),
            radiation: scene.radiation,
            acceleration: scene.gravity,
            lift: scene.lift,
            species: &scene.species,
            work,
        };
        {
            let integrator = scene.integrator.as_ref();
            if need_segments {
                let paths = &mut self.paths;
                paths.segments.clear();
                paths.segments.resize(n, Segment::default());
                paths.omega0.clear();
                paths.omega0.extend_from_slice(&particles.omega);
                paths.temp0.clear();
                paths.temp0.extend_from_slice(&particles.temp);
                let chunks = particles.chunks_mut(CHUNK);
                chunks
                    .into_par_iter()
                    .zip(paths.segments.par_chunks_mut(CHUNK))
                    .for_each(|(c, s)| integrator.advance(&env, c, dt, Some(s)));
            } else {
                particles
                    .chunks_mut(CHUNK)
                    .into_par_iter()
                    .for_each(|c| integrator.advance(&env, c, dt, None));
            }
            Work::add(&work.particle_advances, n);
        }

        let t_adv = clock.elapsed().as_secs_f64();
        // 3. collisions: wall hits during advection first, for detectors that do not
        // queue them
        if let (Some(ob), false) = (&scene.obstacle, needs.walls) {
            let stage = crate::walls::WallStage {
                env,
                integrator: scene.integrator.as_ref(),
                obstacle: ob.body.as_ref(),
                wall: ob.wall.as_ref(),
                time: t0,
                dt,
                keep: self.log.keep_walls,
                kicks: self.log.keep_kicks,
            };
            let log = crate::walls::walls_in_advection(&stage, particles, &self.paths);
            self.log.merge(&log);
        }
        {
            let mut ctx = StepCtx {
                step: self.step,
                time: t0,
                dt,
                seed: scene.seed,
                domain: scene.domain.as_ref(),
                obstacle: scene.obstacle.as_ref().map(|o| o.body.as_ref()),
                wall: scene.obstacle.as_ref().map(|o| o.wall.as_ref()),
                integrator: scene.integrator.as_ref(),
                env,
                log: &mut self.log,
            };
            scene
                .detector
                .resolve(&mut ctx, particles, &mut self.paths)?;
        }

        if let Some(m) = &mut self.exchange {
            let kicks = &self.log.kicks;
            m.finish(particles, &scene.species, kicks, scene.gravity, dt)
                .map_err(|e| RunError::new(format!("step {}: {e}", self.step)))?;
        }
        let t_col = clock.elapsed().as_secs_f64();
        // 4. boundaries
        self.left.clear();
        let report = scene.domain.apply(particles, &mut self.left);
        particles.remove_sorted(&self.left);
        self.counts.removed += report.removed as u64;

        if let Some(e) = non_finite(particles, &scene.species) {
            return Err(RunError::new(format!(
                "step {} (t = {t0:e} s): {e}",
                self.step
            )));
        }
        let t_bnd = clock.elapsed().as_secs_f64();
        // 5. diagnostics
        self.step += 1;
        self.counts.add(&self.log.step);
        let due = self.step % self.scene.output_every == 0 || self.step == self.scene.steps;
        let totals = (due && self.needs.totals).then(|| self.particles.totals(&self.scene.species));
        self.record(due, totals);
        if std::env::var_os("DUSTY_PROFILE").is_some() {
            let n = self.particles.len().max(1) as f64;
            let ns = |a: f64, b: f64| 1e9 * (b - a) / n;
            eprintln!(
                "step {}: advance {:.1} collisions {:.1} boundaries {:.1} diagnostics {:.1} ns/particle",
                self.step,
                ns(0.0, t_adv),
                ns(t_adv, t_col),
                ns(t_col, t_bnd),
                ns(t_bnd, clock.elapsed().as_secs_f64())
            );
        }
        Ok(())
    }

    fn record(&mut self, output_due: bool, totals: Option<Totals>) {
        let frame = Frame {
            step: self.step,
            time: self.time(),
            dt: self.scene.dt,
            output_due,
            particles: &self.particles,
            species: &self.scene.species,
            log: &self.log,
            counts: &self.counts,
            totals,
            obstacle: self.scene.obstacle.as_ref().map(|o| o.body.as_ref()),
            gas: self.scene.gas.as_deref(),
        };
        for d in &mut self.scene.diagnostics {
            d.record(&frame);
        }
    }
}

/// The first particle (in store order) whose position, velocity, spin or temperature is
/// not finite, described with the keys that likely made it so; `None` when every value
/// is finite. A non-finite state is an error, never a result.
fn non_finite(p: &Particles, species: &crate::species::SpeciesTable) -> Option<String> {
    let finite3 = |v: &Vec3| v.x.is_finite() && v.y.is_finite() && v.z.is_finite();
    // the fast pass over the velocities (a position moves by finite velocities and
    // accelerations only, so it stays finite while they do; an acceleration that is not
    // finite makes the velocity so too), spins and temperatures; the slow one below, over
    // every value, only to find the particle
    if all_finite3(&p.vel)
        && all_finite3(&p.omega)
        && p.temp
            .par_chunks(1 << 14)
            .all(|c| zero_sum(c.iter().copied()))
    {
        return None;
    }
    let n = p.len();
    let k = (0..n)
        .into_par_iter()
        .with_min_len(1 << 14)
        .position_first(|k| {
            !(finite3(&p.pos[k])
                && finite3(&p.vel[k])
                && p.omega.get(k).is_none_or(finite3)
                && p.temp.get(k).is_none_or(|t| t.is_finite()))
        })?;
    let show = |v: &Vec3| format!("({:e}, {:e}, {:e})", v.x, v.y, v.z);
    let (what, value, keys) = if !finite3(&p.vel[k]) || !finite3(&p.pos[k]) {
        let which = if finite3(&p.vel[k]) {
            "position"
        } else {
            "velocity"
        };
        (
            which,
            if which == "velocity" {
                show(&p.vel[k])
            } else {
                show(&p.pos[k])
            },
            "the gas (its velocity, density and temperature, or the grid file's values), the \
             particles' material.density and diameter, the forces, and [run] dt",
        )
    } else if p.omega.get(k).is_some_and(|w| !finite3(w)) {
        (
            "spin",
            show(&p.omega[k]),
            "the collision model's friction, [forces] rotation and lift, and [run] dt",
        )
    } else {
        (
            "temperature",
            format!("{:e} K", p.temp[k]),
            "the heat law, the material's heat_capacity and emissivity, [forces] radiation, and the gas temperature",
        )
    };
    let sp = species.get(p.species[k]);
    Some(format!(
        "particle {} (species `{}`, {:e} m) has a non-finite {what} {value}, at position {}: the \
         state is no longer physical, and the run stops rather than write it; check {keys}",
        p.id.get(k),
        sp.name,
        sp.diameter,
        show(&p.pos[k])
    ))
}

/// Whether every value of `xs` is finite: x * 0 is 0 (or -0) for a finite x and NaN for
/// an infinite or NaN one, so the sum of the products is 0 exactly when all are finite.
/// Eight partial sums, so that the adds do not wait on each other.
fn zero_sum(xs: impl Iterator<Item = f64>) -> bool {
    let mut acc = [0.0f64; 8];
    for (k, x) in xs.enumerate() {
        acc[k % 8] += x * 0.0;
    }
    acc.iter().sum::<f64>() == 0.0
}

/// [`zero_sum`] over the components of `v`, in parallel blocks.
fn all_finite3(v: &[Vec3]) -> bool {
    v.par_chunks(1 << 14).all(|c| {
        let mut acc = [0.0f64; 12];
        let mut quads = c.chunks_exact(4);
        for q in &mut quads {
            for (j, w) in q.iter().enumerate() {
                acc[3 * j] += w.x * 0.0;
                acc[3 * j + 1] += w.y * 0.0;
                acc[3 * j + 2] += w.z * 0.0;
            }
        }
        let rest = quads.remainder().iter().flat_map(|w| [w.x, w.y, w.z]);
        acc.iter().sum::<f64>() == 0.0 && zero_sum(rest)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fast_finite_test_finds_every_non_finite_value_and_no_finite_one() {
        // 4099 vectors: four-vector blocks and a remainder of three
        let mut v = vec![Vec3::new(1e308, -1e308, 0.0); 4099];
        assert!(all_finite3(&v));
        for k in [0, 1, 2050, 4096, 4098] {
            for c in 0..3 {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let keep = v[k][c];
                    v[k][c] = bad;
                    assert!(!all_finite3(&v), "{bad} at {k}.{c}");
                    v[k][c] = keep;
                }
            }
        }
        assert!(zero_sum(
            [1.0, -2.0, f64::MAX, f64::MIN_POSITIVE].into_iter()
        ));
        assert!(!zero_sum([1.0, f64::NAN].into_iter()));
    }
}
