//! The collision cross-section of a DSMC pair: sigma g, the rate coefficient of the NTC
//! trials (docs/theory.md section 5).

use crate::build::{BuildCtx, ParamError};
use std::fmt;

/// A pair tried for a DSMC collision, as its cross-section sees it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairSpeed {
    /// r_i + r_j, the sum of the radii (m): the centres' distance at contact.
    pub contact: f64,
    /// m_i m_j / (m_i + m_j), the reduced mass (kg).
    pub reduced_mass: f64,
    /// |v_j - v_i|, the relative speed (m/s).
    pub speed: f64,
}

/// sigma(g) g of a batch of pairs, the rate coefficient (m^3/s) whose ratio to the cell's
/// running maximum is the NTC acceptance probability.
pub trait CrossSection: Send + Sync + fmt::Debug {
    /// sigma g (m^3/s) of every pair into `out`.
    fn sigma_g(&self, pairs: &[PairSpeed], out: &mut [f64]);

    /// An upper bound of sigma g (m^3/s) over the pairs of particles of radius at most
    /// `radius` (m) and relative speed at most `speed` (m/s): a cell's first
    /// (sigma g)_max. A bound too low only costs a cell its first trials' right rate
    /// until the running maximum catches up.
    fn bound(&self, radius: f64, speed: f64) -> f64;
}

/// Config of a [`CrossSection`] (`cross_section` of `dsmc_ntc`).
#[typetag::serde(tag = "type")]
pub trait CrossSectionConfig: fmt::Debug + Send + Sync {
    /// Builds the cross-section.
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn CrossSection>, ParamError>;
}
super::plugin_kind!(CrossSectionConfig, CrossSection);
