//! A steady axisymmetric (x, r) Euler solver on a rectangular grid of cells, with a
//! ghost-cell immersed boundary for a body of revolution about the x axis.
//!
//! Finite volumes with r-weighted cells: volume V = r_j dx dr, faces A_x = r_j dr and
//! A_r = r_(j+1/2) dx, so that d(U V)/dt = -sum(F.n A) + S V with the axisymmetric source
//! S = (0, 0, p / r_j, 0): a uniform pressure is exactly at rest. Fluxes HLLC (or HLL),
//! MUSCL reconstruction of primitives with the minmod limiter, local time steps
//! dt = CFL h / (|u| + c) per cell (steady state only), forward Euler.
//!
//! Boundaries: the free stream at x_min, zero gradient at x_max and r_max (supersonic
//! outflow), mirror at the axis (v -> -v). Cells whose centre lies in the body are solid;
//! those next to fluid are ghost cells: each takes the state at its image point across
//! the surface (bilinear in the fluid cells around it), with the normal velocity reversed
//! (a slip wall).

use super::flux::{Prim, Scheme, flux};
use rayon::prelude::*;

/// The problem: the grid, the gas, the free stream and the body.
#[derive(Clone, Debug)]
pub struct Setup {
    /// Cells along x and r.
    pub n: [usize; 2],
    /// x range (m).
    pub x: [f64; 2],
    /// r_max (m).
    pub r_max: f64,
    /// Ratio of specific heats.
    pub gamma: f64,
    /// Free stream: density (kg/m^3), axial velocity (m/s), pressure (Pa).
    pub free: (f64, f64, f64),
    /// Signed distance to the body surface at (x, r) (m; negative inside) and the outward
    /// unit normal (n_x, n_r) there.
    pub body: fn(&Setup, f64, f64) -> (f64, [f64; 2]),
    /// Sphere radius for `body = sphere` (m), centred at x = 0 on the axis.
    pub radius: f64,
    /// Courant number.
    pub cfl: f64,
    /// Flux.
    pub scheme: Scheme,
    /// Second order (MUSCL) or first.
    pub second_order: bool,
    /// Planar (x, y) instead of axisymmetric: no r weights and no source (a check, and
    /// bodies that are cylinders across the flow).
    pub planar: bool,
}

/// The signed distance and normal of a sphere of `radius` about the origin.
pub fn sphere(s: &Setup, x: f64, r: f64) -> (f64, [f64; 2]) {
    let d = x.hypot(r);
    let n = if d > 0.0 { [x / d, r / d] } else { [-1.0, 0.0] };
    (d - s.radius, n)
}

/// The converged field and how it got there.
#[derive(Clone, Debug)]
pub struct Solution {
    /// Primitive state per cell, x fastest (`un` is u axial, `ut` v radial).
    pub w: Vec<Prim>,
    /// Cell kind: true where solid (inside the body).
    pub solid: Vec<bool>,
    /// Iterations run.
    pub iterations: usize,
    /// L2 norm of the density residual per iteration, relative to the first.
    pub residuals: Vec<f64>,
}

impl Setup {
    fn h(&self) -> (f64, f64) {
        (
            (self.x[1] - self.x[0]) / self.n[0] as f64,
            self.r_max / self.n[1] as f64,
        )
    }

    /// The centre of cell (i, j).
    pub fn center(&self, i: usize, j: usize) -> (f64, f64) {
        let (hx, hr) = self.h();
        (self.x[0] + (i as f64 + 0.5) * hx, (j as f64 + 0.5) * hr)
    }

    fn free_prim(&self) -> Prim {
        Prim {
            rho: self.free.0,
            un: self.free.1,
            ut: 0.0,
            p: self.free.2,
        }
    }

