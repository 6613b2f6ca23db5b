//! Contact times of two spheres on polynomial paths.
//!
//! The separation of the pair is `d(s) = a0 + a1 s + a2 s^2` (relative coordinates:
//! `a0` is the minimum-image separation at s = 0, never a difference of large absolute
//! positions), and the pair touches when `f(s) = |d(s)|^2 - D^2 = 0` with `D` the contact
//! distance. The first contact is the first s in [0, s_max] where f crosses zero from
//! above (the pair approaching).
//!
//! - Linear relative motion (`a2 = 0`): f = A s^2 + 2 B s + C with A = |a1|^2, B = a0.a1,
//!   C = |a0|^2 - D^2. A contact needs B < 0 (approaching) and B^2 - A C > 0 (a tangent
//!   path, B^2 = A C, is no collision); the root is the stable form s = C / (-B + sqrt(B^2 - A C)),
//!   free of the cancellation of (-B - sqrt(...)) / A, and B^2 - A C is computed as
//!   D^2 |a1|^2 - |a0 x a1|^2, free of the cancellation of B^2 - A C.
//! - Curved relative motion: f is a quartic. The roots of f' (a cubic), found by bracketing
//!   between the roots of f'' (a quadratic), split the window into intervals where f is
//!   monotone; the first interval where f falls through zero holds the contact, found by a
//!   safeguarded secant (Illinois) iteration. Every root is bracketed, so nothing is missed
//!   whatever the size of the coefficients.
//! - An overlapping pair (C < 0) that approaches (f'(0) < 0) collides at s = 0; one that
//!   recedes does not (and may collide later if curved paths bring it back).
//! - "Approaching" means a normal approach speed above `v_eps` (m/s): a pair whose normal
//!   relative speed is below what a collision can change in floating point (a perfectly
//!   inelastic pair left touching, a tangential slide) is not approaching. Without this
//!   floor such a pair would collide again and again at the same instant.

use crate::Vec3;

/// The first contact time in [0, s_max], if any; `v_eps` (m/s) is the smallest normal
/// approach speed that counts.
///
/// ```
/// use dusty_core::Vec3;
/// use dusty_core::event_loop::contact_time;
/// // Head-on at closing speed 2 from 10 apart, contact distance 1: s = (10 - 1) / 2.
/// let s = contact_time(Vec3::new(10.0, 0.0, 0.0), Vec3::new(-2.0, 0.0, 0.0), Vec3::zeros(), 1.0, 100.0, 0.0);
/// assert_eq!(s, Some(4.5));
/// ```
#[inline]
pub fn contact_time(a0: Vec3, a1: Vec3, a2: Vec3, d: f64, s_max: f64, v_eps: f64) -> Option<f64> {
    if a2 == Vec3::zeros() {
        linear_eps(a0, a1, d, s_max, v_eps)
    } else {
        curved_eps(a0, a1, a2, d, s_max, v_eps)
    }
}

/// Linear relative motion: the stable quadratic root (no approach-speed floor).
#[inline]
pub fn linear(a0: Vec3, a1: Vec3, d: f64, s_max: f64) -> Option<f64> {
    linear_eps(a0, a1, d, s_max, 0.0)
}

/// Whether a0.a1 = `b` means approaching faster than `v_eps`: b < -v_eps |a0|.
#[inline]
fn approaching(b: f64, a0: &Vec3, v_eps: f64) -> bool {
    b < 0.0 && b * b > v_eps * v_eps * a0.norm_squared()
}

/// Linear relative motion with an approach-speed floor `v_eps` (m/s).
#[inline]
pub fn linear_eps(a0: Vec3, a1: Vec3, d: f64, s_max: f64, v_eps: f64) -> Option<f64> {
    let b = a0.dot(&a1);
    if !approaching(b, &a0, v_eps) {
        return None; // receding, sliding or too slow to resolve: no contact ahead
    }
    let c = a0.norm_squared() - d * d;
    if c <= 0.0 {
        return Some(0.0); // overlapping and approaching
    }
    // B^2 - A C = D^2 |a1|^2 - |a0 x a1|^2 (Lagrange's identity), without the
    // cancellation of B^2 - A C for a near head-on pair far apart
    let a = a1.norm_squared();
    let disc = d * d * a - a0.cross(&a1).norm_squared();
    if disc <= 0.0 {
        return None; // misses, or grazes
    }
    let s = c / (-b + disc.sqrt());
    (s <= s_max).then_some(s)
}

/// The quartic f(s) = c4 s^4 + c3 s^3 + c2 s^2 + c1 s + c0.
#[derive(Clone, Copy, Debug)]
struct Quartic {
    c: [f64; 5],
}

impl Quartic {
    #[inline]
    fn f(&self, s: f64) -> f64 {
        let c = &self.c;
        (((c[4] * s + c[3]) * s + c[2]) * s + c[1]) * s + c[0]
    }
    #[inline]
    fn df(&self, s: f64) -> f64 {
        let c = &self.c;
        ((4.0 * c[4] * s + 3.0 * c[3]) * s + 2.0 * c[2]) * s + c[1]
    }
}

