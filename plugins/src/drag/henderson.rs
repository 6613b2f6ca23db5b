//! `henderson`: Henderson's drag coefficient of a sphere in continuum to rarefied, subsonic
//! to supersonic flow (Henderson 1976, AIAA J. 14:707), as docs/theory.md section 3 gives it.
//! With S = M sqrt(gamma / 2) and T_r = T_p / T_g:
//!
//! - M <= 1: C_D = 24 / [Re + S (4.33 + (3.65 - 1.53 T_r) / (1 + 0.353 T_r) exp(-0.247 Re / S))]
//!   + exp(-0.5 M / sqrt(Re)) [(4.5 + 0.38 (0.03 Re + 0.48 sqrt(Re))) / (1 + 0.03 Re + 0.48 sqrt(Re))
//!   + 0.1 M^2 + 0.2 M^8] + 0.6 S (1 - exp(-M / Re));
//! - M >= 1.75: C_D = [0.9 + 0.34 / M^2 + 1.86 sqrt(M / Re) (2 + 2 / S^2 + 1.058 sqrt(T_r) / S - 1 / S^4)]
//!   / [1 + 1.86 sqrt(M / Re)];
//! - between: linear in M from C_D(M = 1) to C_D(M = 1.75), each end with its own S.
//!
//! The factor returned is f = C_D Re / 24, which tends to 1 (Stokes) as Re and M vanish.

use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{DragInput, DragLaw, DragLawConfig};
use serde::{Deserialize, Serialize};

/// Config of `henderson` (no parameters).
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HendersonConfig {}

#[typetag::serde(name = "henderson")]
impl DragLawConfig for HendersonConfig {
    fn build(&self, _ctx: &BuildCtx) -> Result<Box<dyn DragLaw>, ParamError> {
        Ok(Box::new(Henderson))
    }
}
dusty_core::register_plugin!(
    DragLaw,
    "henderson",
    "Henderson (1976): continuum to rarefied, subsonic to supersonic"
);

/// Henderson's law.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Henderson;

/// Henderson's subsonic formula times Re / 24 (f), for M <= 1.
fn subsonic_f(re: f64, m: f64, gamma: f64, tr: f64) -> f64 {
    let s = m * (0.5 * gamma).sqrt();
    let sq = re.sqrt();
    let first = if s > 0.0 {
        re / (re + s * (4.33 + (3.65 - 1.53 * tr) / (1.0 + 0.353 * tr) * (-0.247 * re / s).exp()))
    } else {
        1.0
    };
    let a = 0.03 * re + 0.48 * sq;
    let wake =
        (-0.5 * m / sq).exp() * ((4.5 + 0.38 * a) / (1.0 + a) + 0.1 * m * m + 0.2 * m.powi(8));
    let rare = 0.6 * s * (1.0 - (-m / re).exp());
    first + re / 24.0 * (wake + rare)
}

/// Henderson's supersonic formula, C_D, for M >= 1.75.
fn supersonic_cd(re: f64, m: f64, gamma: f64, tr: f64) -> f64 {
    let s = m * (0.5 * gamma).sqrt();
    let q = 1.86 * (m / re).sqrt();
    (0.9 + 0.34 / (m * m) + q * (2.0 + 2.0 / (s * s) + 1.058 * tr.sqrt() / s - 1.0 / s.powi(4)))
        / (1.0 + q)
}

/// f = C_D Re / 24 of Henderson's law.
///
/// ```
/// use dusty_plugins::drag::henderson_f;
/// // creeping flow: Stokes
/// assert!((henderson_f(1e-6, 1e-12, 1.4, 1.0) - 1.0).abs() < 1e-3);
/// ```
pub fn henderson_f(re: f64, m: f64, gamma: f64, tr: f64) -> f64 {
    if re <= 0.0 {
        return 1.0;
    }
    if m <= 1.0 {
        subsonic_f(re, m, gamma, tr)
    } else if m >= 1.75 {
        supersonic_cd(re, m, gamma, tr) * re / 24.0
    } else {
        let c1 = subsonic_f(re, 1.0, gamma, tr) * 24.0 / re;
        let c2 = supersonic_cd(re, 1.75, gamma, tr);
        (c1 + 4.0 / 3.0 * (m - 1.0) * (c2 - c1)) * re / 24.0
    }
}

impl DragLaw for Henderson {
    fn correction(&self, inputs: &[DragInput], out: &mut [f64]) {
        for (i, o) in inputs.iter().zip(out.iter_mut()) {
            *o = henderson_f(i.re, i.mach, i.gamma, i.temp_ratio);
        }
    }
}
