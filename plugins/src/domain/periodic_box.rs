//! `periodic_box`: a box periodic on all six faces (the paper's first experiment).

use super::BoxDomain;
use dusty_core::Vec3;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{Boundary, Domain, DomainConfig};
use dusty_core::units::Length;
use serde::{Deserialize, Serialize};

/// Config of `periodic_box`.
///
/// ```toml
/// [domain]
/// type = "periodic_box"
/// size = [0.01, 0.01, 0.01]   # m
/// origin = [0, 0, 0]          # lower corner, m (default)
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeriodicBoxConfig {
    /// Edge lengths (m).
    pub size: [Length; 3],
    /// Lower corner (m).
    #[serde(default)]
    pub origin: [Length; 3],
}

#[typetag::serde(name = "periodic_box")]
impl DomainConfig for PeriodicBoxConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn Domain>, ParamError> {
        let mut size = Vec3::zeros();
        for k in 0..3 {
            size[k] = ctx.positive(&format!("size[{k}]"), self.size[k].si())?;
        }
        let min = Vec3::from_fn(|k, _| self.origin[k].si());
        Ok(Box::new(BoxDomain::new(
            min,
            min + size,
            [[Boundary::Periodic; 2]; 3],
        )))
    }
}
dusty_core::register_plugin!(
    Domain,
    "periodic_box",
    "box periodic on every face: size = [Lx, Ly, Lz] (m), origin = lower corner"
);
