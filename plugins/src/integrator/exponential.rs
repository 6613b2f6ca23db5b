//! `exponential`: the exponential integrator for particle motion.
//!
//! Over a step the gas velocity u, the drag rate k and the body acceleration g are taken
//! constant; with w0 = v0 - u the equation dv/dt = -k (v - u) + g then has the exact
//! solution
//!
//! - v(t) = u + w0 e^{-kt} + g t phi1(kt)
//! - x(t) = x0 + u t + w0 t phi1(kt) + g t^2 phi2(kt)
//!
//! with phi1(z) = (1 - e^{-z})/z and phi2(z) = (z - 1 + e^{-z})/z^2. It is exact for Stokes
//! drag in a uniform gas, stable for any k dt (stiff particles relax to u, never
//! overshoot), and reduces to free flight for k = 0. The drag rate is
//! k = 18 mu f / (rho_p d^2) with the drag law's factor f = C_D Re / 24.
//!
//! Error control where u or k vary (a non-uniform gas, a drag law other than Stokes): a
//! predictor step with (u, k) at the start, then a corrector with the mean of the start
//! and predicted end values; their difference estimates the error. Where it exceeds
//! `tolerance` times the slip speed |v - u|, the step is halved, recursively, down to
//! dt / 2^`max_depth` (a particle crossing the bow shock, say).
//!
//! Heat (if the scene tracks temperatures): convection relaxes T_p towards T_g at the rate
//! k_T = pi d k_g Nu / (m c_p), exactly over the step; radiation
//! q_r = eps sigma_SB pi d^2 (T_env^4 - T_p^4) is taken constant over it.
//!
//! Spin (if tracked) relaxes to half the gas vorticity at the Stokes rate
//! k_w = 8 pi mu a^3 / I = 60 mu / (rho_p d^2). With `[forces] lift`, the Rubinow-Keller
//! lift F = pi a^3 rho_g (Omega_rel x w), Omega_rel = curl(u)/2 - omega_p, w = u - v,
//! i.e. the acceleration (3/4) (rho_g / rho_p) (Omega_rel x w), is taken at the start of
//! the step and added to the body acceleration g over it (it is weaker than drag by the
//! factor rho_g |Omega_rel| / (rho_p k), so explicit treatment stays stable).
//!
//! The path polynomial given to the DEM is r(s) = x0 + v0 s + r2 s^2 with r2 chosen so
//! that r(dt) is the end position.

use dusty_core::Vec3;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::particles::BatchMut;
use dusty_core::plugin::{
    DragInput, ForceEnv, GasState, HeatInput, IntegratorConfig, ParticleIntegrator, Segment,
};
use dusty_core::species::Species;
use dusty_core::units::Ratio;
use serde::{Deserialize, Serialize};

/// Stefan-Boltzmann constant (W/(m^2 K^4)).
pub const SIGMA_SB: f64 = 5.670_374_419e-8;

fn tol() -> Ratio {
    Ratio::new(1e-3)
}

fn depth() -> u32 {
    6
}

/// Config of `exponential`.
///
/// ```toml
/// [integrator]
/// type = "exponential"
/// tolerance = 1e-3   # relative to the slip speed, for the step-halving error control
/// max_depth = 6      # at most 2^6 sub-steps per step
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExponentialConfig {
    /// Error tolerance relative to the slip speed.
    #[serde(default = "tol")]
    pub tolerance: Ratio,
    /// Most halvings of a step.
    #[serde(default = "depth")]
    pub max_depth: u32,
}

impl Default for ExponentialConfig {
    fn default() -> Self {
        Self {
            tolerance: tol(),
            max_depth: depth(),
        }
    }
}

#[typetag::serde(name = "exponential")]
impl IntegratorConfig for ExponentialConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn ParticleIntegrator>, ParamError> {
        let tolerance = ctx.positive("tolerance", self.tolerance.si())?;
        if self.max_depth > 20 {
            return Err(ctx.error(
                "max_depth",
                format!("must be at most 20, got {}", self.max_depth),
            ));
        }
        Ok(Box::new(Exponential {
            tolerance,
            max_depth: self.max_depth,
        }))
    }
}
dusty_core::register_plugin!(
    Integrator,
    "exponential",
    "exact solution of linearised drag over the step, error-controlled; stable for stiff particles"
);

