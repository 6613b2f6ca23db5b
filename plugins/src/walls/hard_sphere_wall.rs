//! `hard_sphere_wall`: the hard-sphere collision of docs/theory.md section 6 with the wall as
//! a second body of infinite mass at rest (m2/M = 1, v2 = omega2 = 0): restitution e and
//! Coulomb friction f, sliding or sticking, spin included.

use crate::models::hard_sphere::apply;
use dusty_core::Vec3;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{Impact, WallImpact, WallModel, WallModelConfig};
use dusty_core::units::Ratio;
use serde::{Deserialize, Serialize};

fn default_friction() -> Ratio {
    Ratio::new(0.0)
}

/// Config of `hard_sphere_wall`:
/// `wall = { type = "hard_sphere_wall", restitution = 0.5, friction = 0.3 }`.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HardSphereWallConfig {
    /// e in [0, 1].
    pub restitution: Ratio,
    /// f >= 0.
    #[serde(default = "default_friction")]
    pub friction: Ratio,
}

#[typetag::serde(name = "hard_sphere_wall")]
impl WallModelConfig for HardSphereWallConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn WallModel>, ParamError> {
        Ok(Box::new(HardSphereWall {
            restitution: ctx.within("restitution", self.restitution.si(), 0.0, 1.0)?,
            friction: ctx.non_negative("friction", self.friction.si())?,
        }))
    }
}
dusty_core::register_plugin!(
    WallModel,
    "hard_sphere_wall",
    "hard-sphere impact on a wall of infinite mass: restitution and friction, with spin"
);

/// The hard-sphere wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HardSphereWall {
    /// e.
    pub restitution: f64,
    /// f.
    pub friction: f64,
}

impl WallModel for HardSphereWall {
    fn reflect(&self, impacts: &mut [WallImpact]) {
        for w in impacts {
            let mut im = Impact {
                n: w.n,
                v1: w.v,
                v2: Vec3::zeros(),
                w1: w.w,
                w2: Vec3::zeros(),
                m1: w.m,
                m2: f64::INFINITY,
                a1: w.a,
                a2: 0.0,
                force_elastic: false,
                dissipated: 0.0,
            };
            apply(&mut im, self.restitution, self.friction);
            w.v = im.v1;
            w.w = im.w1;
            w.dissipated = im.dissipated;
        }
    }

    fn uses_spin(&self) -> bool {
        self.friction > 0.0
    }
}
