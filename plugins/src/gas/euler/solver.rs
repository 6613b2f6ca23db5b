//! A steady axisymmetric (x, r) Euler solver on a rectangular grid of cells, with a
//! ghost-cell immersed boundary for a body of revolution about the x axis.
//!
//! Finite volumes with r-weighted cells: volume V = r_j dx dr, faces A_x = r_j dr and
//! A_r = r_(j+1/2) dx, so that d(U V)/dt = -sum(F.n A) + S V with the axisymmetric source
//! S = (0, 0, p / r_j, 0): a uniform pressure is exactly at rest. Fluxes HLL (or HLLC),
//! MUSCL reconstruction of primitives with van Albada's limiter (or minmod), local time
//! steps dt = CFL min(dx, dr) / (|u| + c) per cell, frozen over an iteration of
//! Heun's two stages (steady state only).
//!
//! Boundaries: the free stream at x_min, zero gradient at x_max and r_max (supersonic
//! outflow), mirror at the axis (v -> -v). Cells whose centre lies in the body are solid;
//! those next to fluid are ghost cells: each takes the state at its image point across
//! the surface (bilinear in the fluid cells around it), with the normal velocity reversed
//! (a slip wall).
//!
//! Grid sequencing: with `levels` = L > 1 the flow is first converged (loosely) on the
//! grid coarsened L - 1 times by 2 in each direction, then interpolated onto the next
//! finer one, and so on; the finest grid starts from a field whose shock already stands
//! near its place, so it needs a fraction of the iterations of an impulsive start.
//!
//! Convergence is measured on the density residual: the root mean square of d(rho)/dt
//! over the fluid cells in units of rho_inf u_inf / (x_max - x_min), the free-stream mass
//! flux over the grid's length (so the figure means the same on every grid). With
//! particle sources ([`Sources`], two-way coupling) the momentum and energy rates, over
//! u_inf and u_inf^2, count as well: a source of momentum alone leaves d(rho)/dt zero at
//! its first iteration.
//!
//! Particle sources S_p = (0, S_x, S_r, S_E) per unit volume add to the update of each
//! fluid cell: d(U V)/dt = -sum(F.n A) + (S_geom + S_p) V.
//!
//! A duct ([`Setup::duct`]): the 1-D steady flow behind a plane normal shock at the
//! inlet x_min, solved directly instead of iterated. The shock conserves the fluxes, so the
//! gas behind it carries the free stream's flux F(U_inf); the particles' sources add to
//! it along the duct (dF/dx = S_p, the steady 1-D form of the update), and each cell holds
//! the subsonic state of its fluxes ([`Setup::solve`]). Without sources every cell is the
//! Rankine-Hugoniot state. (A shock captured inside a straight duct may stand anywhere,
//! and one moved by the iterations meets the sources placed behind it in supersonic gas;
//! a shock held at the inlet by the inflow's flux is smeared over the first cells, where
//! the particles' strongest sources turn the gas supersonic.)

use super::flux::{Prim, Scheme, flux};
use rayon::prelude::*;
use std::fmt;
use std::sync::Arc;

/// A body of revolution about the x axis: at (x, r) (m) the signed distance to its surface
/// (m; negative inside) and the outward unit normal (n_x, n_r) at the nearest surface point.
pub type Body = Arc<dyn Fn(f64, f64) -> (f64, [f64; 2]) + Send + Sync>;

/// A sphere of `radius` (m) about the origin: distance sqrt(x^2 + r^2) - R, normal
/// (x, r) / sqrt(x^2 + r^2).
pub fn sphere(radius: f64) -> Body {
    Arc::new(move |x: f64, r: f64| {
        let d = x.hypot(r);
        let n = if d > 0.0 { [x / d, r / d] } else { [-1.0, 0.0] };
        (d - radius, n)
    })
}

/// No body: the whole grid is fluid.
pub fn no_body() -> Body {
    Arc::new(|_, _| (f64::INFINITY, [1.0, 0.0]))
}

/// The problem: the grid, the gas, the free stream and the body.
#[derive(Clone)]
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
    /// The body (see [`Body`]).
    pub body: Body,
    /// Courant number of the local time step.
    pub cfl: f64,
    /// Flux.
    pub scheme: Scheme,
    /// Second order (MUSCL) or first.
    pub second_order: bool,
    /// The MUSCL slope limiter.
    pub limiter: Limiter,
    /// Planar (x, y) instead of axisymmetric: no r weights and no source (a check, and
    /// bodies that are cylinders across the flow).
    pub planar: bool,
    /// Grid-sequencing levels (1: the grid alone; each level more halves the cells per
    /// direction, down to no fewer than 16).
    pub levels: usize,
    /// Sources of the dispersed phase per unit volume on this grid ([`Sources`]); `None`
    /// for none (one-way coupling). Only the finest grid of a sequence carries them: the
    /// coarser grids give it a start.
    pub sources: Option<Arc<Sources>>,
    /// A straight duct with a plane normal shock at its inlet instead of an open flow: the
    /// steady 1-D flow behind the shock, solved directly along each row (module doc);
    /// `body`, `start` and the iteration's settings do not apply.
    pub duct: bool,
    /// The primitive state per cell (x fastest) the solve starts from; `None`: the free
    /// stream (or the coarser grids' solution). With a start the grid sequence is skipped:
    /// the finest grid alone is iterated.
    pub start: Option<Arc<Vec<Prim>>>,
}

/// What the particles give the gas per unit volume in each cell of a grid (x fastest):
/// axial momentum S_x and radial momentum S_r (N/m^3) and energy S_E (W/m^3). They enter
/// the conservative update of the cell as d(U V)/dt = -sum(F.n A) + (S_geom + S_p) V with
/// S_p = (0, S_x, S_r, S_E): the drag the particles feel, reversed, and the work and heat
/// they take, reversed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sources {
    /// Per cell: S_x (N/m^3), S_r (N/m^3), S_E (W/m^3).
    pub rate: Vec<[f64; 3]>,
}

