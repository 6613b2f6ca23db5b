//! `constant`: the same restitution coefficient e for every impact.

use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{RestitutionLaw, RestitutionLawConfig};
use dusty_core::units::Ratio;
use serde::{Deserialize, Serialize};

/// Config of `constant`: `restitution = { type = "constant", e = 0.5 }`.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstantConfig {
    /// e in [0, 1].
    pub e: Ratio,
}

#[typetag::serde(name = "constant")]
impl RestitutionLawConfig for ConstantConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn RestitutionLaw>, ParamError> {
        Ok(Box::new(Constant(ctx.within(
            "e",
            self.e.si(),
            0.0,
            1.0,
        )?)))
    }
}
dusty_core::register_plugin!(RestitutionLaw, "constant", "the same e for every impact");

/// A constant e.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constant(pub f64);

impl RestitutionLaw for Constant {
    fn restitution(&self, _speeds: &[f64], out: &mut [f64]) {
        out.fill(self.0);
    }
}