    /// Iterates to a steady state: until the density residual has fallen by `drop` or
    /// `max_iter` iterations; `report` gets (iteration, residual) every 100.
    pub fn solve(
        &self,
        max_iter: usize,
        drop: f64,
        report: &mut dyn FnMut(usize, f64),
    ) -> Solution {
        let [nx, nr] = self.n;
        let g = self.gamma;
        let idx = |i: usize, j: usize| i + nx * j;
        let solid: Vec<bool> = (0..nx * nr)
            .map(|c| {
                let (x, r) = self.center(c % nx, c / nx);
                (self.body)(self, x, r).0 < 0.0
            })
            .collect();
        let free = self.free_prim();
        let mut w = vec![free; nx * nr];
        // ghost cells and their image points: (cell, image x, image r, normal)
        let ghosts: Vec<(usize, f64, f64, [f64; 2])> = (0..nx * nr)
            .filter(|&c| solid[c])
            .filter(|&c| {
                let (i, j) = (c % nx, c / nx);
                let near = |di: isize, dj: isize| {
                    let (a, b) = (i as isize + di, j as isize + dj);
                    a >= 0
                        && b >= 0
                        && (a as usize) < nx
                        && (b as usize) < nr
                        && !solid[idx(a as usize, b as usize)]
                };
                near(-2, 0)
                    || near(-1, 0)
                    || near(1, 0)
                    || near(2, 0)
                    || near(0, -1)
                    || near(0, 1)
                    || near(0, -2)
                    || near(0, 2)
            })
            .map(|c| {
                let (x, r) = self.center(c % nx, c / nx);
                let (d, n) = (self.body)(self, x, r);
                (c, x - 2.0 * d * n[0], (r - 2.0 * d * n[1]).abs(), n)
            })
            .collect();
        let mut residuals = Vec::new();
        let mut first = None;
        let mut it = 0;
        let mut next = w.clone();
        while it < max_iter {
            let res = if self.second_order {
                // Heun's two stages: w1 = w + dt R(w), w <- (w + w1 + dt R(w1)) / 2
                let res = self.stage(&mut w, &mut next, &ghosts, &solid);
                let mut w2 = w.clone();
                self.stage(&mut next, &mut w2, &ghosts, &solid);
                for (a, b) in w.iter_mut().zip(&w2) {
                    let (ua, ub) = (a.conserved(g), b.conserved(g));
                    let m: [f64; 4] = std::array::from_fn(|k| 0.5 * (ua[k] + ub[k]));
                    *a = Prim::from_conserved(&m, g);
                }
                res
            } else {
                let res = self.stage(&mut w, &mut next, &ghosts, &solid);
                std::mem::swap(&mut w, &mut next);
                res
            };
            it += 1;
            let res = res.sqrt();
            let r0 = *first.get_or_insert(res.max(f64::MIN_POSITIVE));
            residuals.push(res / r0);
            if it % 100 == 0 {
                report(it, res / r0);
            }
            if res / r0 < drop || !res.is_finite() {
                // converged, or diverged (the caller sees a residual that is not finite)
                break;
            }
        }
        Solution {
            w,
            solid,
            iterations: it,
            residuals,
        }
    }