impl Sources {
    /// No source on `cells` cells.
    pub fn zero(cells: usize) -> Self {
        Self {
            rate: vec![[0.0; 3]; cells],
        }
    }
}

impl fmt::Debug for Setup {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Setup")
            .field("n", &self.n)
            .field("x", &self.x)
            .field("r_max", &self.r_max)
            .field("gamma", &self.gamma)
            .field("free", &self.free)
            .field("cfl", &self.cfl)
            .field("scheme", &self.scheme)
            .field("second_order", &self.second_order)
            .field("limiter", &self.limiter)
            .field("planar", &self.planar)
            .field("levels", &self.levels)
            .field("sources", &self.sources.is_some())
            .finish_non_exhaustive()
    }
}

/// Iterations and final residual on one grid of the sequence.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Level {
    /// Cells along x and r.
    pub n: [usize; 2],
    /// Iterations run on it.
    pub iterations: usize,
    /// The residual it ended with.
    pub residual: f64,
}

/// Where a solve stands, for progress reports.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// The grid being iterated.
    pub n: [usize; 2],
    /// Iterations on it so far.
    pub iteration: usize,
    /// The density residual (module doc).
    pub residual: f64,
}

/// The converged field and how it got there.
#[derive(Clone, Debug)]
pub struct Solution {
    /// Primitive state per cell, x fastest (`un` is u axial, `ut` v radial).
    pub w: Vec<Prim>,
    /// Cell kind: true where solid (inside the body).
    pub solid: Vec<bool>,
    /// Iterations run on the finest grid.
    pub iterations: usize,
    /// The density residual (module doc) after each iteration on the finest grid.
    pub residuals: Vec<f64>,
    /// Every grid of the sequence, coarsest first (the last is the finest).
    pub levels: Vec<Level>,
}

impl Solution {
    /// The work in iterations of the finest grid: each level's iterations times its cells
    /// over the finest grid's cells.
    pub fn work(&self) -> f64 {
        let fine = self.levels.last().map_or(1.0, |l| (l.n[0] * l.n[1]) as f64);
        self.levels
            .iter()
            .map(|l| l.iterations as f64 * (l.n[0] * l.n[1]) as f64 / fine)
            .sum()
    }
}

/// Padding: two layers of boundary cells on every side.
const PAD: usize = 2;

/// A ghost cell: its index and the image point across the surface, with the normal.
#[derive(Clone, Copy, Debug)]
struct Ghost {
    cell: usize,
    x: f64,
    r: f64,
    n: [f64; 2],
}

/// One grid: geometry, masks and the work arrays of an iteration.
struct LevelGrid<'a> {
    s: &'a Setup,
    nx: usize,
    nr: usize,
    hx: f64,
    hr: f64,
    solid: Vec<bool>,
    ghosts: Vec<Ghost>,
    fluid: usize,
    /// Primitive states with PAD boundary layers, row stride nx + 2 PAD.
    w: Vec<Prim>,
    /// r-face fluxes: face (i, j) between rows j - 1 and j, j in 0..=nr.
    rf: Vec<[f64; 4]>,
    dt: Vec<f64>,
}

#[inline]
fn minmod(a: f64, b: f64) -> f64 {
    if a * b <= 0.0 {
        0.0
    } else if a.abs() < b.abs() {
        a
    } else {
        b
    }
}

/// Van Albada's smooth limiter of the differences a and b: a b (a + b) / (a^2 + b^2),
/// 0 where they differ in sign. Unlike minmod it has no switch between a and b, which
/// keeps a converging steady solution from chattering between them (a residual that stalls).
#[inline]
fn van_albada(a: f64, b: f64) -> f64 {
    let ab = a * b;
    if ab <= 0.0 {
        0.0
    } else {
        ab * (a + b) / (a * a + b * b)
    }
}

/// The slope limiter of the MUSCL reconstruction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Limiter {
    /// minmod: the smaller difference where both have one sign.
    Minmod,
    /// Van Albada's a b (a + b) / (a^2 + b^2).
    VanAlbada,
}

/// The MUSCL state at the face of cell `b` on the side `side` (+1: towards c, -1:
/// towards a), limited; cell b's own state where that is not positive.
#[inline]
fn recon(a: &Prim, b: &Prim, c: &Prim, side: f64, lim: Limiter) -> Prim {
    let s = |x: f64, y: f64, z: f64| {
        0.5 * side
            * match lim {
                Limiter::Minmod => minmod(y - x, z - y),
                Limiter::VanAlbada => van_albada(y - x, z - y),
            }
    };
    let q = Prim {
        rho: b.rho + s(a.rho, b.rho, c.rho),
        un: b.un + s(a.un, b.un, c.un),
        ut: b.ut + s(a.ut, b.ut, c.ut),
        p: b.p + s(a.p, b.p, c.p),
    };
    if q.rho > 0.0 && q.p > 0.0 { q } else { *b }
}

#[inline]
fn swap(q: &Prim) -> Prim {
    Prim {
        rho: q.rho,
        un: q.ut,
        ut: q.un,
        p: q.p,
    }
}

