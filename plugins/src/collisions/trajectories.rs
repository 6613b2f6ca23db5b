//! `trajectories`: the paper's discrete trajectories method, a steady solution without
//! inter-particle collisions.
//!
//! The inflow face is cut into `grid = [n1, n2]` equal stream tubes; one trajectory starts
//! at the centre of each at t = 0, with the inflow velocity, and carries the tube's
//! discharge Q = n V_n A_tube (real particles per second; n the real number density of the
//! inflow, V_n its velocity normal to the face, A_tube the tube's area). The trajectories
//! are integrated through the gas, bounce on the obstacle like any particle, and the run
//! ends when all have left the domain. Every hit counts with the weight Q, so the surface
//! statistics are rates without a sampling time (the `surface` diagnostic sees a steady
//! method and divides by 1 s). One trajectory per tube instead of a stream of random
//! particles: noise-free, and far cheaper than an unsteady collisionless run, with which
//! it must agree.
//!
//! On the upstream face of a `sector` the tubes are rings of equal area (n1 of them, the
//! first index, r_k = R sqrt((k + 1/2) / n1) at their centres) cut into n2 arcs: the
//! flow about the axis is axisymmetric, so the resolution belongs to the rings (the
//! first ring of 200 in a 4 cm wedge reaches 2.8 mm from the axis, half the band of
//! 0-5 degrees on a 3 cm sphere; `grid = [4000, 10]` puts it within 0.63 mm).

use super::NoCollisions;
use dusty_core::Vec3;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::particles::{ParticleState, Particles};
use dusty_core::plugin::{CollisionDetector, CollisionDetectorConfig, Domain, SteadyPlacement};
use dusty_core::scene::Injector;
use serde::{Deserialize, Serialize};

fn default_grid() -> [u32; 2] {
    [100, 100]
}

/// Config of `trajectories`.
///
/// ```toml
/// [collisions]
/// type = "trajectories"
/// grid = [200, 200]   # stream tubes along the inflow face's two axes
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoriesConfig {
    /// Stream tubes along the two axes of the inflow face (in x-y-z order of the axes
    /// other than the face's; on a `sector`'s upstream face: rings, then arcs).
    #[serde(default = "default_grid")]
    pub grid: [u32; 2],
}

#[typetag::serde(name = "trajectories")]
impl CollisionDetectorConfig for TrajectoriesConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn CollisionDetector>, ParamError> {
        if self.grid.contains(&0) {
            return Err(ctx.error(
                "grid",
                format!("both counts must be at least 1, got {:?}", self.grid),
            ));
        }
        // one trajectory a tube (on each inflow face of the first face's discharge)
        let tubes = self.grid[0] as u64 * self.grid[1] as u64;
        if tubes > ctx.scene.max_particles {
            return Err(ctx.error(
                "grid",
                format!(
                    "{:?} makes {tubes} stream tubes, more than [run] max_particles = {}: \
                     take fewer tubes, or {}",
                    self.grid,
                    ctx.scene.max_particles,
                    dusty_core::scene::RAISE_MAX_PARTICLES
                ),
            ));
        }
        Ok(Box::new(NoCollisions { weight: 1.0 }))
    }

    /// The trajectories, one a stream tube, placed at t = 0.
    fn steady(&self, _ctx: &BuildCtx) -> Result<Option<Box<dyn SteadyPlacement>>, ParamError> {
        Ok(Some(Box::new(Trajectories { grid: self.grid })))
    }
}
dusty_core::register_plugin!(
    CollisionDetector,
    "trajectories",
    "discrete trajectories: steady, one trajectory per stream tube with its discharge rate"
);

/// The discrete trajectories method's placement (its particles collide with nothing but
/// the body: the detector is [`NoCollisions`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trajectories {
    /// Tubes per axis.
    pub grid: [u32; 2],
}

impl SteadyPlacement for Trajectories {
    fn initial_particles(
        &mut self,
        injectors: &[Injector],
        domain: &dyn Domain,
        particles: &mut Particles,
    ) {
        let tubes = self.grid[0] as f64 * self.grid[1] as f64;
        let mut weight = None;
        for inj in injectors {
            // with F = 1 the injector's rate is in real particles per second
            let q = inj.rate / tubes;
            match weight {
                None => weight = Some(q),
                Some(w) if (w - q).abs() > 1e-12 * w => {
                    // tubes of different discharge cannot share one weight: keep the first
                    // face's (documented: one inflow face)
                    continue;
                }
                _ => {}
            }
            for k1 in 0..self.grid[0] {
                for k2 in 0..self.grid[1] {
                    // the centre of tube (k1, k2) of equal-area tubes
                    let u = [
                        (k1 as f64 + 0.5) / self.grid[0] as f64,
                        (k2 as f64 + 0.5) / self.grid[1] as f64,
                    ];
                    let p = domain.face_point(inj.axis, inj.upper, u);
                    particles.push(ParticleState {
                        pos: p,
                        vel: inj.velocity,
                        omega: Vec3::zeros(),
                        temp: inj.temperature,
                        species: inj.species,
                    });
                }
            }
        }
        if let Some(w) = weight {
            particles.weight = w;
        }
    }

    fn finished(&self, particles: &Particles) -> bool {
        particles.is_empty()
    }
}
