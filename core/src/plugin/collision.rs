//! Post-collision state of a pair of hard spheres (or of a sphere on a wall).

use crate::build::{BuildCtx, ParamError};
use crate::math::Vec3;
use crate::species::Species;
use std::fmt;

/// One impact of sphere 1 on sphere 2 (docs/theory.md section 6), filled in by the detector and
/// updated in place by the model.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Impact {
    /// Unit normal from the centre of 1 to the centre of 2 (into the wall for a wall);
    /// the pair approaches when n.(v1 - v2) > 0.
    pub n: Vec3,
    /// Velocity of 1 (m/s).
    pub v1: Vec3,
    /// Velocity of 2 (m/s).
    pub v2: Vec3,
    /// Angular velocity of 1 (rad/s).
    pub w1: Vec3,
    /// Angular velocity of 2 (rad/s).
    pub w2: Vec3,
    /// Mass of 1 (kg).
    pub m1: f64,
    /// Mass of 2 (kg); `f64::INFINITY` for a wall at rest.
    pub m2: f64,
    /// Radius of 1 (m).
    pub a1: f64,
    /// Radius of 2 (m); 0 for a wall.
    pub a2: f64,
    /// Treat as elastic (e = 1) whatever the restitution law says: the TC model of
    /// Luding and McNamara against inelastic collapse.
    pub force_elastic: bool,
    /// Output: kinetic energy lost in the impact (J), for one real pair.
    pub dissipated: f64,
}

impl Impact {
    /// The impact of two particles of species `s1` and `s2` (their masses and radii), with
    /// normal `n` from 1 to 2, velocities (m/s) and angular velocities (rad/s), nothing
    /// dissipated yet.
    #[inline]
    pub fn pair(
        n: Vec3,
        (v1, w1): (Vec3, Vec3),
        (v2, w2): (Vec3, Vec3),
        (s1, s2): (&Species, &Species),
        force_elastic: bool,
    ) -> Self {
        Self {
            n,
            v1,
            v2,
            w1,
            w2,
            m1: s1.mass,
            m2: s2.mass,
            a1: s1.radius,
            a2: s2.radius,
            force_elastic,
            dissipated: 0.0,
        }
    }

    /// The mass fractions (m2/M, m1/M), M = m1 + m2; (1, 0) for a wall.
    #[inline]
    pub fn mass_fractions(&self) -> (f64, f64) {
        if self.m2.is_infinite() {
            (1.0, 0.0)
        } else {
            let m = self.m1 + self.m2;
            (self.m2 / m, self.m1 / m)
        }
    }

    /// Reduced mass mu* = m1 m2 / M (kg); m1 for a wall.
    #[inline]
    pub fn reduced_mass(&self) -> f64 {
        if self.m2.is_infinite() {
            self.m1
        } else {
            self.m1 * self.m2 / (self.m1 + self.m2)
        }
    }
}

/// A collision model: updates velocities and spins of a batch of impacts.
pub trait CollisionModel: Send + Sync + fmt::Debug {
    /// Applies the model to every impact in place, setting `dissipated`. An impact whose
    /// pair does not approach (n.(v1 - v2) <= 0) is left unchanged.
    fn collide(&self, impacts: &mut [Impact]);

    /// Whether the model changes or reads angular velocities (friction): the scene then
    /// tracks particle rotation.
    fn uses_spin(&self) -> bool {
        false
    }
}

/// Config of a [`CollisionModel`] (`[collisions] model`).
#[typetag::serde(tag = "type")]
pub trait CollisionModelConfig: fmt::Debug + Send + Sync {
    /// Builds the model.
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn CollisionModel>, ParamError>;
}
super::plugin_kind!(CollisionModelConfig, CollisionModel);
