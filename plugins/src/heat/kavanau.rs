//! `kavanau`: the Ranz-Marshall Nusselt number corrected for compressibility and
//! rarefaction (Kavanau 1955): Nu = Nu0 / (1 + 3.42 Nu0 M / (Re Pr)).

use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{HeatInput, HeatLaw, HeatLawConfig};
use serde::{Deserialize, Serialize};

/// Config of `kavanau` (no parameters).
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KavanauConfig {}

#[typetag::serde(name = "kavanau")]
impl HeatLawConfig for KavanauConfig {
    fn build(&self, _ctx: &BuildCtx) -> Result<Box<dyn HeatLaw>, ParamError> {
        Ok(Box::new(Kavanau))
    }
}
dusty_core::register_plugin!(
    HeatLaw,
    "kavanau",
    "Ranz-Marshall with Kavanau's correction: Nu0 / (1 + 3.42 Nu0 M / (Re Pr))"
);

/// Kavanau's law.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Kavanau;

impl HeatLaw for Kavanau {
    fn nusselt(&self, inputs: &[HeatInput], out: &mut [f64]) {
        for (i, o) in inputs.iter().zip(out.iter_mut()) {
            let nu0 = 2.0 + 0.6 * i.re.max(0.0).sqrt() * i.prandtl.cbrt();
            *o = if i.re > 0.0 {
                nu0 / (1.0 + 3.42 * nu0 * i.mach / (i.re * i.prandtl))
            } else {
                nu0
            };
        }
    }
}