/// phi1(z) = (1 - e^{-z}) / z, phi1(0) = 1.
///
/// ```
/// use dusty_plugins::integrator::phi1;
/// assert_eq!(phi1(0.0), 1.0);
/// assert!((phi1(1.0) - (1.0 - (-1.0f64).exp())).abs() < 1e-16);
/// assert!((phi1(1e3) - 1e-3).abs() < 1e-18);
/// ```
#[inline]
pub fn phi1(z: f64) -> f64 {
    if z == 0.0 { 1.0 } else { -(-z).exp_m1() / z }
}

/// phi2(z) = (z - 1 + e^{-z}) / z^2, phi2(0) = 1/2 (series below z = 0.05).
///
/// ```
/// use dusty_plugins::integrator::phi2;
/// assert_eq!(phi2(0.0), 0.5);
/// let z = 2.0f64;
/// assert!((phi2(z) - (z - 1.0 + (-z).exp()) / (z * z)).abs() < 1e-16);
/// ```
#[inline]
pub fn phi2(z: f64) -> f64 {
    if z < 0.05 {
        // 1/2 - z/6 + z^2/24 - z^3/120 + z^4/720 - z^5/5040 + z^6/40320
        0.5 + z
            * (-1.0 / 6.0
                + z * (1.0 / 24.0
                    + z * (-1.0 / 120.0 + z * (1.0 / 720.0 + z * (-1.0 / 5040.0 + z / 40320.0)))))
    } else {
        (z + (-z).exp_m1()) / (z * z)
    }
}

/// (phi1(z), phi2(z)) from one e^{-z} - 1, for z >= 0: the same values, bit for bit, as
/// [`phi1`] and [`phi2`] each (one `exp_m1` a pair where there were two).
#[inline]
#[cfg(test)]
fn phi12(z: f64) -> (f64, f64) {
    let em1 = if z == 0.0 { 0.0 } else { (-z).exp_m1() };
    phi12_from(z, em1)
}

/// (phi1(z), phi2(z)) given em1 = e^{-z} - 1 (0 at z = 0).
#[inline]
fn phi12_from(z: f64, em1: f64) -> (f64, f64) {
    let p1 = if z == 0.0 { 1.0 } else { -em1 / z };
    let p2 = if z < 0.05 {
        phi2(z)
    } else {
        (z + em1) / (z * z)
    };
    (p1, p2)
}

/// The exponential integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exponential {
    /// Error tolerance relative to the slip speed.
    pub tolerance: f64,
    /// Most halvings of a step.
    pub max_depth: u32,
}

impl Default for Exponential {
    fn default() -> Self {
        Self {
            tolerance: 1e-3,
            max_depth: 6,
        }
    }
}

/// Particles whose predicted ends are sampled in one call (the buffers of a block: about
/// 50 KB).
const BLOCK: usize = 256;

/// The exact step for constant (u, k, g). e^{-z} is 1 + (e^{-z} - 1) from the same
/// `exp_m1` as phi1 and phi2 (within an ulp of 1 of `exp`, which only matters where it
/// multiplies the slip w0: an error below 2e-16 |w0|).
#[inline]
fn exp_step(x0: Vec3, v0: Vec3, u: Vec3, k: f64, g: Vec3, dt: f64) -> (Vec3, Vec3) {
    let z = k * dt;
    let em1 = if z == 0.0 { 0.0 } else { (-z).exp_m1() };
    let (p1, p2) = phi12_from(z, em1);
    let w0 = v0 - u;
    (
        x0 + dt * (u + p1 * w0 + dt * p2 * g),
        u + (1.0 + em1) * w0 + dt * p1 * g,
    )
}

/// The drag input of a particle in a gas.
#[inline]
fn drag_input(s: &GasState, sp: &Species, v: &Vec3, tp: Option<f64>) -> DragInput {
    let w = (s.velocity - v).norm();
    DragInput {
        re: s.density * w * sp.diameter / s.viscosity,
        mach: w / s.sound_speed,
        temp_ratio: tp.unwrap_or(s.temperature) / s.temperature,
        gamma: s.gamma,
    }
}

/// Drag rate k = 18 mu f / (rho_p d^2) (1/s).
#[inline]
fn rate(s: &GasState, sp: &Species, f: f64) -> f64 {
    18.0 * s.viscosity * f / (sp.material.density * sp.diameter * sp.diameter)
}

