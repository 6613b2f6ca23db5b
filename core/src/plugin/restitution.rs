//! Restitution coefficient e of an impact: the ratio of normal speeds after and before.

use crate::build::{BuildCtx, ParamError};
use std::fmt;

/// A restitution law: e in [0, 1] for a batch of impacts.
pub trait RestitutionLaw: Send + Sync + fmt::Debug {
    /// e for each normal impact speed `normal_speeds` (m/s, >= 0) into `out`.
    fn restitution(&self, normal_speeds: &[f64], out: &mut [f64]);
}

/// Config of a [`RestitutionLaw`] (`restitution = { type = ... }` of a collision model).
#[typetag::serde(tag = "type")]
pub trait RestitutionLawConfig: fmt::Debug + Send + Sync {
    /// Builds the law.
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn RestitutionLaw>, ParamError>;
}
super::plugin_kind!(RestitutionLawConfig, RestitutionLaw);
