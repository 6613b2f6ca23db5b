//! `none`: no gas. The scene then computes no drag and samples nothing.

use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{GasField, GasFieldConfig};
use serde::{Deserialize, Serialize};

/// Config of gas `none` (no parameters).
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoGasConfig {}

#[typetag::serde(name = "none")]
impl GasFieldConfig for NoGasConfig {
    fn build(&self, _ctx: &BuildCtx) -> Result<Option<Box<dyn GasField>>, ParamError> {
        Ok(None)
    }
}
dusty_core::register_plugin!(GasField, "none", "no gas: particles fly freely (vacuum)");