/// Curved relative motion: bracketed roots of the quartic (no approach-speed floor).
pub fn curved(a0: Vec3, a1: Vec3, a2: Vec3, d: f64, s_max: f64) -> Option<f64> {
    curved_eps(a0, a1, a2, d, s_max, 0.0)
}

/// Curved relative motion with an approach-speed floor `v_eps` (m/s) for a pair that
/// starts touching or overlapping.
pub fn curved_eps(a0: Vec3, a1: Vec3, a2: Vec3, d: f64, s_max: f64, v_eps: f64) -> Option<f64> {
    let q = Quartic {
        c: [
            a0.norm_squared() - d * d,
            2.0 * a0.dot(&a1),
            a1.norm_squared() + 2.0 * a0.dot(&a2),
            2.0 * a1.dot(&a2),
            a2.norm_squared(),
        ],
    };
    let f0 = q.c[0];
    if f0 <= 0.0 && approaching(0.5 * q.c[1], &a0, v_eps) {
        return Some(0.0);
    }
    // Roots of f'' (a quadratic) split [0, s_max] where f' is monotone.
    let mut knots = [0.0; 4];
    let mut nk = 0;
    for r in quadratic_roots(6.0 * q.c[4], 1.5 * q.c[3], q.c[2]) {
        if r > 0.0 && r < s_max {
            knots[nk] = r;
            nk += 1;
        }
    }
    knots[..nk].sort_by(f64::total_cmp);
    // Roots of f' in each piece split [0, s_max] where f is monotone.
    let mut crit = [0.0; 5];
    let mut nc = 0;
    let mut lo = 0.0;
    for hi in knots[..nk].iter().copied().chain(std::iter::once(s_max)) {
        let (glo, ghi) = (q.df(lo), q.df(hi));
        if glo == 0.0 && lo > 0.0 {
            crit[nc] = lo;
            nc += 1;
        } else if glo.signum() != ghi.signum() && ghi != 0.0 {
            crit[nc] = bracket(|s| q.df(s), lo, hi, glo, ghi);
            nc += 1;
        }
        lo = hi;
    }
    // Walk the monotone pieces of f in time order.
    let mut lo = 0.0;
    let mut flo = f0;
    for (k, hi) in crit[..nc]
        .iter()
        .copied()
        .chain(std::iter::once(s_max))
        .enumerate()
    {
        let fhi = q.f(hi);
        let last = k == nc;
        // Falls through zero inside the piece (a zero exactly at a critical point is a
        // tangent touch, not a collision; at the window's end it counts).
        if flo > 0.0 && (fhi < 0.0 || (last && fhi == 0.0)) {
            return Some(bracket(|s| q.f(s), lo, hi, flo, fhi));
        }
        lo = hi;
        flo = fhi;
    }
    None
}

/// Real roots of a x^2 + 2 b x + c = 0 (stable form); degenerate cases handled.
fn quadratic_roots(a: f64, b: f64, c: f64) -> impl Iterator<Item = f64> {
    let mut out = [f64::NAN; 2];
    if a == 0.0 {
        if b != 0.0 {
            out[0] = -c / (2.0 * b);
        }
    } else {
        let disc = b * b - a * c;
        if disc >= 0.0 {
            let q = -(b + b.signum() * disc.sqrt());
            if q != 0.0 {
                out[0] = q / a;
                out[1] = c / q;
            } else {
                out[0] = 0.0;
            }
        }
    }
    out.into_iter().filter(|x| x.is_finite())
}