/// What stays fixed over one particle's step: its species, its temperature (for the drag
/// law's temperature ratio; None where temperatures are not tracked), whether the drag
/// is Stokes' (f = 1), and its body acceleration (m/s^2, lift included).
#[derive(Clone, Copy)]
struct Fixed<'a> {
    sp: &'a Species,
    tp: Option<f64>,
    stokes: bool,
    g: Vec3,
}

impl Exponential {
    /// (u, k) at a point and velocity, for one particle.
    fn forcing(&self, env: &ForceEnv<'_>, fx: &Fixed<'_>, x: &Vec3, v: &Vec3) -> (Vec3, f64) {
        let mut s = [GasState::default()];
        env.sample_gas(std::slice::from_ref(x), &mut s);
        let mut f = [1.0];
        if !fx.stokes {
            env.drag_correction(&[drag_input(&s[0], fx.sp, v, fx.tp)], &mut f);
        }
        let k = rate(&s[0], fx.sp, f[0]);
        (s[0].velocity, k)
    }

    /// Predictor-corrector over `dt` from (x0, v0) with the start forcing (u0, k0), halving
    /// where the error estimate is too large.
    fn substep(
        &self,
        env: &ForceEnv<'_>,
        fx: &Fixed<'_>,
        (x0, v0): (Vec3, Vec3),
        start: (Vec3, f64),
        dt: f64,
        depth: u32,
    ) -> (Vec3, Vec3) {
        let (u0, k0) = start;
        let predicted = exp_step(x0, v0, u0, k0, fx.g, dt);
        let end = self.forcing(env, fx, &predicted.0, &predicted.1);
        self.correct(env, fx, (x0, v0), start, predicted, end, dt, depth)
    }

    /// The corrector of [`Exponential::substep`], given the predicted end (x1p, v1p) and
    /// the forcing there (u1, k1): the step with the mean forcing, accepted where it is
    /// within `tolerance` of the slip speed of the predictor, else the two halves.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn correct(
        &self,
        env: &ForceEnv<'_>,
        fx: &Fixed<'_>,
        (x0, v0): (Vec3, Vec3),
        start: (Vec3, f64),
        (_, v1p): (Vec3, Vec3),
        (u1, k1): (Vec3, f64),
        dt: f64,
        depth: u32,
    ) -> (Vec3, Vec3) {
        let (u0, k0) = start;
        let (x1, v1) = exp_step(x0, v0, 0.5 * (u0 + u1), 0.5 * (k0 + k1), fx.g, dt);
        let slip = (v0 - u0).norm().max((v1 - u1).norm());
        let err = (v1 - v1p).norm();
        if err <= self.tolerance * slip.max(1e-12) || depth >= self.max_depth {
            return (x1, v1);
        }
        let h = 0.5 * dt;
        let mid = self.substep(env, fx, (x0, v0), start, h, depth + 1);
        let forcing = self.forcing(env, fx, &mid.0, &mid.1);
        self.substep(env, fx, mid, forcing, h, depth + 1)
    }
}

impl ParticleIntegrator for Exponential {
    fn advance(
        &self,
        env: &ForceEnv<'_>,
        batch: BatchMut<'_>,
        dt: f64,
        segments: Option<&mut [Segment]>,
    ) {
        self.advance_by(env, batch, |_| dt, segments);
    }

    /// One pass, each particle with its own interval.
    fn advance_each(
        &self,
        env: &ForceEnv<'_>,
        batch: BatchMut<'_>,
        dts: &[f64],
        segments: Option<&mut [Segment]>,
    ) {
        self.advance_by(env, batch, |i| dts[i], segments);
    }
}

/// The body acceleration (m/s^2) of a particle of species `sp` at velocity `v0` (m/s) in
/// the gas state `s`: gravity `g`, plus the lift 3/4 (rho_g / rho_p) (W/2 - omega) x
/// (u - v0) where `omega` gives half the gas vorticity W/2 and the particle's spin (rad/s).
#[inline]
fn body_acceleration(
    g: Vec3,
    s: &GasState,
    sp: &Species,
    v0: Vec3,
    omega: Option<(&Vec3, &Vec3)>,
) -> Vec3 {
    match omega {
        Some((half_vorticity, omega)) => {
            let rel = half_vorticity - omega;
            g + 0.75 * s.density / sp.material.density * rel.cross(&(s.velocity - v0))
        }
        None => g,
    }
}