impl<'a> LevelGrid<'a> {
    fn new(s: &'a Setup) -> Self {
        let [nx, nr] = s.n;
        let (hx, hr) = s.h();
        let idx = |i: usize, j: usize| i + nx * j;
        let solid: Vec<bool> = (0..nx * nr)
            .map(|c| {
                let (x, r) = s.center(c % nx, c / nx);
                (s.body)(x, r).0 < 0.0
            })
            .collect();
        let ghosts: Vec<Ghost> = (0..nx * nr)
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
                let (x, r) = s.center(c % nx, c / nx);
                let (d, n) = (s.body)(x, r);
                Ghost {
                    cell: c,
                    x: x - 2.0 * d * n[0],
                    r: (r - 2.0 * d * n[1]).abs(),
                    n,
                }
            })
            .collect();
        let fluid = solid.iter().filter(|&&b| !b).count().max(1);
        let stride = nx + 2 * PAD;
        LevelGrid {
            s,
            nx,
            nr,
            hx,
            hr,
            solid,
            ghosts,
            fluid,
            w: vec![s.free_prim(); stride * (nr + 2 * PAD)],
            rf: vec![[0.0; 4]; nx * (nr + 1)],
            dt: vec![0.0; nx * nr],
        }
    }

    /// Index of cell (i, j) in the padded array (i, j from -PAD).
    #[inline]
    fn p(&self, i: isize, j: isize) -> usize {
        (i + PAD as isize) as usize + (self.nx + 2 * PAD) * (j + PAD as isize) as usize
    }

    /// Primitives of `u` into the padded array, then the ghost cells from their image
    /// points and the boundary layers.
    fn load(&mut self, u: &[[f64; 4]]) {
        let (nx, nr, g) = (self.nx, self.nr, self.s.gamma);
        let stride = nx + 2 * PAD;
        self.w[PAD * stride..(PAD + nr) * stride]
            .par_chunks_mut(stride)
            .zip(u.par_chunks(nx))
            .for_each(|(row, ur)| {
                for (q, c) in row[PAD..PAD + nx].iter_mut().zip(ur) {
                    *q = Prim::from_conserved(c, g);
                }
            });
        let free = self.s.free_prim();
        for k in 0..self.ghosts.len() {
            let gh = self.ghosts[k];
            let q = self.sample_padded(gh.x, gh.r).unwrap_or(free);
            let vn = q.un * gh.n[0] + q.ut * gh.n[1];
            let at = self.p((gh.cell % nx) as isize, (gh.cell / nx) as isize);
            self.w[at] = Prim {
                rho: q.rho,
                un: q.un - 2.0 * vn * gh.n[0],
                ut: q.ut - 2.0 * vn * gh.n[1],
                p: q.p,
            };
        }
        let (nxi, nri) = (nx as isize, nr as isize);
        for j in 0..nri {
            let last = self.w[self.p(nxi - 1, j)];
            for k in 1..=PAD as isize {
                let a = self.p(-k, j);
                self.w[a] = free;
                let b = self.p(nxi - 1 + k, j);
                self.w[b] = last;
            }
        }
        for i in -(PAD as isize)..nxi + PAD as isize {
            let top = self.w[self.p(i, nri - 1)];
            for k in 1..=PAD as isize {
                let a = self.p(i, nri - 1 + k);
                self.w[a] = top;
                let m = self.w[self.p(i, k - 1)];
                let b = self.p(i, -k);
                self.w[b] = Prim { ut: -m.ut, ..m };
            }
        }
    }

    /// The bilinear state at (x, r) in the fluid cells of the padded array.
    fn sample_padded(&self, x: f64, r: f64) -> Option<Prim> {
        sample(self.s, &self.solid, x, r, |c| {
            self.w[self.p((c % self.nx) as isize, (c / self.nx) as isize)]
        })
    }

    /// The local time steps of the loaded state.
    fn time_steps(&mut self) {
        let (nx, g) = (self.nx, self.s.gamma);
        let h = self.s.cfl * self.hx.min(self.hr);
        let stride = nx + 2 * PAD;
        let w = &self.w;
        let solid = &self.solid;
        self.dt.par_chunks_mut(nx).enumerate().for_each(|(j, row)| {
            let base = PAD + stride * (j + PAD);
            for (i, dt) in row.iter_mut().enumerate() {
                let q = &w[base + i];
                *dt = if solid[i + nx * j] {
                    0.0
                } else {
                    h / (q.un.hypot(q.ut) + q.sound(g))
                };
            }
        });
    }

    /// One forward-Euler stage from the loaded state of `cur`: candidate = cur + dt R;
    /// `out` = candidate, or (out + candidate) / 2 with `average` (Heun's second stage).
    /// A candidate that is not positive keeps `cur` (visible in the residual). Returns
    /// the sum over fluid cells of (d rho / dt)^2; with particle sources, plus those of
    /// (d(rho u)/dt^2 + d(rho v)/dt^2) / u_inf^2 and of (dE/dt)^2 / u_inf^4.
    fn stage(&mut self, cur: &[[f64; 4]], out: &mut [[f64; 4]], average: bool) -> f64 {
        let (nx, nr) = (self.nx, self.nr);
        let (g, scheme, second, planar) = (
            self.s.gamma,
            self.s.scheme,
            self.s.second_order,
            self.s.planar,
        );
        let (hx, hr) = (self.hx, self.hr);
        let limiter = self.s.limiter;
        let stride = nx + 2 * PAD;
        let w = &self.w;
        let solid = &self.solid;
        let particles = self.s.sources.as_deref().map(|s| &s.rate[..]);
        // with particle sources the momentum and energy rates count too, over u_inf and
        // u_inf^2 (the density residual alone does not see a source of momentum at once)
        let inv_u2 = 1.0 / (self.s.free.1 * self.s.free.1);
        let rc = |a: &Prim, b: &Prim, c: &Prim, side: f64| {
            if second {
                recon(a, b, c, side, limiter)
            } else {
                *b
            }
        };
        // r faces, each once
        self.rf.par_chunks_mut(nx).enumerate().for_each(|(j, row)| {
            let at = |i: usize, dj: isize| {
                &w[PAD + i + stride * (j as isize + PAD as isize + dj) as usize]
            };
            for (i, f) in row.iter_mut().enumerate() {
                let below = j == 0 || solid[i + nx * (j - 1)];
                let above = j == nr || solid[i + nx * j];
                if below && above && j > 0 && j < nr {
                    *f = [0.0; 4];
                    continue;
                }
                let (a, b, c, d) = (
                    swap(at(i, -2)),
                    swap(at(i, -1)),
                    swap(at(i, 0)),
                    swap(at(i, 1)),
                );
                let l = rc(&a, &b, &c, 1.0);
                let r = rc(&b, &c, &d, -1.0);
                let q = flux(&l, &r, g, scheme);
                *f = [q[0], q[2], q[1], q[3]];
            }
        });
        let rf = &self.rf;
        let dts = &self.dt;
        out.par_chunks_mut(nx)
            .zip(cur.par_chunks(nx))
            .enumerate()
            .map(|(j, (orow, crow))| {
                let base = PAD + stride * (j + PAD);
                let q = |i: isize| &w[(base as isize + i) as usize];
                let xf = |i: isize| {
                    // the face between cells i - 1 and i
                    let l = rc(q(i - 2), q(i - 1), q(i), 1.0);
                    let r = rc(q(i - 1), q(i), q(i + 1), -1.0);
                    flux(&l, &r, g, scheme)
                };
                let (rj, rm, rp) = if planar {
                    (1.0, 1.0, 1.0)
                } else {
                    ((j as f64 + 0.5) * hr, j as f64 * hr, (j as f64 + 1.0) * hr)
                };
                let inv_vol = 1.0 / (rj * hx * hr);
                let srow = &solid[nx * j..nx * (j + 1)];
                let mut fw = xf(0);
                let (mut res, mut res_m, mut res_e) = (0.0, 0.0, 0.0);
                for i in 0..nx {
                    let fe = if srow[i] && (i + 1 == nx || srow[i + 1]) {
                        [0.0; 4]
                    } else {
                        xf(i as isize + 1)
                    };
                    if srow[i] {
                        if !average {
                            orow[i] = crow[i];
                        }
                        fw = fe;
                        continue;
                    }
                    let (fs, fn_) = (&rf[j * nx + i], &rf[(j + 1) * nx + i]);
                    let dt = dts[i + nx * j];
                    let u = &crow[i];
                    let mut cand = [0.0; 4];
                    let mut drho = 0.0;
                    let mut rates = [0.0; 4];
                    for k in 0..4 {
                        let div = (fe[k] - fw[k]) * rj * hr + (fn_[k] * rp - fs[k] * rm) * hx;
                        let src = if k == 2 && !planar {
                            q(i as isize).p * hx * hr
                        } else {
                            0.0
                        };
                        let mut rate = (src - div) * inv_vol;
                        if let (Some(sp), true) = (particles, k > 0) {
                            rate += sp[i + nx * j][k - 1];
                        }
                        if k == 0 {
                            drho = rate;
                        }
                        if particles.is_some() {
                            rates[k] = rate;
                        }
                        cand[k] = u[k] + dt * rate;
                    }
                    let e_kin = 0.5 * (cand[1] * cand[1] + cand[2] * cand[2]) / cand[0];
                    if !(cand[0] > 0.0 && cand[3] - e_kin > 0.0) {
                        cand = *u;
                    }
                    orow[i] = if average {
                        std::array::from_fn(|k| 0.5 * (orow[i][k] + cand[k]))
                    } else {
                        cand
                    };
                    res += drho * drho;
                    if particles.is_some() {
                        let m = (rates[1] * rates[1] + rates[2] * rates[2]) * inv_u2;
                        res_m += m;
                        res_e += rates[3] * rates[3] * inv_u2 * inv_u2;
                    }
                    fw = fe;
                }
                // (a sum: it keeps a residual that is not finite, and is the density's
                // alone without particles)
                res + res_m + res_e
            })
            .sum()
    }

    /// Iterates from `u` until the residual is below `tol` or `max_iter` iterations;
    /// stops at a residual that is not finite.
    fn iterate(
        &mut self,
        u: &mut Vec<[f64; 4]>,
        max_iter: usize,
        tol: f64,
        residuals: &mut Vec<f64>,
        report: &mut dyn FnMut(&Progress),
    ) {
        let (rho, vel, _) = self.s.free;
        let scale = (self.s.x[1] - self.s.x[0]) / (rho * vel.abs());
        let mut u1 = u.clone();
        for it in 1..=max_iter {
            self.load(u);
            self.time_steps();
            let sum = self.stage(u, &mut u1, false);
            if self.s.second_order {
                self.load(&u1);
                self.stage(&u1, u, true);
            } else {
                std::mem::swap(u, &mut u1);
            }
            let res = (sum / self.fluid as f64).sqrt() * scale;
            residuals.push(res);
            if it % 100 == 0 {
                report(&Progress {
                    n: [self.nx, self.nr],
                    iteration: it,
                    residual: res,
                });
            }
            if res < tol || !res.is_finite() {
                break;
            }
        }
    }
}

