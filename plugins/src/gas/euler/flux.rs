//! Numerical fluxes of the Euler equations of a perfect gas across a face, in the face's
//! frame (normal velocity `un`, one tangential velocity `ut`), and the exact Riemann
//! solution that tests them (Toro, *Riemann Solvers and Numerical Methods for Fluid
//! Dynamics*, 3rd ed., chapters 4 and 10).
//!
//! Conserved variables U = (rho, rho un, rho ut, E), E = p / (gamma - 1) + rho (un^2 +
//! ut^2) / 2; flux F = (rho un, rho un^2 + p, rho un ut, un (E + p)). SI units.

/// Primitive state: density (kg/m^3), normal and tangential velocity (m/s), pressure (Pa).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prim {
    /// Density (kg/m^3).
    pub rho: f64,
    /// Velocity along the face normal (m/s).
    pub un: f64,
    /// Velocity along the face (m/s).
    pub ut: f64,
    /// Pressure (Pa).
    pub p: f64,
}

impl Prim {
    /// Sound speed c = sqrt(gamma p / rho) (m/s).
    #[inline]
    pub fn sound(&self, gamma: f64) -> f64 {
        (gamma * self.p / self.rho).sqrt()
    }

    /// Total energy per volume E (J/m^3).
    #[inline]
    pub fn energy(&self, gamma: f64) -> f64 {
        self.p / (gamma - 1.0) + 0.5 * self.rho * (self.un * self.un + self.ut * self.ut)
    }

    /// Conserved variables (rho, rho un, rho ut, E).
    #[inline]
    pub fn conserved(&self, gamma: f64) -> [f64; 4] {
        [
            self.rho,
            self.rho * self.un,
            self.rho * self.ut,
            self.energy(gamma),
        ]
    }

    /// The physical flux F(U) through the face.
    #[inline]
    pub fn flux(&self, gamma: f64) -> [f64; 4] {
        let e = self.energy(gamma);
        [
            self.rho * self.un,
            self.rho * self.un * self.un + self.p,
            self.rho * self.un * self.ut,
            self.un * (e + self.p),
        ]
    }

    /// The primitive state of conserved `u`.
    #[inline]
    pub fn from_conserved(u: &[f64; 4], gamma: f64) -> Prim {
        let rho = u[0];
        let (un, ut) = (u[1] / rho, u[2] / rho);
        Prim {
            rho,
            un,
            ut,
            p: (gamma - 1.0) * (u[3] - 0.5 * rho * (un * un + ut * ut)),
        }
    }
}

/// Which approximate Riemann solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scheme {
    /// Harten-Lax-van Leer: two waves, diffusive at contacts.
    Hll,
    /// HLLC: the contact restored (Toro, Spruce and Speares).
    Hllc,
}

/// Wave speed estimates of Davis / Einfeldt: S_L = min(un_L - c_L, un_R - c_R),
/// S_R = max(un_L + c_L, un_R + c_R).
#[inline]
fn speeds(l: &Prim, r: &Prim, gamma: f64) -> (f64, f64) {
    let (cl, cr) = (l.sound(gamma), r.sound(gamma));
    ((l.un - cl).min(r.un - cr), (l.un + cl).max(r.un + cr))
}

