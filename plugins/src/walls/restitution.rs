//! `restitution`: with n the normal into the wall and v_n = v.n > 0 the normal impact
//! speed, the velocity after the hit is v' = e_t (v - v_n n) - e_n v_n n: the normal
//! component reversed and scaled by e_n, the tangential one scaled by e_t. Spin is left
//! alone. The energy lost is (1/2) m (|v|^2 - |v'|^2).

use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{WallImpact, WallModel, WallModelConfig};
use dusty_core::units::Ratio;
use serde::{Deserialize, Serialize};

fn default_tangential() -> Ratio {
    Ratio::new(1.0)
}

/// Config of `restitution`: `wall = { type = "restitution", normal = 0.5, tangential = 1.0 }`.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RestitutionWallConfig {
    /// e_n in [0, 1].
    pub normal: Ratio,
    /// e_t in [0, 1].
    #[serde(default = "default_tangential")]
    pub tangential: Ratio,
}

#[typetag::serde(name = "restitution")]
impl WallModelConfig for RestitutionWallConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn WallModel>, ParamError> {
        Ok(Box::new(RestitutionWall {
            normal: ctx.within("normal", self.normal.si(), 0.0, 1.0)?,
            tangential: ctx.within("tangential", self.tangential.si(), 0.0, 1.0)?,
        }))
    }
}
dusty_core::register_plugin!(
    WallModel,
    "restitution",
    "normal and tangential restitution coefficients"
);

/// The restitution wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RestitutionWall {
    /// e_n.
    pub normal: f64,
    /// e_t.
    pub tangential: f64,
}

impl WallModel for RestitutionWall {
    fn reflect(&self, impacts: &mut [WallImpact]) {
        for im in impacts {
            let vn = im.v.dot(&im.n);
            if vn <= 0.0 {
                im.dissipated = 0.0;
                continue;
            }
            let before = im.v.norm_squared();
            im.v = self.tangential * (im.v - vn * im.n) - self.normal * vn * im.n;
            im.dissipated = 0.5 * im.m * (before - im.v.norm_squared());
        }
    }
}
