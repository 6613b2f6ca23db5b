//! `stokes`: creeping-flow drag, C_D = 24 / Re, so f = 1 and the relaxation time is
//! tau = rho_p d^2 / (18 mu). Valid for Re << 1 and M << 1; in the sphere scene's shock
//! layer (Re ~ 550, M ~ 1.7) it underestimates drag about 25-fold (docs/theory.md section 2).

use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{DragInput, DragLaw, DragLawConfig};
use serde::{Deserialize, Serialize};

/// Config of `stokes` (no parameters).
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StokesConfig {}

#[typetag::serde(name = "stokes")]
impl DragLawConfig for StokesConfig {
    fn build(&self, _ctx: &BuildCtx) -> Result<Box<dyn DragLaw>, ParamError> {
        Ok(Box::new(Stokes))
    }
}
dusty_core::register_plugin!(DragLaw, "stokes", "Stokes drag C_D = 24/Re (creeping flow)");

/// Stokes drag.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stokes;

impl DragLaw for Stokes {
    fn correction(&self, _inputs: &[DragInput], out: &mut [f64]) {
        out.fill(1.0);
    }

    fn is_stokes(&self) -> bool {
        true
    }
}