/// The root of a monotone `g` in [lo, hi] with g(lo), g(hi) of opposite signs: Illinois
/// (modified regula falsi) with a bisection fallback, to the last bits of `s`.
fn bracket(g: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64, mut glo: f64, mut ghi: f64) -> f64 {
    let mut side = 0i8;
    for it in 0..200 {
        if ghi == 0.0 {
            return hi;
        }
        let mut x = if it % 8 == 7 {
            0.5 * (lo + hi)
        } else {
            (lo * ghi - hi * glo) / (ghi - glo)
        };
        if x.is_nan() || x <= lo || x >= hi {
            x = 0.5 * (lo + hi);
        }
        if x <= lo || x >= hi {
            break; // no double between: converged
        }
        let gx = g(x);
        if gx == 0.0 {
            return x;
        }
        if gx.signum() == glo.signum() {
            lo = x;
            glo = gx;
            if side == -1 {
                ghi *= 0.5;
            }
            side = -1;
        } else {
            hi = x;
            ghi = gx;
            if side == 1 {
                glo *= 0.5;
            }
            side = 1;
        }
    }
    // The first crossing: the upper end of the final bracket has the sign past the root.
    hi
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> Vec3 {
        Vec3::new(x, y, z)
    }

    #[test]
    fn head_on_and_offset_linear_contacts() {
        assert_eq!(
            linear(v(10.0, 0.0, 0.0), v(-2.0, 0.0, 0.0), 1.0, 10.0),
            Some(4.5)
        );
        // impact parameter b = 0.6, D = 1: contact when x = sqrt(1 - 0.36) = 0.8
        let s = linear(v(5.0, 0.6, 0.0), v(-1.0, 0.0, 0.0), 1.0, 10.0).unwrap();
        assert!((s - 4.2).abs() < 1e-15, "{s}");
        // outside the window
        assert_eq!(linear(v(10.0, 0.0, 0.0), v(-2.0, 0.0, 0.0), 1.0, 4.0), None);
    }

    #[test]
    fn grazing_is_no_collision_and_a_near_graze_is_one() {
        // impact parameter exactly D: tangent path
        assert_eq!(linear(v(5.0, 1.0, 0.0), v(-1.0, 0.0, 0.0), 1.0, 10.0), None);
        let s = linear(v(5.0, 1.0 - 1e-9, 0.0), v(-1.0, 0.0, 0.0), 1.0, 10.0);
        assert!(s.is_some());
    }

    #[test]
    fn overlap_collides_at_once_only_if_approaching() {
        assert_eq!(
            linear(v(0.5, 0.0, 0.0), v(-1.0, 0.0, 0.0), 1.0, 1.0),
            Some(0.0)
        );
        assert_eq!(linear(v(0.5, 0.0, 0.0), v(1.0, 0.0, 0.0), 1.0, 1.0), None);
        assert_eq!(
            curved(
                v(0.5, 0.0, 0.0),
                v(-1.0, 0.0, 0.0),
                v(0.0, 0.1, 0.0),
                1.0,
                1.0
            ),
            Some(0.0)
        );
        assert_eq!(
            curved(
                v(0.5, 0.0, 0.0),
                v(1.0, 0.0, 0.0),
                v(0.0, 0.1, 0.0),
                1.0,
                1.0
            ),
            None
        );
    }

    #[test]
    fn micron_contacts_between_millimetre_positions_are_exact() {
        // Two 10 um particles 1 mm apart, closing at 100 m/s: s = (1e-3 - 1e-5) / 100.
        let s = linear(v(1e-3, 0.0, 0.0), v(-100.0, 0.0, 0.0), 1e-5, 1.0).unwrap();
        assert!((s - 9.9e-6).abs() / 9.9e-6 < 1e-15, "{s}");
    }

    #[test]
    fn curved_path_matches_the_linear_one_in_the_limit_and_is_exact_when_solvable() {
        let a0 = v(3.0, 0.4, 0.2);
        let a1 = v(-1.0, 0.05, 0.0);
        let lin = linear(a0, a1, 1.0, 10.0).unwrap();
        let cur = curved(a0, a1, v(0.0, 0.0, 1e-14), 1.0, 10.0).unwrap();
        assert!((lin - cur).abs() < 1e-12, "{lin} vs {cur}");
        // Uniform acceleration along the line of centres from rest: x(s) = 5 - s^2, contact at
        // x = 1: s = 2.
        let s = curved(
            v(5.0, 0.0, 0.0),
            Vec3::zeros(),
            v(-1.0, 0.0, 0.0),
            1.0,
            10.0,
        )
        .unwrap();
        assert!((s - 2.0).abs() < 1e-14, "{s}");
    }

    #[test]
    fn a_curved_path_that_enters_and_leaves_within_the_window_is_found() {
        // Passing at x from +3 with y(s) = 0.5 s^2 - 2 s + 2.5 (closest y = 0.5 at s = 2);
        // both crossings of |d| = 1 lie inside (0, 4): linear sampling at the ends would miss it.
        let a0 = v(3.0, 2.5, 0.0);
        let a1 = v(-1.5, -2.0, 0.0);
        let a2 = v(0.0, 0.5, 0.0);
        let s = curved(a0, a1, a2, 1.0, 4.0).unwrap();
        let d = a0 + a1 * s + a2 * s * s;
        assert!((d.norm() - 1.0).abs() < 1e-13);
        assert!(d.dot(&(a1 + 2.0 * a2 * s)) < 0.0, "approaching at contact");
        assert!(curved(a0, a1, a2, 1.0, 4.0).unwrap() < 4.0);
        assert!(curved(a0 + v(0.0, 5.0, 0.0), a1, a2, 1.0, 4.0).is_none());
    }

    #[test]
    fn a_receding_overlap_is_no_collision_even_if_it_stays_overlapped() {
        // Starts overlapping and receding along x, turns back while still overlapping and
        // passes through: x(s) = 0.5 + s - s^2 never reaches |x| = 1 from outside.
        assert_eq!(
            curved(
                v(0.5, 0.0, 0.0),
                v(1.0, 0.0, 0.0),
                v(-1.0, 0.0, 0.0),
                1.0,
                3.0
            ),
            None
        );
        // Receding, leaving the overlap, then coming back from outside: x(s) = 0.5 + 2 s - s^2
        // is 1 at s = 1 - sqrt(0.5) (leaving) and again at s = 1 + sqrt(0.5) (entering).
        let s = curved(
            v(0.5, 0.0, 0.0),
            v(2.0, 0.0, 0.0),
            v(-1.0, 0.0, 0.0),
            1.0,
            3.0,
        )
        .unwrap();
        assert!((s - (1.0 + 0.5f64.sqrt())).abs() < 1e-14, "{s}");
    }
}