/// The bilinear value at (x, r) over the fluid cells (solid ones left out) of a grid of
/// `setup`, whose cell c holds `at(c)`.
fn sample(
    setup: &Setup,
    solid: &[bool],
    x: f64,
    r: f64,
    at: impl Fn(usize) -> Prim,
) -> Option<Prim> {
    let [nx, nr] = setup.n;
    let (hx, hr) = setup.h();
    let fx = ((x - setup.x[0]) / hx - 0.5).clamp(0.0, (nx - 1) as f64);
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
                let q = at(c);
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

impl Setup {
    fn h(&self) -> (f64, f64) {
        (
            (self.x[1] - self.x[0]) / self.n[0] as f64,
            self.r_max / self.n[1] as f64,
        )
    }

    /// The steady flow of a duct ([`Setup::duct`], module doc), marched along each row:
    /// the fluxes through the face east of cell i are F_(i+1/2) = F(U_inf) + sum_(k <= i)
    /// S_k hx (mass m = rho_inf u_inf, axial momentum P, energy H; the radial source is
    /// left out: the flow is 1-D), and cell i holds the subsonic state whose fluxes are the
    /// mean of its two faces': u the smaller root of a u^2 - gamma/(gamma-1) P u + H = 0
    /// with a = m (gamma + 1) / (2 (gamma - 1)), rho = m / u, p = P - m u. Where no real
    /// root is (the sources choke the duct) the state and the residual are not a number.
    fn solve_duct(&self) -> Solution {
        let [nx, nr] = self.n;
        let (hx, _) = self.h();
        let g = self.gamma;
        let f = self.free_prim().flux(g);
        let m = f[0];
        let a = m * (g + 1.0) / (2.0 * (g - 1.0));
        let state = |p: f64, h: f64| {
            let b = g / (g - 1.0) * p;
            let d = b * b - 4.0 * a * h;
            let u = if d >= 0.0 {
                (b - d.sqrt()) / (2.0 * a)
            } else {
                f64::NAN
            };
            Prim {
                rho: m / u,
                un: u,
                ut: 0.0,
                p: p - m * u,
            }
        };
        let mut w = Vec::with_capacity(nx * nr);
        for j in 0..nr {
            let (mut p, mut h) = (f[1], f[3]);
            for i in 0..nx {
                let [sx, _, se] = self
                    .sources
                    .as_ref()
                    .map_or([0.0; 3], |s| s.rate[i + nx * j]);
                w.push(state(p + 0.5 * sx * hx, h + 0.5 * se * hx));
                p += sx * hx;
                h += se * hx;
            }
        }
        let residual = if w.iter().all(|q| q.un.is_finite()) {
            0.0
        } else {
            f64::NAN
        };
        Solution {
            w,
            solid: vec![false; nx * nr],
            iterations: 1,
            residuals: vec![residual],
            levels: vec![Level {
                n: self.n,
                iterations: 1,
                residual,
            }],
        }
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

    /// The grids of the sequence, coarsest first: `n` halved (rounded up) per level while
    /// both counts stay at 16 or more, at most `levels` grids.
    pub fn sequence(&self) -> Vec<[usize; 2]> {
        let mut v = vec![self.n];
        while v.len() < self.levels.max(1) {
            let [a, b] = *v.last().unwrap();
            let c = [a.div_ceil(2), b.div_ceil(2)];
            if c[0] < 16 || c[1] < 16 {
                break;
            }
            v.push(c);
        }
        v.reverse();
        v
    }

    /// Iterates to a steady state (a duct: solves it directly, [`Setup::duct`]): until the
    /// density residual (module doc) is below `tol` or `max_iter` iterations on the finest
    /// grid; coarser grids of the sequence are converged to 30 tol (at most `max_iter`
    /// iterations each). `report` gets the progress every 100 iterations. A residual that is not finite ends the solve at once
    /// (the caller sees it as the last residual).
    pub fn solve(&self, max_iter: usize, tol: f64, report: &mut dyn FnMut(&Progress)) -> Solution {
        if self.duct {
            return self.solve_duct();
        }
        let seq = match &self.start {
            Some(w) => {
                assert_eq!(w.len(), self.n[0] * self.n[1], "one start state per cell");
                vec![self.n]
            }
            None => self.sequence(),
        };
        let mut levels = Vec::new();
        let mut prev: Option<(Setup, Vec<Prim>, Vec<bool>)> = None;
        let mut residuals = Vec::new();
        let mut last = None;
        for (k, &n) in seq.iter().enumerate() {
            let finest = k + 1 == seq.len();
            let s = Setup {
                n,
                levels: 1,
                sources: if finest { self.sources.clone() } else { None },
                ..self.clone()
            };
            if let Some(src) = &s.sources {
                assert_eq!(
                    src.rate.len(),
                    n[0] * n[1],
                    "one source per cell of the grid"
                );
            }
            let mut grid = LevelGrid::new(&s);
            let free = s.free_prim();
            let start: Vec<[f64; 4]> = (0..n[0] * n[1])
                .map(|c| {
                    let q = match (&prev, &self.start) {
                        (_, Some(w)) => w[c],
                        (Some((cs, w, solid)), None) => {
                            let (x, r) = s.center(c % n[0], c / n[0]);
                            sample(cs, solid, x, r, |k| w[k]).unwrap_or(free)
                        }
                        (None, None) => free,
                    };
                    q.conserved(s.gamma)
                })
                .collect();
            let mut u = start;
            let mut res = Vec::new();
            let lvl_tol = if finest { tol } else { 30.0 * tol };
            grid.iterate(&mut u, max_iter, lvl_tol, &mut res, report);
            let end = *res.last().unwrap_or(&f64::INFINITY);
            levels.push(Level {
                n,
                iterations: res.len(),
                residual: end,
            });
            grid.load(&u);
            let nx = n[0];
            let w: Vec<Prim> = (0..n[0] * n[1])
                .map(|c| grid.w[grid.p((c % nx) as isize, (c / nx) as isize)])
                .collect();
            let solid = grid.solid.clone();
            drop(grid);
            if finest || !end.is_finite() {
                residuals = res;
                last = Some((w, solid));
                break;
            }
            prev = Some((s, w, solid));
        }
        let (w, solid) = last.expect("at least one grid");
        Solution {
            w,
            solid,
            iterations: residuals.len(),
            residuals,
            levels,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The convergence criterion of the tests (module doc's units).
    const TOL: f64 = 1e-5;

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
            body: sphere(0.03),
            cfl: 0.45,
            scheme: Scheme::Hllc,
            second_order: true,
            limiter: Limiter::VanAlbada,
            planar: false,
            levels: 1,
            sources: None,
            duct: false,
            start: None,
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
        let sol = s.solve(30_000, TOL, &mut |_| {});
        assert!(*sol.residuals.last().unwrap() < TOL, "M {m}: not converged");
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
        let sol = s.solve(30_000, TOL, &mut |_| {});
        assert!(!sol.residuals.last().unwrap().is_finite());
        assert!(sol.iterations < 30_000, "{}", sol.iterations);
        println!("diverged at iteration {}", sol.iterations);
    }

    #[test]
    fn a_uniform_stream_without_a_body_stays_uniform() {
        let mut s = setup(2.0, [20, 10]);
        s.body = no_body();
        let sol = s.solve(50, 0.0, &mut |_| {});
        let f = s.free_prim();
        for q in &sol.w {
            assert!((q.rho / f.rho - 1.0).abs() < 1e-12 && (q.p / f.p - 1.0).abs() < 1e-12);
            assert!((q.un / f.un - 1.0).abs() < 1e-12 && q.ut.abs() < 1e-9 * f.un);
        }
    }

    /// The planar first-order duct of length L = 0.1 m at Mach 6 with uniform particle
    /// sources S_x = -0.2 rho u^2 / L and S_E = S_x u / 2 (the particles take a fifth of
    /// the stream's momentum flux, at half its speed), uniform across the duct.
    fn sourced_duct(sources: Option<Sources>) -> (Setup, Solution) {
        let mut s = setup(6.0, [200, 4]);
        s.body = no_body();
        s.planar = true;
        s.second_order = false;
        s.scheme = Scheme::Hll;
        s.x = [0.0, 0.1];
        s.r_max = 0.002;
        s.sources = sources.map(Arc::new);
        let sol = s.solve(20_000, 1e-13, &mut |_| {});
        (s, sol)
    }

    #[test]
    fn particle_sources_in_a_supersonic_duct_give_the_exact_flux_balance_and_jump() {
        // Steady, supersonic, first order: HLL's face flux is the upwind cell's flux, so
        // the steady state of cell i is F(w_i) = F(w_inf) + S h (i + 1) exactly: mass
        // flux m = rho u, momentum flux P = rho u^2 + p and energy flux H = u (E + p)
        // change by the sources times the length behind the cell's east face. At the
        // duct's end the state is the root of a u^2 - gamma/(gamma-1) P u + H = 0,
        // a = m (gamma + 1) / (2 (gamma - 1)), on the supersonic branch.
        let s0 = setup(6.0, [200, 4]);
        let f = s0.free_prim();
        let (g, l, n) = (1.4, 0.1, 200usize);
        let sx = -0.2 * f.rho * f.un * f.un / l;
        let se = 0.5 * sx * f.un;
        let mut src = Sources::zero(n * 4);
        for c in &mut src.rate {
            *c = [sx, 0.0, se];
        }
        let (_, sol) = sourced_duct(Some(src));
        assert!(*sol.residuals.last().unwrap() < 1e-13, "not converged");
        let fluxes = |q: &Prim| {
            let e = q.p / (g - 1.0) + 0.5 * q.rho * q.un * q.un;
            [q.rho * q.un, q.rho * q.un * q.un + q.p, q.un * (e + q.p)]
        };
        let inflow = fluxes(&f);
        let h = l / n as f64;
        for j in 0..4 {
            for i in 0..n {
                let got = fluxes(&sol.w[i + n * j]);
                let along = h * (i + 1) as f64;
                let want = [inflow[0], inflow[1] + sx * along, inflow[2] + se * along];
                for k in 0..3 {
                    assert!(
                        (got[k] - want[k]).abs() <= 1e-9 * inflow[k].abs(),
                        "cell ({i}, {j}) flux {k}: {} against {}",
                        got[k],
                        want[k]
                    );
                }
            }
        }
        let (m, p, hh) = (inflow[0], inflow[1] + sx * l, inflow[2] + se * l);
        let a = m * (g + 1.0) / (2.0 * (g - 1.0));
        let b = g / (g - 1.0) * p;
        let u_end = (b + (b * b - 4.0 * a * hh).sqrt()) / (2.0 * a);
        let last = sol.w[n - 1];
        assert!(
            (last.un / u_end - 1.0).abs() < 1e-9,
            "{} against {u_end}",
            last.un
        );
        // the particles slowed the stream by a quarter and heated it, still supersonic
        assert!(last.un < 0.76 * f.un && last.p > 3.0 * f.p);
        assert!(last.un > last.sound(g));
    }

    /// Rankine-Hugoniot behind a normal shock at Mach `m` ahead of `f` (gamma 1.4).
    fn jump(f: &Prim, m: f64) -> Prim {
        let g = 1.4;
        let ratio = (g + 1.0) * m * m / ((g - 1.0) * m * m + 2.0);
        Prim {
            rho: f.rho * ratio,
            un: f.un / ratio,
            ut: 0.0,
            p: f.p * (2.0 * g * m * m - (g - 1.0)) / (g + 1.0),
        }
    }

    /// The duct of radius 2 mm and length 4 cm on 160 x 4 cells with a Mach 6 normal shock
    /// at its inlet.
    fn shock_duct(sources: Option<Sources>) -> (Setup, Solution, Prim) {
        let mut s = setup(6.0, [160, 4]);
        s.x = [0.0, 0.04];
        s.r_max = 0.002;
        s.duct = true;
        s.sources = sources.map(Arc::new);
        let sol = s.solve(1, 0.0, &mut |_| {});
        let f = s.free_prim();
        // (the Mach number of the state itself: the setup's is 6 to 2.5e-6)
        (s, sol, jump(&f, f.un / f.sound(1.4)))
    }

    #[test]
    fn a_duct_without_sources_holds_the_rankine_hugoniot_state() {
        let (_, sol, behind) = shock_duct(None);
        assert_eq!(sol.residuals, vec![0.0]);
        for q in &sol.w {
            for (a, b) in [(q.rho, behind.rho), (q.un, behind.un), (q.p, behind.p)] {
                assert!((a / b - 1.0).abs() < 1e-12, "{q:?} against {behind:?}");
            }
            assert_eq!(q.ut, 0.0);
        }
    }

    #[test]
    fn particle_sources_in_a_shocked_duct_give_the_subsonic_state_of_the_fluxes_behind_them() {
        // sources behind the shock, S_x = 0.05 rho u^2 / L over 1.5 to 3 cm (the particles,
        // faster than the gas, push it) and S_E = S_x u_inf / 2: past them each cell's
        // fluxes are the inflow's plus all the sources, ahead of them the inflow's alone
        // (the jump's state), in every row; the state is subsonic, and a source strong
        // enough chokes the duct (no state carries the fluxes: not a number)
        let f = setup(6.0, [160, 4]).free_prim();
        let (g, l) = (1.4, 0.04);
        let sx = 0.05 * f.rho * f.un * f.un / l;
        let se = 0.5 * sx * f.un;
        let mut src = Sources::zero(160 * 4);
        for (c, r) in src.rate.iter_mut().enumerate() {
            if (60..120).contains(&(c % 160)) {
                *r = [sx, 0.0, se];
            }
        }
        let fluxes = |q: &Prim| {
            let e = q.p / (g - 1.0) + 0.5 * q.rho * q.un * q.un;
            [q.rho * q.un, q.rho * q.un * q.un + q.p, q.un * (e + q.p)]
        };
        let inflow = fluxes(&f);
        let (_, sol, behind) = shock_duct(Some(src.clone()));
        assert_eq!(sol.residuals, vec![0.0]);
        for j in 0..4 {
            for i in 0..160 {
                let q = sol.w[i + 160 * j];
                // the length of sources behind the cell's centre
                let along = match i {
                    0..60 => 0.0,
                    60..120 => (i as f64 - 59.5) * 0.04 / 160.0,
                    _ => 0.015,
                };
                let want = [inflow[0], inflow[1] + sx * along, inflow[2] + se * along];
                let got = fluxes(&q);
                for k in 0..3 {
                    assert!(
                        (got[k] / want[k] - 1.0).abs() < 1e-12,
                        "cell ({i}, {j}), flux {k}: {} against {}",
                        got[k],
                        want[k]
                    );
                }
                assert!(q.un < q.sound(g));
                if i < 60 {
                    assert!((q.un / behind.un - 1.0).abs() < 1e-12);
                }
            }
        }
        // the particles' push: a higher pressure than the gas's jump alone
        assert!(sol.w[159].p > 1.01 * behind.p);
        for c in &mut src.rate {
            c[2] *= 400.0;
        }
        let (_, choked, _) = shock_duct(Some(src));
        assert!(choked.residuals[0].is_nan());
    }

    #[test]
    fn a_solve_started_from_its_solution_stays_there() {
        // the warm start of a coupled iteration: from the converged Mach 6 field on
        // 40 x 40 cells (grid sequencing skipped) the residual is below the tolerance at
        // once, and the field is the same to it (one iteration moves it by 2e-6)
        let mut s = setup(6.0, [40, 40]);
        s.scheme = Scheme::Hll;
        let cold = s.solve(20_000, 1e-4, &mut |_| {});
        assert!(*cold.residuals.last().unwrap() < 1e-4);
        s.start = Some(Arc::new(cold.w.clone()));
        let warm = s.solve(20_000, 1e-4, &mut |_| {});
        assert_eq!(warm.levels.len(), 1);
        assert!(warm.iterations <= 2, "{} iterations", warm.iterations);
        for ((a, b), solid) in cold.w.iter().zip(&warm.w).zip(&cold.solid) {
            if !solid {
                let d = (a.rho / b.rho - 1.0).abs().max((a.p / b.p - 1.0).abs());
                assert!(d < 1e-4, "{a:?} {b:?}");
            }
        }
    }

    #[test]
    fn zero_particle_sources_give_the_field_without_sources() {
        // the Mach 6 sphere on 40 x 40 cells, 300 iterations each (a developing shock
        // layer: every cell's state changes)
        let run = |sources: Option<Sources>| {
            let mut s = setup(6.0, [40, 40]);
            s.sources = sources.map(Arc::new);
            s.solve(300, 0.0, &mut |_| {})
        };
        let none = run(None);
        let zero = run(Some(Sources::zero(1600)));
        assert_eq!(none.iterations, 300);
        assert_eq!(none.w, zero.w);
        // and a source in one cell changes the field
        let mut src = Sources::zero(1600);
        src.rate[10] = [-1e3, 0.0, 0.0];
        assert_ne!(none.w, run(Some(src)).w);
    }

    /// Figures of the M = 6 sphere on `n` x `n` cells over r < 4.5 cm and x from 0.5 cm
    /// upstream of Billig's shock to 0.5 cm: relative errors of the stagnation pressure
    /// (the last fluid cell on the axis, half a cell from the wall) against Rayleigh's
    /// pitot formula, of the standoff against Billig, of density, pressure and temperature
    /// just behind the shock on the axis against Rankine-Hugoniot (the state behind the
    /// captured shock, fitted linearly over the 3rd to 6th cells behind it and taken back to
    /// it), and of the mass leaving through x_max and r_max against the mass entering.
    struct M6 {
        iterations: usize,
        pitot: f64,
        standoff: f64,
        jump: [f64; 3],
        mass: f64,
        w: Vec<Prim>,
        solid: Vec<bool>,
    }

    fn mach6(n: usize, levels: usize) -> M6 {
        let mut s = setup(6.0, [n, n]);
        s.x = [-0.04, 0.005];
        s.r_max = 0.045;
        s.scheme = Scheme::Hll;
        s.levels = levels;
        let sol = s.solve(40_000, TOL, &mut |_| {});
        assert!(
            *sol.residuals.last().unwrap() < TOL,
            "{n}: not converged in {}",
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
        let p2 = f.p * (1.0 + 2.0 * g / (g + 1.0) * (m * m - 1.0));
        let x_shock = row
            .windows(2)
            .find(|w| w[1].1.rho > 0.5 * (f.rho + rho2))
            .map(|w| 0.5 * (w[0].0 + w[1].0))
            .unwrap();
        let billig = 0.143 * (3.24 / (m * m)).exp();
        let k = row.iter().position(|c| c.0 > x_shock).unwrap();
        // the 3rd to 6th cells behind the shock, as many as there are before the wall
        let pts = &row[k + 2..(k + 6).min(row.len() - 1)];
        assert!(
            pts.len() >= 2,
            "{n}: {} cells behind the shock",
            row.len() - k
        );
        let fit = |f: &dyn Fn(&Prim) -> f64| {
            let n = pts.len() as f64;
            let mx = pts.iter().map(|q| q.0).sum::<f64>() / n;
            let my = pts.iter().map(|q| f(&q.1)).sum::<f64>() / n;
            let sxy: f64 = pts.iter().map(|q| (q.0 - mx) * (f(&q.1) - my)).sum();
            let sxx: f64 = pts.iter().map(|q| (q.0 - mx).powi(2)).sum();
            my + sxy / sxx * (x_shock - mx)
        };
        let jump = [
            fit(&|q| q.rho) / rho2 - 1.0,
            fit(&|q| q.p) / p2 - 1.0,
            fit(&|q| q.p / q.rho) / (p2 / rho2) - 1.0,
        ];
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
        M6 {
            iterations: sol.iterations,
            pitot: row.last().unwrap().1.p / pitot - 1.0,
            standoff: (-0.03 - x_shock) / 0.03 / billig - 1.0,
            jump,
            mass: (out_x + out_r) / inflow - 1.0,
            w: sol.w,
            solid: sol.solid,
        }
    }

    /// On 90 x 90 cells of 0.5 mm (r < 4.5 cm, x from 2.5 standoffs upstream of the
    /// nose to 0.5 cm), HLL with MUSCL and Heun's stages, converged to a density residual
    /// of 1e-5: the stagnation pressure within 2 % of Rayleigh's pitot formula and the
    /// standoff within 5 % of Billig's 0.143 exp(3.24 / M^2) R, at M = 3, 6 and 10
    /// (measured: pitot -1.4, -1.4, -1.0 %; standoff +4.4, -4.1, -0.2 %), the jump across
    /// the shock on the axis within 2 % of Rankine-Hugoniot and the mass that enters
    /// leaving (within 0.5 %: the outflow faces' fluxes are taken at the cell centres).
    #[test]
    fn the_sphere_at_mach_3_6_10_gives_the_pitot_pressure_and_billigs_standoff() {
        for m in [3.0, 10.0] {
            let (p0, standoff, pitot, billig) = stagnation(m);
            println!(
                "M {m}: pitot {:+.2} %, standoff {:+.2} %",
                100.0 * (p0 / pitot - 1.0),
                100.0 * (standoff / billig - 1.0)
            );
            assert!((p0 / pitot - 1.0).abs() < 0.02, "M {m}: {p0} vs {pitot}");
            assert!(
                (standoff / billig - 1.0).abs() < 0.05,
                "M {m}: {standoff} vs {billig}"
            );
        }
        let r = mach6(90, 1);
        println!(
            "{} iterations; pitot {:+.2} %, standoff {:+.2} %, jump rho {:+.2} %, p {:+.2} %, T {:+.2} %, mass {:+.3} %",
            r.iterations,
            100.0 * r.pitot,
            100.0 * r.standoff,
            100.0 * r.jump[0],
            100.0 * r.jump[1],
            100.0 * r.jump[2],
            100.0 * r.mass
        );
        assert!(r.pitot.abs() < 0.02 && r.standoff.abs() < 0.05);
        assert!(r.jump.iter().all(|e| e.abs() < 0.02), "{:?}", r.jump);
        assert!(r.mass.abs() < 5e-3, "{}", r.mass);
    }

    /// Grid convergence at M = 6 on cells of 1.0, 0.5 and 0.25 mm (45, 90 and 180 cells a
    /// side): the error of the pitot pressure shrinks with the cells (measured -2.45,
    /// -1.42, -0.76 %), those of the jump from 0.5 to 0.25 mm (density +0.41 to -0.21 %,
    /// pressure +1.35 to +0.11 %, temperature +0.99 to +0.35 %; on 1 mm cells the shock
    /// stands 4 cells off the wall and its jump is hardly measurable), and on the finest grid the jump is within 1 % of Rankine-Hugoniot and the
    /// stagnation pressure within 1 % of the pitot formula; the standoff, within 5 % of
    /// Billig's (empirical) correlation on the two finer grids (the shock stands 4 cells
    /// off the wall on the coarsest), converges to one value.
    #[test]
    fn the_mach_6_field_converges_with_the_grid_to_rankine_hugoniot_and_pitot() {
        let runs: Vec<(usize, M6)> = [45, 90, 180].iter().map(|&n| (n, mach6(n, 3))).collect();
        for (n, r) in &runs {
            println!(
                "{n} x {n}: pitot {:+.2} %, standoff {:+.2} %, jump rho {:+.2} %, p {:+.2} %, T {:+.2} %",
                100.0 * r.pitot,
                100.0 * r.standoff,
                100.0 * r.jump[0],
                100.0 * r.jump[1],
                100.0 * r.jump[2]
            );
        }
        let (c, m, f) = (&runs[0].1, &runs[1].1, &runs[2].1);
        assert!(m.standoff.abs() < 0.05 && f.standoff.abs() < 0.05);
        assert!(f.pitot.abs() < m.pitot.abs() && m.pitot.abs() < c.pitot.abs());
        assert!((0..3).all(|k| f.jump[k].abs() < m.jump[k].abs()));
        assert!(f.pitot.abs() < 0.01, "{}", f.pitot);
        assert!(f.jump.iter().all(|e| e.abs() < 0.01), "{:?}", f.jump);
        assert!((f.standoff - m.standoff).abs() < 0.02);
    }

    /// Grid sequencing changes the path, not the answer: on 90 x 90 cells the field
    /// reached through 23 x 23 and 45 x 45 equals the one from an impulsive start (to the
    /// convergence tolerance: every fluid cell's density and pressure within 0.1 %), with fewer
    /// iterations on the fine grid.
    #[test]
    fn grid_sequencing_reaches_the_same_field_in_fewer_fine_iterations() {
        let (one, three) = (mach6(90, 1), mach6(90, 3));
        let worst = one
            .w
            .iter()
            .zip(&three.w)
            .zip(&one.solid)
            .filter(|(_, s)| !**s)
            .map(|((a, b), _)| ((a.rho / b.rho - 1.0).abs()).max((a.p / b.p - 1.0).abs()))
            .fold(0.0, f64::max);
        println!(
            "fine iterations {} alone, {} sequenced; worst difference {worst:.2e}",
            one.iterations, three.iterations
        );
        assert!(worst < 1e-3, "{worst}");
        assert!(three.iterations < one.iterations);
    }
}
