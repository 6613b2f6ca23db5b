//! Drag laws (correction factor f = C_D Re / 24): `stokes`, `henderson`, `loth`.

mod henderson;
mod loth;
mod stokes;

pub use henderson::{Henderson, HendersonConfig, henderson_f};
pub use loth::{Loth, LothConfig, erf, loth_f};
pub use stokes::{Stokes, StokesConfig};

#[cfg(test)]
mod tests {
    use super::*;
    use dusty_core::air;

    /// Shock entry in the sphere scene (docs/theory.md section 2): 10 um particles at 1796.8 m/s
    /// meet the gas behind the normal shock (u2 = 341.1 m/s, T2 = 7.9406 T1, rho2 = 5.2683
    /// rho1) at their free-stream temperature.
    fn shock_entry() -> (f64, f64, f64) {
        let (t1, p1) = air::isa(10_000.0).unwrap();
        let g1 = air::state(t1, p1, dusty_core::Vec3::zeros());
        let j = air::normal_shock(6.0, 1.4);
        let t2 = t1 * j.temperature_ratio;
        let rho2 = g1.density * j.density_ratio;
        let v = 6.0 * g1.sound_speed;
        let w = v - v / j.density_ratio;
        let a2 = (1.4 * air::R_AIR * t2).sqrt();
        let re = rho2 * w * 1e-5 / air::sutherland(t2);
        (re, w / a2, t1 / t2)
    }

    #[test]
    fn shock_entry_conditions_are_those_of_the_theory_manual() {
        let (re, m, _) = shock_entry();
        assert!((re - 550.0).abs() < 10.0, "Re {re}");
        assert!((m - 1.7).abs() < 0.05, "M {m}");
    }

    #[test]
    fn henderson_and_loth_at_shock_entry_within_2_percent() {
        let (re, m, tr) = shock_entry();
        let cd_h = henderson_f(re, m, 1.4, tr) * 24.0 / re;
        let cd_l = loth_f(re, m, 1.4, tr) * 24.0 / re;
        assert!((cd_h / 1.19 - 1.0).abs() < 0.02, "Henderson C_D {cd_h}");
        assert!((cd_l / 1.05 - 1.0).abs() < 0.02, "Loth C_D {cd_l}");
    }

    #[test]
    fn henderson_is_continuous_at_mach_1_and_1_75() {
        for re in [0.1, 1.0, 10.0, 100.0, 550.0, 1e4] {
            for tr in [0.1, 1.0, 3.0] {
                for m0 in [1.0, 1.75] {
                    let a = henderson_f(re, m0 - 1e-9, 1.4, tr);
                    let b = henderson_f(re, m0 + 1e-9, 1.4, tr);
                    assert!(
                        (a - b).abs() < 1e-6 * a.abs(),
                        "Re {re}, T_r {tr}, M {m0}: {a} vs {b}"
                    );
                }
            }
        }
    }

    #[test]
    fn henderson_and_loth_reduce_to_stokes_at_low_re_and_mach() {
        // continuum: Kn = sqrt(pi gamma / 2) M / Re small too
        for re in [1e-4, 1e-3] {
            let m = 1e-5 * re;
            let h = henderson_f(re, m, 1.4, 1.0);
            let l = loth_f(re, m, 1.4, 1.0);
            // corrections are O(Re): Henderson's 4.5 Re / 24, Loth's 0.15 Re^0.687
            assert!((h - 1.0).abs() < 0.2 * re.sqrt(), "Henderson {h}");
            assert!((l - 1.0).abs() < 0.2 * re.powf(0.687), "Loth {l}");
        }
    }

    #[test]
    fn erf_matches_known_values() {
        for (x, v) in [
            (0.0, 0.0),
            (0.5, 0.520_499_877_813_046_5),
            (1.0, 0.842_700_792_949_714_9),
            (2.0, 0.995_322_265_018_952_7),
            (3.0, 0.999_977_909_503_001_4),
            (-1.0, -0.842_700_792_949_714_9),
        ] {
            assert!((erf(x) - v).abs() < 1e-14, "erf({x}) = {}", erf(x));
        }
    }
}
