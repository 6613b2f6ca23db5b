//! Particle motion over a step: the forces a particle feels and the integrator that
//! advances it and describes its path as a polynomial.

use crate::build::{BuildCtx, ParamError};
use crate::math::Vec3;
use crate::particles::BatchMut;
use crate::plugin::{DragInput, DragLaw, GasField, GasState, HeatInput, HeatLaw};
use crate::species::SpeciesTable;
use crate::work::Work;
use std::fmt;

/// A particle's path over (part of) a step: `r(s) = r0 + r1 s + r2 s^2` for `s` the time
/// since the start of the segment (s), positions in m. Free flight has `r2 = 0`; the DEM
/// solves contact times on these polynomials.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Segment {
    /// Position at s = 0 (m).
    pub r0: Vec3,
    /// Velocity at s = 0 (m/s).
    pub r1: Vec3,
    /// Half the (mean) acceleration (m/s^2).
    pub r2: Vec3,
}

impl Segment {
    /// Straight flight from `r0` at velocity `v`.
    pub fn linear(r0: Vec3, v: Vec3) -> Self {
        Self {
            r0,
            r1: v,
            r2: Vec3::zeros(),
        }
    }

    /// Position at time `s` after the segment start (m).
    #[inline]
    pub fn position(&self, s: f64) -> Vec3 {
        self.r0 + s * (self.r1 + s * self.r2)
    }

    /// Velocity dr/ds at time `s` (m/s).
    #[inline]
    pub fn velocity(&self, s: f64) -> Vec3 {
        self.r1 + 2.0 * s * self.r2
    }

    /// The same path with its origin moved to `s0`: `r'(s) = r(s + s0)`.
    #[inline]
    pub fn shifted(&self, s0: f64) -> Self {
        Self {
            r0: self.position(s0),
            r1: self.velocity(s0),
            r2: self.r2,
        }
    }
}

/// Radiative exchange of grey particles with surroundings at one temperature:
/// `q_r = eps sigma_SB pi d^2 (T_env^4 - T_p^4)` (W), eps from the material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Radiation {
    /// Temperature of the surroundings T_env (K).
    pub environment_temperature: f64,
}

/// What acts on particles during a step. Only what the scene has is `Some`.
#[derive(Clone, Copy)]
pub struct ForceEnv<'a> {
    /// The gas, if any.
    pub gas: Option<&'a dyn GasField>,
    /// The drag law (present whenever there is a gas).
    pub drag: Option<&'a dyn DragLaw>,
    /// The heat law, if particle temperatures are tracked.
    pub heat: Option<&'a dyn HeatLaw>,
    /// Radiative exchange, if enabled.
    pub radiation: Option<Radiation>,
    /// Uniform body acceleration, e.g. gravity (m/s^2).
    pub acceleration: Vec3,
    /// Whether the Rubinow-Keller lift acts on spinning particles (docs/theory.md section 5):
    /// F = pi a^3 rho_g (Omega_rel x w), Omega_rel = curl(u)/2 - omega_p, w = u - v; as an
    /// acceleration (3/4) (rho_g / rho_p) (Omega_rel x w).
    pub lift: bool,
    /// The species table.
    pub species: &'a SpeciesTable,
    /// Work counters.
    pub work: &'a Work,
}

impl fmt::Debug for ForceEnv<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ForceEnv")
            .field("gas", &self.gas.is_some())
            .field("drag", &self.drag.is_some())
            .field("heat", &self.heat.is_some())
            .field("radiation", &self.radiation)
            .field("acceleration", &self.acceleration)
            .field("lift", &self.lift)
            .finish()
    }
}

impl ForceEnv<'_> {
    /// Samples the gas at `points` and counts the work. Panics if there is no gas: check
    /// `self.gas` first.
    pub fn sample_gas(&self, points: &[Vec3], out: &mut [GasState]) {
        Work::add(&self.work.gas_samples, points.len());
        self.gas
            .expect("sample_gas without a gas")
            .sample(points, out);
    }

    /// Drag correction factors f = C_D Re / 24, counting the work. Without a drag law,
    /// f = 1 (Stokes).
    pub fn drag_correction(&self, inputs: &[DragInput], out: &mut [f64]) {
        Work::add(&self.work.drag_evaluations, inputs.len());
        match self.drag {
            Some(d) => d.correction(inputs, out),
            None => out.fill(1.0),
        }
    }

    /// Nusselt numbers, counting the work. Without a heat law, Nu = 2 (conduction into
    /// still gas).
    pub fn nusselt(&self, inputs: &[HeatInput], out: &mut [f64]) {
        Work::add(&self.work.heat_evaluations, inputs.len());
        match self.heat {
            Some(h) => h.nusselt(inputs, out),
            None => out.fill(2.0),
        }
    }

    /// Whether particles feel nothing but `acceleration`: no gas.
    pub fn is_free_flight(&self) -> bool {
        self.gas.is_none()
    }
}

/// Advances particles over a time interval.
pub trait ParticleIntegrator: Send + Sync + fmt::Debug {
    /// Advances every particle of `batch` by `dt` (s) in place (position, velocity, and
    /// spin and temperature where the store tracks them). If `segments` is given (same
    /// length as the batch) it receives each particle's path over the interval, with
    /// `r0` the start position and `position(dt)` the end position.
    fn advance(
        &self,
        env: &ForceEnv<'_>,
        batch: BatchMut<'_>,
        dt: f64,
        segments: Option<&mut [Segment]>,
    );

    /// Advances particle k of `batch` by `dts[k]` (s), each its own interval (the
    /// re-integrations after wall hits, from each hit to the step end), with the paths as
    /// in [`advance`](ParticleIntegrator::advance). The default calls `advance` on one
    /// particle at a time; an integrator whose particles are independent does better
    /// with one pass (the same bits either way).
    fn advance_each(
        &self,
        env: &ForceEnv<'_>,
        batch: BatchMut<'_>,
        dts: &[f64],
        mut segments: Option<&mut [Segment]>,
    ) {
        let BatchMut {
            offset,
            pos,
            vel,
            omega,
            temp,
            species,
        } = batch;
        for (k, &dt) in dts.iter().enumerate().take(pos.len()) {
            let one = BatchMut {
                offset: offset + k,
                pos: &mut pos[k..k + 1],
                vel: &mut vel[k..k + 1],
                omega: if omega.is_empty() {
                    &mut []
                } else {
                    &mut omega[k..k + 1]
                },
                temp: if temp.is_empty() {
                    &mut []
                } else {
                    &mut temp[k..k + 1]
                },
                species: &species[k..k + 1],
            };
            let seg = segments.as_deref_mut().map(|s| &mut s[k..k + 1]);
            self.advance(env, one, dt, seg);
        }
    }
}

/// Config of a [`ParticleIntegrator`] (`[integrator]`).
#[typetag::serde(tag = "type")]
pub trait IntegratorConfig: fmt::Debug + Send + Sync {
    /// Builds the integrator.
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn ParticleIntegrator>, ParamError>;
}
super::plugin_kind!(IntegratorConfig, Integrator);