    /// One forward-Euler stage with local time steps: ghost states from `w`, then
    /// `next` = w + dt R(w); the L2 norm of the density change rate.
    fn stage(
        &self,
        w: &mut [Prim],
        next: &mut [Prim],
        ghosts: &[(usize, f64, f64, [f64; 2])],
        solid: &[bool],
    ) -> f64 {
        let [nx, nr] = self.n;
        let g = self.gamma;
        let (hx, hr) = self.h();
        let idx = |i: usize, j: usize| i + nx * j;
        let free = self.free_prim();
        // ghost states from their image points
        for &(c, xi, ri, n) in ghosts {
            let q = self.sample_fluid(w, solid, xi, ri).unwrap_or(free);
            let vn = q.un * n[0] + q.ut * n[1];
            w[c] = Prim {
                rho: q.rho,
                un: q.un - 2.0 * vn * n[0],
                ut: q.ut - 2.0 * vn * n[1],
                p: q.p,
            };
        }
        let at = |i: isize, j: isize| -> Prim {
            // boundary ghosts: inflow, outflow, axis mirror
            if i < 0 {
                return free;
            }
            let i = (i as usize).min(nx - 1);
            if j < 0 {
                let q = w[idx(i, (-1 - j) as usize)];
                return Prim { ut: -q.ut, ..q };
            }
            w[idx(i, (j as usize).min(nr - 1))]
        };
        let minmod = |a: f64, b: f64| {
            if a * b <= 0.0 {
                0.0
            } else if a.abs() < b.abs() {
                a
            } else {
                b
            }
        };
        let recon = |a: Prim, b: Prim, c: Prim, side: f64| -> Prim {
            if !self.second_order {
                return b;
            }
            let s = |x: f64, y: f64, z: f64| 0.5 * side * minmod(y - x, z - y);
            let q = Prim {
                rho: b.rho + s(a.rho, b.rho, c.rho),
                un: b.un + s(a.un, b.un, c.un),
                ut: b.ut + s(a.ut, b.ut, c.ut),
                p: b.p + s(a.p, b.p, c.p),
            };
            if q.rho > 0.0 && q.p > 0.0 { q } else { b }
        };
        // x faces (normal +x: un = u, ut = v) and r faces (normal +r: un = v, ut = u)
        let xflux = |i: isize, j: isize| -> [f64; 4] {
            let l = recon(at(i - 1, j), at(i, j), at(i + 1, j), 1.0);
            let r = recon(at(i, j), at(i + 1, j), at(i + 2, j), -1.0);
            flux(&l, &r, g, self.scheme)
        };
        let swap = |q: Prim| Prim {
            un: q.ut,
            ut: q.un,
            ..q
        };
        let rflux = |i: isize, j: isize| -> [f64; 4] {
            let l = recon(swap(at(i, j - 1)), swap(at(i, j)), swap(at(i, j + 1)), 1.0);
            let r = recon(swap(at(i, j)), swap(at(i, j + 1)), swap(at(i, j + 2)), -1.0);
            let f = flux(&l, &r, g, self.scheme);
            [f[0], f[2], f[1], f[3]] // back to (mass, x-momentum, r-momentum, energy)
        };
        let cfl = self.cfl;
        // r faces, each computed once: rf[(j + 1) nx + i] between rows j and j + 1
        let is_solid =
            |i: usize, j: isize| j >= 0 && (j as usize) < nr && solid[idx(i, j as usize)];
        let rf: Vec<[f64; 4]> = (0..(nr + 1) * nx)
            .into_par_iter()
            .map(|f| {
                let (i, j) = (f % nx, f as isize / nx as isize - 1);
                if is_solid(i, j) && is_solid(i, j + 1) {
                    return [0.0; 4];
                }
                rflux(i as isize, j)
            })
            .collect();
        next.par_chunks_mut(nx)
            .enumerate()
            .map(|(j, row)| {
                let mut res = 0.0;
                let (rj, rm, rp) = if self.planar {
                    (1.0, 1.0, 1.0)
                } else {
                    ((j as f64 + 0.5) * hr, j as f64 * hr, (j as f64 + 1.0) * hr)
                };
                // x faces of the row, each once: xf[i] between cells i - 1 and i
                let jj = j as isize;
                let xf: Vec<[f64; 4]> = (0..=nx)
                    .map(|i| {
                        // a face between two solid cells is never used
                        if i > 0 && i < nx && solid[idx(i - 1, j)] && solid[idx(i, j)] {
                            [0.0; 4]
                        } else {
                            xflux(i as isize - 1, jj)
                        }
                    })
                    .collect();
                for (i, out) in row.iter_mut().enumerate() {
                    let c = idx(i, j);
                    if solid[c] {
                        *out = w[c];
                        continue;
                    }
                    let (fw, fe) = (xf[i], xf[i + 1]);
                    let (fs, fn_) = (rf[j * nx + i], rf[(j + 1) * nx + i]);
                    let q = w[c];
                    let dt = cfl * hx.min(hr) / (q.un.hypot(q.ut) + q.sound(g));
                    let vol = rj * hx * hr;
                    let mut u = q.conserved(g);
                    // the conserved order here is (rho, rho u, rho v, E): un = u, ut = v
                    for k in 0..4 {
                        let div = (fe[k] - fw[k]) * rj * hr + (fn_[k] * rp - fs[k] * rm) * hx;
                        let src = if k == 2 && !self.planar {
                            q.p * hx * hr
                        } else {
                            0.0
                        };
                        u[k] += dt * (src - div) / vol;
                    }
                    let mut nq = Prim::from_conserved(&u, g);
                    if !(nq.rho > 0.0 && nq.p > 0.0) {
                        // a failed update: keep the cell (positivity), it is visible in
                        // the residual
                        nq = q;
                    }
                    let d = (nq.rho - q.rho) / dt;
                    res += d * d;
                    *out = nq;
                }
                res
            })
            .sum::<f64>()
            .sqrt()
    }