/// The numerical flux between left state `l` and right state `r` (normal from l to r).
#[inline]
pub fn flux(l: &Prim, r: &Prim, gamma: f64, scheme: Scheme) -> [f64; 4] {
    let (sl, sr) = speeds(l, r, gamma);
    if sl >= 0.0 {
        return l.flux(gamma);
    }
    if sr <= 0.0 {
        return r.flux(gamma);
    }
    let (ul, ur) = (l.conserved(gamma), r.conserved(gamma));
    let (fl, fr) = (l.flux(gamma), r.flux(gamma));
    match scheme {
        Scheme::Hll => {
            let inv = 1.0 / (sr - sl);
            std::array::from_fn(|k| (sr * fl[k] - sl * fr[k] + sl * sr * (ur[k] - ul[k])) * inv)
        }
        Scheme::Hllc => {
            // contact speed S* (Toro eq. 10.37)
            let s = (r.p - l.p + l.rho * l.un * (sl - l.un) - r.rho * r.un * (sr - r.un))
                / (l.rho * (sl - l.un) - r.rho * (sr - r.un));
            let star = |q: &Prim, sk: f64, u: &[f64; 4]| -> [f64; 4] {
                let f = q.rho * (sk - q.un) / (sk - s);
                [
                    f,
                    f * s,
                    f * q.ut,
                    f * (u[3] / q.rho + (s - q.un) * (s + q.p / (q.rho * (sk - q.un)))),
                ]
            };
            if s >= 0.0 {
                let us = star(l, sl, &ul);
                std::array::from_fn(|k| fl[k] + sl * (us[k] - ul[k]))
            } else {
                let us = star(r, sr, &ur);
                std::array::from_fn(|k| fr[k] + sr * (us[k] - ur[k]))
            }
        }
    }
}

