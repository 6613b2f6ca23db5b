//! `loth`: Loth's drag coefficient of a sphere (Loth 2008, AIAA J. 46:2219), as docs/theory.md
//! section 3 gives it: a compression-dominated branch for Re > 45 and a rarefaction-
//! dominated branch for Re <= 45, with Kn = sqrt(pi gamma / 2) M / Re and S = M sqrt(gamma/2).
//! The factor returned is f = C_D Re / 24.

use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{DragInput, DragLaw, DragLawConfig};
use serde::{Deserialize, Serialize};

/// Config of `loth` (no parameters).
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LothConfig {}

#[typetag::serde(name = "loth")]
impl DragLawConfig for LothConfig {
    fn build(&self, _ctx: &BuildCtx) -> Result<Box<dyn DragLaw>, ParamError> {
        Ok(Box::new(Loth))
    }
}
dusty_core::register_plugin!(
    DragLaw,
    "loth",
    "Loth (2008): compression and rarefaction branches, all Mach and Knudsen numbers"
);

/// Loth's law.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Loth;

/// The error function, to 1e-15: Taylor series below 2.5, continued fraction above.
pub fn erf(x: f64) -> f64 {
    let a = x.abs();
    let v = if a < 2.5 {
        let mut term = a;
        let mut sum = a;
        let x2 = a * a;
        for n in 1..200 {
            term *= -x2 / n as f64;
            let add = term / (2 * n + 1) as f64;
            sum += add;
            if add.abs() < 1e-17 * sum.abs() {
                break;
            }
        }
        sum * 2.0 / std::f64::consts::PI.sqrt()
    } else {
        // erfc(a) = exp(-a^2)/sqrt(pi) / (a + 1/2/(a + 1/(a + 3/2/(a + ...))))
        let mut f = a;
        for n in (1..60).rev() {
            f = a + (n as f64 * 0.5) / f;
        }
        1.0 - (-a * a).exp() / (std::f64::consts::PI.sqrt() * f)
    };
    if x < 0.0 { -v } else { v }
}

/// f = C_D Re / 24 of Loth's law.
pub fn loth_f(re: f64, m: f64, gamma: f64, tr: f64) -> f64 {
    if re <= 0.0 {
        return 1.0;
    }
    let base = 1.0 + 0.15 * re.powf(0.687);
    if re > 45.0 {
        let cm = if m < 1.45 {
            5.0 / 3.0 + 2.0 / 3.0 * (3.0 * (m + 0.1).ln()).tanh()
        } else {
            2.044 + 0.2 * (-1.8 * (m / 1.5).ln().powi(2)).exp()
        };
        let gm = if m < 0.89 {
            1.0 - 1.525 * m.powi(4)
        } else {
            2e-4 + 8e-4 * (12.77 * (m - 2.02)).tanh()
        };
        let hm = 1.0 - 0.258 * cm / (1.0 + 514.0 * gm);
        let cd = 24.0 / re * base * hm + 0.42 * cm / (1.0 + 42_500.0 * gm * re.powf(-1.16));
        cd * re / 24.0
    } else {
        let kn = (0.5 * std::f64::consts::PI * gamma).sqrt() * m / re;
        let ckn_f = base / (1.0 + kn * (2.514 + 0.8 * (-0.55 / kn.max(1e-300)).exp()));
        if m < 1e-4 {
            return ckn_f;
        }
        let s = m * (0.5 * gamma).sqrt();
        let s2 = s * s;
        let cfm = (1.0 + 2.0 * s2) * (-s2).exp() / (s2 * s * std::f64::consts::PI.sqrt())
            + (4.0 * s2 * s2 + 4.0 * s2 - 1.0) * erf(s) / (2.0 * s2 * s2)
            + 2.0 / (3.0 * s) * (std::f64::consts::PI * tr).sqrt();
        let cfm_re = cfm / (1.0 + (cfm / 1.63 - 1.0) * (re / 45.0).sqrt());
        let m4 = m.powi(4);
        (ckn_f + m4 * cfm_re * re / 24.0) / (1.0 + m4)
    }
}

impl DragLaw for Loth {
    fn correction(&self, inputs: &[DragInput], out: &mut [f64]) {
        for (i, o) in inputs.iter().zip(out.iter_mut()) {
            *o = loth_f(i.re, i.mach, i.gamma, i.temp_ratio);
        }
    }
}