/// The spin (rad/s) after `dt` (s) of a particle spinning at `omega`, relaxing to half the
/// gas vorticity `target` at the rate k_w = 60 mu / (rho_p d^2) (1/s), exactly.
#[inline]
fn spin_step(s: &GasState, sp: &Species, target: &Vec3, omega: Vec3, dt: f64) -> Vec3 {
    let kw = 60.0 * s.viscosity / (sp.material.density * sp.diameter * sp.diameter);
    target + (-kw * dt).exp() * (omega - target)
}

/// Free flight (no gas) by `dt(i)` (s) under the body acceleration `g` (m/s^2): x1 = x0 +
/// dt (v0 + dt g / 2), v1 = v0 + dt g. Without gravity or segments the velocities are not
/// written back (a quarter of the memory traffic of the stage).
fn free_flight(
    batch: BatchMut<'_>,
    g: Vec3,
    dt: impl Fn(usize) -> f64,
    mut segments: Option<&mut [Segment]>,
) {
    if g == Vec3::zeros() && segments.is_none() {
        for (i, (x, v)) in batch.pos.iter_mut().zip(batch.vel.iter()).enumerate() {
            *x += dt(i) * v;
        }
        return;
    }
    for i in 0..batch.len() {
        let (x0, v0, dt) = (batch.pos[i], batch.vel[i], dt(i));
        batch.pos[i] = x0 + dt * (v0 + 0.5 * dt * g);
        batch.vel[i] = v0 + dt * g;
        if let Some(s) = segments.as_deref_mut() {
            s[i] = Segment {
                r0: x0,
                r1: v0,
                r2: 0.5 * g,
            };
        }
    }
}

/// The Nusselt correlation's inputs of a particle of species `sp` at velocity `v` (m/s) and
/// temperature `tp` (K) in the gas state `s`.
#[inline]
fn heat_input(s: &GasState, sp: &Species, v: &Vec3, tp: Option<f64>) -> HeatInput {
    let d = drag_input(s, sp, v, tp);
    HeatInput {
        re: d.re,
        mach: d.mach,
        prandtl: s.prandtl,
    }
}

/// The temperature (K) after `dt` (s) of a particle at `t0` (K) with Nusselt number `nu`
/// in the gas state `s`: the exact solution of the linear convective exchange, T_g +
/// exp(-z) (T0 - T_g) with z = pi d k Nu dt / (m c_p), plus the radiation at the start
/// temperature, eps sigma pi d^2 (T_env^4 - T0^4) dt phi1(z) / (m c_p); never below 0.
#[inline]
fn heat_step(env: &ForceEnv<'_>, sp: &Species, s: &GasState, nu: f64, t0: f64, dt: f64) -> f64 {
    let mcp = sp.mass * sp.material.heat_capacity;
    let kt = std::f64::consts::PI * sp.diameter * s.conductivity * nu / mcp;
    let z = kt * dt;
    let mut t1 = s.temperature + (-z).exp() * (t0 - s.temperature);
    if let Some(r) = env.radiation {
        let qr = sp.material.emissivity
            * SIGMA_SB
            * std::f64::consts::PI
            * sp.diameter
            * sp.diameter
            * (r.environment_temperature.powi(4) - t0.powi(4));
        t1 += qr / mcp * dt * phi1(z);
    }
    t1.max(0.0)
}

