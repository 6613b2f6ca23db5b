//! `exponential`: the exponential integrator for particle motion.
//!
//! Over a step the gas velocity u, the drag rate k and the body acceleration g are frozen
//! at the particle's start state. With w0 = v0 - u the equation dv/dt = -k (v - u) + g
//! then has the exact solution
//!
//! - v(t) = u + w0 e^{-kt} + g t phi1(kt)
//! - x(t) = x0 + u t + w0 t phi1(kt) + g t^2 phi2(kt)
//!
//! with phi1(z) = (1 - e^{-z})/z and phi2(z) = (z - 1 + e^{-z})/z^2. It is exact for Stokes
//! drag in a uniform gas, stable for any k dt (stiff particles relax to u, never overshoot),
//! and reduces to free flight for k = 0. The drag rate is k = 18 mu f / (rho_p d^2) with the
//! drag law's factor f = C_D Re / 24 at the start state.
//!
//! Spin (if tracked) relaxes to half the gas vorticity at the Stokes rate
//! k_w = 8 pi mu a^3 / I = 60 mu / (rho_p d^2).
//!
//! The path polynomial given to the DEM is r(s) = x0 + v0 s + r2 s^2 with r2 chosen so
//! that r(dt) is the exact end position.
//!
//! Not yet here (sphere scene, issue 5): re-evaluation of k along the path with error
//! control for drag laws that depend on |w| and for fields that vary along the path, and
//! heat exchange.

use dusty_core::Vec3;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::particles::BatchMut;
use dusty_core::plugin::{
    DragInput, ForceEnv, GasState, IntegratorConfig, ParticleIntegrator, Segment,
};
use serde::{Deserialize, Serialize};

/// Config of `exponential` (no parameters).
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExponentialConfig {}

#[typetag::serde(name = "exponential")]
impl IntegratorConfig for ExponentialConfig {
    fn build(&self, _ctx: &BuildCtx) -> Result<Box<dyn ParticleIntegrator>, ParamError> {
        Ok(Box::new(Exponential))
    }
}
dusty_core::register_plugin!(
    Integrator,
    "exponential",
    "exact solution of linearised drag over the step; stable for stiff particles"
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

/// The exponential integrator.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Exponential;

impl ParticleIntegrator for Exponential {
    fn advance(
        &self,
        env: &ForceEnv<'_>,
        batch: BatchMut<'_>,
        dt: f64,
        mut segments: Option<&mut [Segment]>,
    ) {
        let n = batch.len();
        let g = env.acceleration;
        let Some(gas) = env.gas else {
            // Free flight.
            for i in 0..n {
                let (x0, v0) = (batch.pos[i], batch.vel[i]);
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
            return;
        };
        // Gas states: once for a uniform field, else at every start position.
        let uniform = gas.uniform_state();
        let mut states = Vec::new();
        if uniform.is_none() {
            states.resize(n, GasState::default());
            env.sample_gas(batch.pos, &mut states);
        } else {
            let mut one = [GasState::default()];
            env.sample_gas(&batch.pos[..1.min(n)], &mut one[..1.min(n)]);
        }
        let state = |i: usize| -> &GasState { uniform.as_ref().unwrap_or_else(|| &states[i]) };
        // Drag factors f = C_D Re / 24.
        let mut f = vec![1.0; n];
        if !env.drag.is_some_and(|d| d.is_stokes()) {
            let inputs: Vec<DragInput> = (0..n)
                .map(|i| {
                    let s = state(i);
                    let sp = env.species.get(batch.species[i]);
                    let w = (s.velocity - batch.vel[i]).norm();
                    let tp = if batch.temp.is_empty() {
                        s.temperature
                    } else {
                        batch.temp[i]
                    };
                    DragInput {
                        re: s.density * w * sp.diameter / s.viscosity,
                        mach: w / s.sound_speed,
                        temp_ratio: tp / s.temperature,
                        gamma: s.gamma,
                    }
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
        for i in 0..n {
            let s = state(i);
            let sp = env.species.get(batch.species[i]);
            let k = 18.0 * s.viscosity * f[i] / (sp.material.density * sp.diameter * sp.diameter);
            let z = k * dt;
            let (p1, p2) = (phi1(z), phi2(z));
            let (x0, v0) = (batch.pos[i], batch.vel[i]);
            let w0 = v0 - s.velocity;
            let x1 = x0 + dt * (s.velocity + p1 * w0 + dt * p2 * g);
            batch.vel[i] = s.velocity + (-z).exp() * w0 + dt * p1 * g;
            batch.pos[i] = x1;
            if let Some(seg) = segments.as_deref_mut() {
                seg[i] = Segment {
                    r0: x0,
                    r1: v0,
                    r2: (x1 - x0 - dt * v0) / (dt * dt),
                };
            }
        }
        for (i, target) in half_vorticity.iter().enumerate() {
            let s = state(i);
            let sp = env.species.get(batch.species[i]);
            let kw = 60.0 * s.viscosity / (sp.material.density * sp.diameter * sp.diameter);
            batch.omega[i] = target + (-kw * dt).exp() * (batch.omega[i] - target);
        }
    }
}