    /// The state at (x, r), bilinear in the fluid cells around it (solid ones left out).
    fn sample_fluid(&self, w: &[Prim], solid: &[bool], x: f64, r: f64) -> Option<Prim> {
        let [nx, nr] = self.n;
        let (hx, hr) = self.h();
        let fx = ((x - self.x[0]) / hx - 0.5).clamp(0.0, (nx - 1) as f64);
        let fr = (r / hr - 0.5).clamp(0.0, (nr - 1) as f64);
        let (i0, j0) = ((fx as usize).min(nx - 2), (fr as usize).min(nr - 2));
        let (tx, tr) = (fx - i0 as f64, fr - j0 as f64);
        let mut acc = [0.0; 4];
        let mut wsum = 0.0;
        for (di, wx) in [(0, 1.0 - tx), (1, tx)] {
            for (dj, wr) in [(0, 1.0 - tr), (1, tr)] {
                let c = (i0 + di) + nx * (j0 + dj);
                let wt = wx * wr;
                if !solid[c] && wt > 0.0 {
                    let q = w[c];
                    acc[0] += wt * q.rho;
                    acc[1] += wt * q.un;
                    acc[2] += wt * q.ut;
                    acc[3] += wt * q.p;
                    wsum += wt;
                }
            }
        }
        (wsum > 1e-9).then(|| Prim {
            rho: acc[0] / wsum,
            un: acc[1] / wsum,
            ut: acc[2] / wsum,
            p: acc[3] / wsum,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mach `m` at 10 km (ISA: 0.41351 kg/m^3, 26499.9 Pa, 223.252 K), air, gamma = 1.4.
    fn setup(m: f64, n: [usize; 2]) -> Setup {
        let (rho, p, t): (f64, f64, f64) = (0.41351, 26_499.9, 223.252);
        let c = (1.4 * 287.053 * t).sqrt();
        Setup {
            n,
            x: [-0.05, 0.01],
            r_max: 0.06,
            gamma: 1.4,
            free: (rho, m * c, p),
            body: sphere,
            radius: 0.03,
            cfl: 0.4,
            scheme: Scheme::Hllc,
            second_order: true,
            planar: false,
        }
    }

    /// Stagnation pressure, standoff / R, pitot pressure and Billig's standoff / R at
    /// Mach `m` on 90 x 90 cells.
    fn stagnation(m: f64) -> (f64, f64, f64, f64) {
        let billig = 0.143 * (3.24 / (m * m)).exp();
        let mut s = setup(m, [90, 90]);
        s.x = [-(1.0 + 2.5 * billig) * 0.03, 0.005];
        s.r_max = 0.045;
        s.scheme = Scheme::Hll;
        let sol = s.solve(30_000, 1e-6, &mut |_, _| {});
        assert!(
            *sol.residuals.last().unwrap() < 1e-6,
            "M {m}: not converged"
        );
        let f = s.free_prim();
        let row: Vec<(f64, Prim)> = (0..s.n[0])
            .filter(|&i| !sol.solid[i])
            .map(|i| (s.center(i, 0).0, sol.w[i]))
            .collect();
        let g: f64 = 1.4;
        let pitot = f.p
            * ((g + 1.0) * (g + 1.0) * m * m / (4.0 * g * m * m - 2.0 * (g - 1.0)))
                .powf(g / (g - 1.0))
            * (1.0 - g + 2.0 * g * m * m)
            / (g + 1.0);
        let rho2 = f.rho * (g + 1.0) * m * m / ((g - 1.0) * m * m + 2.0);
        let x_shock = row
            .windows(2)
            .find(|w| w[1].1.rho > 0.5 * (f.rho + rho2))
            .map(|w| 0.5 * (w[0].0 + w[1].0))
            .unwrap();
        (
            row.last().unwrap().1.p,
            (-0.03 - x_shock) / 0.03,
            pitot,
            billig,
        )
    }

    /// Regression: at CFL 0.8 the M = 6 solution blows up; the solver must stop at once
    /// with a residual that is not finite, never run on and hand back garbage as a field.
    #[test]
    fn a_diverging_solution_stops_at_once_with_a_residual_that_is_not_finite() {
        let mut s = setup(6.0, [90, 90]);
        s.x = [-(1.0 + 2.5 * 0.1565) * 0.03, 0.005];
        s.r_max = 0.045;
        s.scheme = Scheme::Hll;
        s.cfl = 0.8;
        let sol = s.solve(30_000, 1e-6, &mut |_, _| {});
        assert!(!sol.residuals.last().unwrap().is_finite());
        assert!(sol.iterations < 30_000, "{}", sol.iterations);
        println!("diverged at iteration {}", sol.iterations);
    }

    #[test]
    fn a_uniform_stream_without_a_body_stays_uniform() {
        let mut s = setup(2.0, [20, 10]);
        s.radius = -1.0; // no body
        s.body = |_, _, _| (1.0, [1.0, 0.0]);
        let sol = s.solve(50, 0.0, &mut |_, _| {});
        let f = s.free_prim();
        for q in &sol.w {
            assert!((q.rho / f.rho - 1.0).abs() < 1e-12 && (q.p / f.p - 1.0).abs() < 1e-12);
            assert!((q.un / f.un - 1.0).abs() < 1e-12 && q.ut.abs() < 1e-9 * f.un);
        }
    }

    /// On 90 x 90 cells of 0.5 mm (r < 4.5 cm, x from 2.5 standoffs upstream of the
    /// nose to 0.5 cm), HLL with MUSCL and Heun's stages, converged to a density residual
    /// of 1e-6: the pressure at the stagnation point (the last fluid cell on the axis,
    /// 0.25 mm from the wall) within 2 % of Rayleigh's pitot formula and the standoff
    /// within 5 % of Billig's 0.143 exp(3.24 / M^2) R, at M = 3, 6 and 10 (measured:
    /// pitot -1.4, -1.5, -1.0 %; standoff +4.4, -4.1, -0.2 %; at M = 6 on 180 x 180:
    /// -0.8 % and -4.2 %), and at M = 6 the mass that enters leaves (within 0.5 %: the
    /// outflow faces' fluxes are taken at the cell centres).
    #[test]
    fn the_sphere_at_mach_3_6_10_gives_the_pitot_pressure_and_billigs_standoff() {
        for m in [3.0, 10.0] {
            let (p0, standoff, pitot, billig) = stagnation(m);
            assert!((p0 / pitot - 1.0).abs() < 0.02, "M {m}: {p0} vs {pitot}");
            assert!(
                (standoff / billig - 1.0).abs() < 0.05,
                "M {m}: {standoff} vs {billig}"
            );
        }
        let mut s = setup(6.0, [90, 90]);
        s.x = [-0.04, 0.005];
        s.r_max = 0.045;
        s.scheme = Scheme::Hll;
        let sol = s.solve(20_000, 1e-6, &mut |_, _| {});
        assert!(
            *sol.residuals.last().unwrap() < 1e-6,
            "not converged in {}",
            sol.iterations
        );
        let [nx, nr] = s.n;
        let f = s.free_prim();
        let row: Vec<(f64, Prim)> = (0..nx)
            .filter(|&i| !sol.solid[i])
            .map(|i| (s.center(i, 0).0, sol.w[i]))
            .collect();
        let (g, m): (f64, f64) = (1.4, 6.0);
        let pitot = f.p
            * ((g + 1.0) * (g + 1.0) * m * m / (4.0 * g * m * m - 2.0 * (g - 1.0)))
                .powf(g / (g - 1.0))
            * (1.0 - g + 2.0 * g * m * m)
            / (g + 1.0);
        let rho2 = f.rho * (g + 1.0) * m * m / ((g - 1.0) * m * m + 2.0);
        let x_shock = row
            .windows(2)
            .find(|w| w[1].1.rho > 0.5 * (f.rho + rho2))
            .map(|w| 0.5 * (w[0].0 + w[1].0))
            .unwrap();
        let standoff = (-0.03 - x_shock) / 0.03;
        let billig = 0.143 * (3.24 / (m * m)).exp();
        let p0 = row.last().unwrap().1.p;
        println!(
            "{} iterations; stagnation p {p0:.4e} (pitot {pitot:.4e}, {:+.2} %), standoff {standoff:.4} R (Billig {billig:.4}, {:+.1} %)",
            sol.iterations,
            100.0 * (p0 / pitot - 1.0),
            100.0 * (standoff / billig - 1.0)
        );
        assert!((p0 / pitot - 1.0).abs() < 0.02);
        assert!((standoff / billig - 1.0).abs() < 0.05);
        // the normal-shock jump on the axis: the state behind the captured shock, fitted
        // linearly over the 3rd to 6th cells behind it and taken back to the shock,
        // against Rankine-Hugoniot (within 2 % on these 0.5 mm cells; on 1, 0.5 and
        // 0.25 mm cells: density +3.4, +0.4, -0.1 %, pressure +6.2, +1.3, +0.3 %,
        // temperature +2.7, +0.9, +0.5 %)
        let k = row.iter().position(|c| c.0 > x_shock).unwrap();
        let pts = &row[k + 2..k + 6];
        let fit = |f: &dyn Fn(&Prim) -> f64| {
            let n = pts.len() as f64;
            let mx = pts.iter().map(|q| q.0).sum::<f64>() / n;
            let my = pts.iter().map(|q| f(&q.1)).sum::<f64>() / n;
            let sxy: f64 = pts.iter().map(|q| (q.0 - mx) * (f(&q.1) - my)).sum();
            let sxx: f64 = pts.iter().map(|q| (q.0 - mx).powi(2)).sum();
            my + sxy / sxx * (x_shock - mx)
        };
        let p2 = f.p * (1.0 + 2.0 * g / (g + 1.0) * (m * m - 1.0));
        let (r, pp) = (fit(&|q| q.rho), fit(&|q| q.p));
        let t = fit(&|q| q.p / q.rho) / (p2 / rho2);
        println!(
            "behind the shock: rho {:+.2} %, p {:+.2} %, T {:+.2} %",
            100.0 * (r / rho2 - 1.0),
            100.0 * (pp / p2 - 1.0),
            100.0 * (t - 1.0)
        );
        assert!(
            (r / rho2 - 1.0).abs() < 0.02 && (pp / p2 - 1.0).abs() < 0.02 && (t - 1.0).abs() < 0.02
        );
        // mass balance: the free stream in through x_min, out through x_max and r_max
        let (hx, hr) = s.h();
        let tau = std::f64::consts::TAU;
        let inflow = f.rho * f.un * 0.5 * tau * s.r_max * s.r_max;
        let out_x: f64 = (0..nr)
            .map(|j| nx - 1 + nx * j)
            .filter(|&c| !sol.solid[c])
            .map(|c| sol.w[c].rho * sol.w[c].un * tau * s.center(0, c / nx).1 * hr)
            .sum();
        let out_r: f64 = (0..nx)
            .map(|i| sol.w[i + nx * (nr - 1)])
            .map(|q| q.rho * q.ut * tau * s.r_max * hx)
            .sum();
        assert!(((out_x + out_r) / inflow - 1.0).abs() < 5e-3);
    }
}