impl Exponential {
    /// Advances particle i of `batch` by `dt(i)` (s).
    fn advance_by(
        &self,
        env: &ForceEnv<'_>,
        batch: BatchMut<'_>,
        dt: impl Fn(usize) -> f64,
        mut segments: Option<&mut [Segment]>,
    ) {
        let n = batch.len();
        let g = env.acceleration;
        let Some(gas) = env.gas else {
            free_flight(batch, g, dt, segments);
            return;
        };
        let heat = !batch.temp.is_empty();
        let temps: Vec<Option<f64>> = (0..n).map(|i| heat.then(|| batch.temp[i])).collect();
        let tp = |i: usize| temps[i];
        // Gas states: once for a uniform field, else at every start position.
        let uniform = gas.uniform_state();
        let mut states = Vec::new();
        if uniform.is_none() {
            states.resize(n, GasState::default());
            env.sample_gas(batch.pos, &mut states);
        } else if n > 0 {
            let mut one = [GasState::default()];
            env.sample_gas(&batch.pos[..1], &mut one);
        }
        let state = |i: usize| -> &GasState { uniform.as_ref().unwrap_or_else(|| &states[i]) };
        // Drag factors f = C_D Re / 24 at the start.
        let stokes = env.drag.is_none_or(|d| d.is_stokes());
        let mut f = vec![1.0; n];
        if !stokes {
            let inputs: Vec<DragInput> = (0..n)
                .map(|i| {
                    let sp = env.species.get(batch.species[i]);
                    drag_input(state(i), sp, &batch.vel[i], tp(i))
                })
                .collect();
            env.drag_correction(&inputs, &mut f);
        }
        // Half the vorticity at the start positions, for spin.
        let mut half_vorticity = Vec::new();
        if !batch.omega.is_empty() {
            half_vorticity.resize(n, Vec3::zeros());
            if uniform.is_none() {
                gas.vorticity(batch.pos, &mut half_vorticity);
                half_vorticity.iter_mut().for_each(|w| *w *= 0.5);
            }
        }
        // Nusselt numbers at the start, for heat.
        let mut nu = Vec::new();
        if heat {
            let inputs: Vec<HeatInput> = (0..n)
                .map(|i| {
                    let sp = env.species.get(batch.species[i]);
                    heat_input(state(i), sp, &batch.vel[i], tp(i))
                })
                .collect();
            nu.resize(n, 2.0);
            env.nusselt(&inputs, &mut nu);
        }
        let exact = uniform.is_some() && stokes;
        let lift = env.lift && !batch.omega.is_empty();
        // the body acceleration of each particle (with the lift at the start, if any)
        let accel = |s: &GasState, sp: &Species, v0: Vec3, omega: Option<(&Vec3, &Vec3)>| {
            body_acceleration(g, s, sp, v0, omega.filter(|_| lift))
        };
        // the predictors of a block of particles, and the gas and drag at their ends in
        // one call each (a call a particle would cost a virtual call and a shared
        // counter's update each); only the steps that must be halved sample particle by
        // particle. The block's buffers stay small (buffers for a whole batch of 2048 were
        // fresh pages from the system at each call).
        let len = if exact { 0 } else { n.min(BLOCK) };
        // the start's drag rate and body acceleration of each particle of a block
        let mut start = vec![(0.0, Vec3::zeros()); n.min(BLOCK)];
        let mut predicted = vec![(Vec3::zeros(), Vec3::zeros()); len];
        let mut at = vec![Vec3::zeros(); len];
        let mut ends = vec![GasState::default(); len];
        let mut f1 = vec![1.0; len];
        let mut inputs = vec![DragInput::default(); if stokes { 0 } else { len }];
        for first in (0..n).step_by(BLOCK) {
            let m = BLOCK.min(n - first);
            for (b, i) in (first..first + m).enumerate() {
                let s = state(i);
                let sp = env.species.get(batch.species[i]);
                let v0 = batch.vel[i];
                let g = accel(s, sp, v0, half_vorticity.get(i).zip(batch.omega.get(i)));
                start[b] = (rate(s, sp, f[i]), g);
                if !exact {
                    predicted[b] = exp_step(batch.pos[i], v0, s.velocity, start[b].0, g, dt(i));
                    at[b] = predicted[b].0;
                }
            }
            if !exact {
                env.sample_gas(&at[..m], &mut ends[..m]);
                if !stokes {
                    for (b, i) in (first..first + m).enumerate() {
                        let sp = env.species.get(batch.species[i]);
                        inputs[b] = drag_input(&ends[b], sp, &predicted[b].1, tp(i));
                    }
                    env.drag_correction(&inputs[..m], &mut f1[..m]);
                }
            }
            for (b, i) in (first..first + m).enumerate() {
                let s = state(i);
                let sp = env.species.get(batch.species[i]);
                let (k, g) = start[b];
                let (x0, v0, dt) = (batch.pos[i], batch.vel[i], dt(i));
                let (x1, v1) = if exact {
                    exp_step(x0, v0, s.velocity, k, g, dt)
                } else {
                    let end = (ends[b].velocity, rate(&ends[b], sp, f1[b]));
                    let fx = Fixed {
                        sp,
                        tp: tp(i),
                        stokes,
                        g,
                    };
                    self.correct(
                        env,
                        &fx,
                        (x0, v0),
                        (s.velocity, k),
                        predicted[b],
                        end,
                        dt,
                        0,
                    )
                };
                batch.pos[i] = x1;
                batch.vel[i] = v1;
                if let Some(seg) = segments.as_deref_mut() {
                    seg[i] = Segment {
                        r0: x0,
                        r1: v0,
                        r2: (x1 - x0 - dt * v0) / (dt * dt),
                    };
                }
                if heat {
                    batch.temp[i] = heat_step(env, sp, s, nu[i], batch.temp[i], dt);
                }
            }
        }
        for (i, target) in half_vorticity.iter().enumerate() {
            let sp = env.species.get(batch.species[i]);
            batch.omega[i] = spin_step(state(i), sp, target, batch.omega[i], dt(i));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drag::Henderson;
    use crate::gas::ShockLayer;
    use dusty_core::particles::{ParticleState, Particles};
    use dusty_core::species::{Material, SpeciesTable};
    use dusty_core::work::Work;

    /// The pair from one `exp_m1` is the two functions' values, bit for bit, from z = 0
    /// through the series' edge at 0.05 to the stiff range.
    #[test]
    fn phi12_is_phi1_and_phi2_bit_for_bit() {
        let mut zs = vec![0.0, f64::MIN_POSITIVE, 0.05, 1e300];
        zs.extend([0.05f64.next_down(), 0.05f64.next_up()]);
        let mut z = 1e-300;
        while z < 1e6 {
            zs.push(z);
            z *= 1.37;
        }
        for z in zs {
            let (a, b) = phi12(z);
            assert_eq!(a.to_bits(), phi1(z).to_bits(), "phi1({z:e})");
            assert_eq!(b.to_bits(), phi2(z).to_bits(), "phi2({z:e})");
        }
    }

    /// A particle's step does not depend on the batch it is advanced in: 700 particles
    /// (two whole blocks of predicted ends and a part) on a line through the bow shock of
    /// the Mach 6 layer, with Henderson drag, some halving their steps, advanced all at
    /// once and one at a time, end with the same bits; the gas is sampled twice a
    /// particle or more (the start and the predicted end).
    #[test]
    fn a_step_is_the_same_bits_in_a_batch_and_alone() {
        let gas = ShockLayer::new(
            223.15,
            26436.0,
            6.0,
            crate::gas::PerfectGas {
                gamma: 1.4,
                r: 287.05,
                prandtl: 0.72,
            },
            0.03,
            Vec3::zeros(),
        );
        let material = Material {
            density: 3987.0,
            heat_capacity: 753.0,
            emissivity: 0.0,
            melting_point: None,
        };
        let species = SpeciesTable::new(vec![Species::new("alumina", material, 1e-5)]);
        let work = Work::default();
        let env = ForceEnv {
            gas: Some(&gas),
            drag: Some(&Henderson),
            heat: None,
            radiation: None,
            acceleration: Vec3::zeros(),
            lift: false,
            species: &species,
            work: &work,
        };
        let n = 2 * BLOCK + 188;
        let mut all = Particles::new(1.0, false, false);
        for k in 0..n {
            // x from -4 cm (free stream) to -3.1 cm (behind the shock, 3.47 cm upstream
            // of the centre), some off the axis
            let f = k as f64 / n as f64;
            all.push(ParticleState {
                pos: Vec3::new(-0.04 + 0.009 * f, 0.002 * (k % 7) as f64, 0.0),
                vel: Vec3::new(1796.8, 0.0, 0.0),
                omega: Vec3::zeros(),
                temp: 0.0,
                species: 0,
            });
        }
        let (dt, it) = (1e-6, Exponential::default());
        let mut alone = all.clone();
        let mut segs = vec![Segment::default(); n];
        it.advance(&env, all.batch_mut(), dt, Some(&mut segs));
        let samples = work.counts().gas_samples;
        assert!(
            samples > 2 * n as u64,
            "{samples} samples for {n} particles: no halving"
        );
        for (i, b) in alone.chunks_mut(1).into_iter().enumerate() {
            let mut seg = [Segment::default()];
            it.advance(&env, b, dt, Some(&mut seg));
            assert_eq!(
                seg[0].r2.map(f64::to_bits),
                segs[i].r2.map(f64::to_bits),
                "{i}"
            );
        }
        for i in 0..n {
            assert_eq!(all.pos[i].map(f64::to_bits), alone.pos[i].map(f64::to_bits));
            assert_eq!(all.vel[i].map(f64::to_bits), alone.vel[i].map(f64::to_bits));
        }
        // the particles that crossed the shock slowed down, the others kept their speed
        let slowed = (0..n).filter(|&i| all.vel[i].x < 1796.8 - 1.0).count();
        assert!(slowed > n / 10 && slowed < n, "{slowed} of {n} slowed");
    }
}