/// The exact solution of the 1-D Riemann problem (l | r) at x / t = `s` (Toro ch. 4):
/// the pressure in the star region by Newton iteration, then the wave pattern sampled.
pub fn exact(l: &Prim, r: &Prim, gamma: f64, s: f64) -> Prim {
    let g = gamma;
    let (cl, cr) = (l.sound(g), r.sound(g));
    // f_K(p) and its derivative (Toro 4.6, 4.7)
    let fk = |p: f64, q: &Prim, c: f64| -> (f64, f64) {
        if p > q.p {
            let a = 2.0 / ((g + 1.0) * q.rho);
            let b = (g - 1.0) / (g + 1.0) * q.p;
            let root = (a / (p + b)).sqrt();
            ((p - q.p) * root, root * (1.0 - 0.5 * (p - q.p) / (b + p)))
        } else {
            let e = (g - 1.0) / (2.0 * g);
            (
                2.0 * c / (g - 1.0) * ((p / q.p).powf(e) - 1.0),
                (p / q.p).powf(-(g + 1.0) / (2.0 * g)) / (q.rho * c),
            )
        }
    };
    let du = r.un - l.un;
    let mut p = (0.5 * (l.p + r.p)).max(1e-12);
    for _ in 0..100 {
        let (f1, d1) = fk(p, l, cl);
        let (f2, d2) = fk(p, r, cr);
        let next = (p - (f1 + f2 + du) / (d1 + d2)).max(1e-12 * p);
        let done = (next - p).abs() < 1e-14 * (next + p);
        p = next;
        if done {
            break;
        }
    }
    let u = 0.5 * (l.un + r.un) + 0.5 * (fk(p, r, cr).0 - fk(p, l, cl).0);
    let side = |q: &Prim, c: f64, sign: f64| -> Prim {
        // sign = -1 for the left wave, +1 for the right
        let sq = sign * s;
        if p > q.p {
            // shock
            let ratio = p / q.p;
            let speed =
                q.un + sign * c * ((g + 1.0) / (2.0 * g) * ratio + (g - 1.0) / (2.0 * g)).sqrt();
            if sq >= sign * speed {
                return *q;
            }
            let rho =
                q.rho * (ratio + (g - 1.0) / (g + 1.0)) / ((g - 1.0) / (g + 1.0) * ratio + 1.0);
            Prim {
                rho,
                un: u,
                ut: q.ut,
                p,
            }
        } else {
            // rarefaction
            let c_star = c * (p / q.p).powf((g - 1.0) / (2.0 * g));
            let head = q.un + sign * c;
            let tail = u + sign * c_star;
            if sq >= sign * head {
                return *q;
            }
            if sq <= sign * tail {
                return Prim {
                    rho: q.rho * (p / q.p).powf(1.0 / g),
                    un: u,
                    ut: q.ut,
                    p,
                };
            }
            // inside the fan
            let un = 2.0 / (g + 1.0) * (-sign * c + (g - 1.0) / 2.0 * q.un + s);
            let cf = 2.0 / (g + 1.0) * (c - sign * (g - 1.0) / 2.0 * (q.un - s));
            let rho = q.rho * (cf / c).powf(2.0 / (g - 1.0));
            Prim {
                rho,
                un,
                ut: q.ut,
                p: q.p * (cf / c).powf(2.0 * g / (g - 1.0)),
            }
        }
    };
    if s <= u {
        side(l, cl, -1.0)
    } else {
        side(r, cr, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 1.4;

    fn sod() -> (Prim, Prim) {
        (
            Prim {
                rho: 1.0,
                un: 0.0,
                ut: 0.0,
                p: 1.0,
            },
            Prim {
                rho: 0.125,
                un: 0.0,
                ut: 0.0,
                p: 0.1,
            },
        )
    }

    #[test]
    fn the_exact_sod_solution_has_toros_star_state() {
        // Toro table 4.2, test 1: p* = 0.30313, u* = 0.92745, rho*L = 0.42632, rho*R = 0.26557
        let (l, r) = sod();
        let at = |s| exact(&l, &r, G, s);
        let left_star = at(0.5);
        let right_star = at(1.2);
        assert!((left_star.p - 0.30313).abs() < 1e-5, "{left_star:?}");
        assert!((left_star.un - 0.92745).abs() < 1e-5);
        assert!((left_star.rho - 0.42632).abs() < 1e-5);
        assert!((right_star.rho - 0.26557).abs() < 1e-5, "{right_star:?}");
        // far states untouched
        assert_eq!(at(-2.0), l);
        assert_eq!(at(2.0), r);
    }

    #[test]
    fn fluxes_are_consistent_and_hllc_keeps_a_contact() {
        let q = Prim {
            rho: 1.3,
            un: 120.0,
            ut: -40.0,
            p: 9e4,
        };
        for sch in [Scheme::Hll, Scheme::Hllc] {
            let f = flux(&q, &q, G, sch);
            let e = q.flux(G);
            for k in 0..4 {
                assert!(
                    (f[k] - e[k]).abs() <= 1e-12 * e[k].abs().max(1.0),
                    "{sch:?} {k}"
                );
            }
        }
        // a stationary contact: HLLC's mass flux is exactly 0, HLL's is not
        let l = Prim {
            rho: 1.0,
            un: 0.0,
            ut: 0.0,
            p: 1e5,
        };
        let r = Prim {
            rho: 0.2,
            un: 0.0,
            ut: 0.0,
            p: 1e5,
        };
        assert!(flux(&l, &r, G, Scheme::Hllc)[0].abs() < 1e-12);
        assert!(flux(&l, &r, G, Scheme::Hll)[0].abs() > 1.0);
    }

    /// A 1-D finite-volume solver on [0, 1] with transmissive ends: first order, or
    /// MUSCL (minmod on primitives) with Heun's two-stage step; CFL 0.5.
    fn solve(n: usize, t_end: f64, scheme: Scheme, second: bool) -> Vec<Prim> {
        let (l, r) = sod();
        let h = 1.0 / n as f64;
        let mut u: Vec<[f64; 4]> = (0..n)
            .map(|i| if (i as f64 + 0.5) * h < 0.5 { l } else { r }.conserved(G))
            .collect();
        let minmod = |a: f64, b: f64| {
            if a * b <= 0.0 {
                0.0
            } else if a.abs() < b.abs() {
                a
            } else {
                b
            }
        };
        let rhs = |u: &[[f64; 4]]| -> Vec<[f64; 4]> {
            let w: Vec<Prim> = u.iter().map(|c| Prim::from_conserved(c, G)).collect();
            let at = |i: isize| w[i.clamp(0, n as isize - 1) as usize];
            let slope = |i: isize| -> [f64; 4] {
                if !second {
                    return [0.0; 4];
                }
                let (a, b, c) = (at(i - 1), at(i), at(i + 1));
                [
                    minmod(b.rho - a.rho, c.rho - b.rho),
                    minmod(b.un - a.un, c.un - b.un),
                    0.0,
                    minmod(b.p - a.p, c.p - b.p),
                ]
            };
            let face = |i: isize| -> [f64; 4] {
                // between cells i and i + 1
                let (a, sa) = (at(i), slope(i));
                let (b, sb) = (at(i + 1), slope(i + 1));
                let wl = Prim {
                    rho: a.rho + 0.5 * sa[0],
                    un: a.un + 0.5 * sa[1],
                    ut: 0.0,
                    p: a.p + 0.5 * sa[3],
                };
                let wr = Prim {
                    rho: b.rho - 0.5 * sb[0],
                    un: b.un - 0.5 * sb[1],
                    ut: 0.0,
                    p: b.p - 0.5 * sb[3],
                };
                flux(&wl, &wr, G, scheme)
            };
            let f: Vec<[f64; 4]> = (-1..n as isize).map(face).collect();
            (0..n)
                .map(|i| std::array::from_fn(|k| -(f[i + 1][k] - f[i][k]) / h))
                .collect()
        };
        let mut t = 0.0;
        while t < t_end {
            let smax = u
                .iter()
                .map(|c| {
                    let w = Prim::from_conserved(c, G);
                    w.un.abs() + w.sound(G)
                })
                .fold(0.0, f64::max);
            let dt = (0.5 * h / smax).min(t_end - t);
            let k1 = rhs(&u);
            let u1: Vec<[f64; 4]> = u
                .iter()
                .zip(&k1)
                .map(|(a, d)| std::array::from_fn(|k| a[k] + dt * d[k]))
                .collect();
            if second {
                let k2 = rhs(&u1);
                u = u
                    .iter()
                    .zip(&u1)
                    .zip(&k2)
                    .map(|((a, b), d)| std::array::from_fn(|k| 0.5 * (a[k] + b[k] + dt * d[k])))
                    .collect();
            } else {
                u = u1;
            }
            t += dt;
        }
        u.iter().map(|c| Prim::from_conserved(c, G)).collect()
    }

    fn l1_density_error(n: usize, scheme: Scheme, second: bool) -> f64 {
        let (l, r) = sod();
        let w = solve(n, 0.2, scheme, second);
        let h = 1.0 / n as f64;
        w.iter()
            .enumerate()
            .map(|(i, q)| {
                let x = (i as f64 + 0.5) * h;
                (q.rho - exact(&l, &r, G, (x - 0.5) / 0.2).rho).abs() * h
            })
            .sum()
    }

    #[test]
    fn sod_shock_tube_converges_to_the_exact_solution() {
        // L1 errors of the density at t = 0.2 against the exact solution: they fall with
        // the mesh (about h^(4/5) past discontinuities), HLLC below HLL, MUSCL below first
        // order
        let e = |n, s, m| l1_density_error(n, s, m);
        let (h1, h2) = (e(100, Scheme::Hll, false), e(400, Scheme::Hll, false));
        let (c1, c2) = (e(100, Scheme::Hllc, true), e(400, Scheme::Hllc, true));
        let hll2 = e(400, Scheme::Hll, true);
        println!(
            "L1(rho): HLL 1st {h1:.4e} -> {h2:.4e}; HLLC MUSCL {c1:.4e} -> {c2:.4e}; HLL MUSCL {hll2:.4e}"
        );
        assert!(h2 < 0.5 * h1 && c2 < 0.5 * c1);
        assert!(c2 < hll2 && hll2 < h2);
        assert!(c2 < 3e-3, "{c2}");
    }
}
