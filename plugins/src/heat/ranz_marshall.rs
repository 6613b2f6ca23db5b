//! `ranz_marshall`: Nu = 2 + 0.6 Re^(1/2) Pr^(1/3) (Ranz and Marshall 1952).

use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{HeatInput, HeatLaw, HeatLawConfig};
use serde::{Deserialize, Serialize};

/// Config of `ranz_marshall` (no parameters).
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RanzMarshallConfig {}

#[typetag::serde(name = "ranz_marshall")]
impl HeatLawConfig for RanzMarshallConfig {
    fn build(&self, _ctx: &BuildCtx) -> Result<Box<dyn HeatLaw>, ParamError> {
        Ok(Box::new(RanzMarshall))
    }
}
dusty_core::register_plugin!(HeatLaw, "ranz_marshall", "Nu = 2 + 0.6 Re^1/2 Pr^1/3");

/// Ranz and Marshall's law.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RanzMarshall;

impl HeatLaw for RanzMarshall {
    fn nusselt(&self, inputs: &[HeatInput], out: &mut [f64]) {
        for (i, o) in inputs.iter().zip(out.iter_mut()) {
            *o = 2.0 + 0.6 * i.re.max(0.0).sqrt() * i.prandtl.cbrt();
        }
    }
}
