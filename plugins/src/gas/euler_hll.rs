//! `euler_hll`: the gas flow around the body computed by dusty itself, with the
//! axisymmetric Euler solver of `gas::euler` (HLL or HLLC, MUSCL, ghost-cell immersed
//! boundary, local time steps to a steady state, grid sequencing), then used as a
//! tabulated axisymmetric `grid` field.
//!
//! The body is the case's `[obstacle]` (any obstacle plugin, as long as it is a body of
//! revolution about the line through `center` along x: a sphere, a cone or cylinder turned
//! along x, a mesh of revolution, a compound of them), or, with `radius`, a sphere of its
//! own at `center`.
//!
//! With `normal_shock = true` there is no body: the flow is the 1-D steady flow behind a
//! plane normal shock at the inlet of a straight duct (the solver's `duct`), the check of
//! two-way coupling against the equilibrium jump of a dusty gas (docs/theory.md section
//! 14).
//!
//! The converged field is cached in `.dusty_cache/euler_<key>.csv` beside the case file
//! (the `grid` CSV format, x,r,u,v,rho,p,T relative to `center`, with a `.vtk` twin for
//! ParaView), keyed by a hash of every input of the solution: a second run loads it
//! instead of solving. `dusty check` never solves: without a cache it checks the
//! parameters and stands in the free stream.

use super::euler::flux::{Prim, Scheme};
use super::euler::solver::{Body, Limiter, Setup, Solution, Sources, no_body, sphere};
use super::grid::GridGas;
use super::grid_io::{Geometry, read_grid};
use super::uniform::UniformGas;
use dusty_core::Vec3;
use dusty_core::air;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::exchange::RingGrid;
use dusty_core::plugin::{GasField, GasFieldConfig, GasPlan, GasSolve, GasState, Obstacle};
use dusty_core::units::{Length, Ratio};
use serde::{Deserialize, Serialize};
use std::fmt::Write;

fn default_cells() -> [u32; 2] {
    [180, 180]
}

fn default_residual() -> Ratio {
    Ratio::new(1e-5)
}

fn default_levels() -> u32 {
    3
}

fn default_iterations() -> u32 {
    40_000
}

/// The flux of `euler_hll`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FluxChoice {
    /// HLL: robust at strong shocks (default).
    #[default]
    Hll,
    /// HLLC: sharper contacts; may not converge as far at strong shocks (carbuncle).
    Hllc,
}

/// Config of `euler_hll`.
///
/// ```toml
/// [gas]
/// type = "euler_hll"
/// altitude = "10 km"
/// mach = 6.0
/// center = [0, 0, 0]   # a point of the body's axis (along x)
/// cells = [180, 180]   # along x and r
/// # radius = "3 cm"    # a sphere of its own instead of the [obstacle]
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EulerHllConfig {
    /// Geopotential altitude in the ISA (m).
    pub altitude: Length,
    /// Free-stream Mach number (the stream along +x), above 1.5.
    pub mach: Ratio,
    /// The radius R of a sphere at `center` as the body (m); without it the body is the
    /// case's `[obstacle]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<Length>,
    /// A point of the axis of revolution, which runs along x (m); the field's (x, r) are
    /// relative to it.
    #[serde(default)]
    pub center: [Length; 3],
    /// Cells along x and r.
    #[serde(default = "default_cells")]
    pub cells: [u32; 2],
    /// The grid's x range relative to `center` (m); default from the body's front x_f and
    /// its largest radius R: [x_f - 2.5 Delta, x_f + 1.17 R] with Billig's sphere standoff
    /// Delta = 0.143 exp(3.24 / M^2) R (for a sphere: [-(R + 2.5 Delta), 0.17 R], past the
    /// sonic line). Give it for a slender body, so that the grid covers its length.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<[Length; 2]>,
    /// The grid's radius (m); default 1.5 R.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_max: Option<Length>,
    /// The flux: `hll` or `hllc`.
    #[serde(default)]
    pub flux: FluxChoice,
    /// Converged when the density residual, the root mean square of d(rho)/dt over the
    /// fluid cells in units of rho_inf u_inf / (x_max - x_min), is below this.
    #[serde(default = "default_residual")]
    pub residual: Ratio,
    /// At most this many iterations on each grid; not converged by then is an error.
    #[serde(default = "default_iterations")]
    pub max_iterations: u32,
    /// Grid sequencing: the flow is converged first on the grid coarsened by 2, 4, ...
    /// (`levels` grids in all, none under 16 cells a side), each start of the next.
    #[serde(default = "default_levels")]
    pub levels: u32,
    /// Instead of a body, a plane normal shock at the inlet x = x_min of a straight duct
    /// of radius `r_max` along `x` (both then required): the 1-D steady flow behind a
    /// shock in a dusty gas, solved directly (the gas module's doc): the gas behind the
    /// shock carries the free stream's fluxes, plus the particles' sources along the duct
    /// in a coupled run, each cell in the subsonic state of its fluxes (without sources
    /// the Rankine-Hugoniot state). The particles entering at x_min cross the shock there,
    /// infinitely thin. `flux`, `residual`, `max_iterations` and `levels` do not apply;
    /// no `[obstacle]` or `radius`.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub normal_shock: bool,
}

/// The body as the solver sees it: the obstacle's signed distance and normal in the
/// half-plane z = 0 through `center`, after checking that it is a body of revolution about
/// x there: at 64 points around it, its distance at 90, 180 and 270 degrees about the axis
/// must agree within `tol` (m) with that at 0.
fn revolved(body: &std::sync::Arc<dyn Obstacle>, center: Vec3, tol: f64) -> Result<Body, String> {
    let bb = body.aabb();
    let rad = largest_radius(body.as_ref(), center);
    for a in 0..8 {
        for b in 0..8 {
            let x = bb.min.x + (bb.max.x - bb.min.x) * (a as f64 + 0.5) / 8.0;
            let r = 1.1 * rad * (b as f64 + 0.5) / 8.0;
            let p0 = center + Vec3::new(x - center.x, r, 0.0);
            let d0 = body.signed_distance(&p0);
            for (cy, cz) in [(0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)] {
                let p = center + Vec3::new(x - center.x, r * cy, r * cz);
                let d = body.signed_distance(&p);
                if (d - d0).abs() > tol {
                    return Err(format!(
                        "the obstacle is not a body of revolution about the x axis through `center` = {:?} m \
                         (its surface is {d0:e} m from ({:e}, {:e}, {:e}) but {d:e} m from \
                         ({:e}, {:e}, {:e}), the same point turned about that axis); set \
                         `center` on the body's axis, or turn the body along x: the flow solver \
                         is axisymmetric",
                        center.as_slice(),
                        p0.x,
                        p0.y,
                        p0.z,
                        p.x,
                        p.y,
                        p.z
                    ));
                }
            }
        }
    }
    let body = body.clone();
    Ok(std::sync::Arc::new(move |x: f64, r: f64| {
        let p = center + Vec3::new(x, r, 0.0);
        let d = body.signed_distance(&p);
        let n = body.normal_at(&p);
        let len = n.x.hypot(n.y);
        let n = if len > 0.0 {
            [n.x / len, n.y / len]
        } else {
            [-1.0, 0.0]
        };
        (d, n)
    }))
}

/// FNV-1a over `words` (bytes or 64-bit words), from `start` (the FNV offset basis for a
/// fresh hash).
fn fnv(start: u64, words: impl IntoIterator<Item = u64>) -> u64 {
    words
        .into_iter()
        .fold(start, |h, w| (h ^ w).wrapping_mul(0x0100_0000_01b3))
}

/// The FNV offset basis.
const FNV_BASIS: u64 = 0xcbf2_9ce4_8422_2325;

/// The largest distance (m) of the body's bounding box from the x axis through `center`.
fn largest_radius(body: &dyn Obstacle, center: Vec3) -> f64 {
    let bb = body.aabb();
    (bb.max - center)
        .abs()
        .sup(&(bb.min - center).abs())
        .yz()
        .max()
}

/// A flow to solve, from the checked parameters: the solver's setup, the free stream,
/// and the cache file its key names.
struct Prepared {
    /// The solver's cells, where the particles' sources are given.
    grid: RingGrid,
    setup: Setup,
    /// The axis point (m) the field's (x, r) are relative to.
    center: Vec3,
    /// Free-stream temperature (K), pressure (Pa), density (kg/m^3), speed (m/s).
    free: (f64, f64, f64, f64),
    /// The density residual asked (see [`EulerHllConfig::residual`]).
    drop: f64,
    max_iterations: usize,
    /// `.dusty_cache/euler_<key>.csv` beside the case.
    file: std::path::PathBuf,
}

/// Why a solve gave no field.
#[derive(Debug)]
enum SolveFailure {
    /// A residual that is not finite, after this many iterations.
    Diverged(usize),
    /// The last residual and the iterations done.
    NotConverged(f64, usize),
    /// The bow shock reaches the upstream end: the largest density there over the free
    /// stream's, minus 1.
    ShockOutside(f64),
}

impl EulerHllConfig {
    /// The flow to solve, from the case's parameters and body: every check of the
    /// parameters, no solving.
    fn prepare(&self, ctx: &BuildCtx) -> Result<Prepared, ParamError> {
        let mach = self.mach.si();
        if !(1.5..=30.0).contains(&mach) {
            return Err(ctx.error(
                "mach",
                format!(
                    "must lie in [1.5, 30], got {}",
                    dusty_core::units::shown(mach)
                ),
            ));
        }
        let (t, p) = super::isa(ctx, self.altitude)?;
        let center = Vec3::from_fn(|k, _| self.center[k].si());
        // the body: a sphere of `radius`, or the obstacle; its front and largest radius
        let obstacle = ctx.scene.obstacle.as_ref();
        if self.normal_shock {
            return self.duct(ctx, t, p, center);
        }
        let (front, big) = match (self.radius, obstacle) {
            (Some(r), _) => {
                let r = ctx.positive("radius", r.si())?;
                (-r, r)
            }
            (None, Some(o)) => (
                o.aabb().min.x - center.x,
                largest_radius(o.as_ref(), center),
            ),
            (None, None) => {
                return Err(ctx.error(
                    "radius",
                    "missing: the flow needs a body, an [obstacle] (a body of revolution about \
                     the x axis through `center`) or the radius of a sphere at `center`",
                ));
            }
        };
        let [nx, nr] = self.cells;
        if !(8..=4000).contains(&nx) || !(8..=4000).contains(&nr) {
            return Err(ctx.error(
                "cells",
                format!("each must lie in [8, 4000], got {:?}", self.cells),
            ));
        }
        if !(1..=8).contains(&self.levels) {
            return Err(ctx.error("levels", format!("must lie in [1, 8], got {}", self.levels)));
        }
        let standoff = 0.143 * (3.24 / (mach * mach)).exp() * big;
        let x = match self.x {
            Some([a, b]) => [a.si(), b.si()],
            None => [front - 2.5 * standoff, front + 1.17 * big],
        };
        if x[1].partial_cmp(&x[0]) != Some(std::cmp::Ordering::Greater) || x[0] > front {
            return Err(ctx.error(
                "x",
                format!(
                    "must start upstream of the body (below {front:e} m, relative to `center`) \
                     and increase, got {x:?}"
                ),
            ));
        }
        let r_max = match self.r_max {
            Some(r) => ctx.positive("r_max", r.si())?,
            None => 1.5 * big,
        };
        let drop = ctx.positive("residual", self.residual.si())?;
        let (hx, hr) = ((x[1] - x[0]) / nx as f64, r_max / nr as f64);
        let body = match (self.radius, obstacle) {
            (Some(_), _) => sphere(-front),
            (None, Some(o)) => {
                revolved(o, center, 0.25 * hx.min(hr)).map_err(|e| ctx.error("center", e))?
            }
            (None, None) => unreachable!("checked above"),
        };
        let setup = self.setup([nx, nr], x, r_max, body, (t, p), false);
        self.finish(ctx, setup, (t, p, mach), center, drop)
    }

    /// The solver's setup of this config on `n` cells over `x` (m) and r < `r_max` (m)
    /// around `body`, in the free stream of temperature and pressure `tp` (K, Pa): air,
    /// the Mach number asked, second-order MUSCL with van Albada's limiter, CFL 0.45; a
    /// `duct` (see [`EulerHllConfig::normal_shock`]) without grid sequencing.
    fn setup(
        &self,
        n: [u32; 2],
        x: [f64; 2],
        r_max: f64,
        body: Body,
        (t, p): (f64, f64),
        duct: bool,
    ) -> Setup {
        let (gamma, r_gas) = (air::GAMMA, air::R_AIR);
        let rho = p / (r_gas * t);
        let u = self.mach.si() * (gamma * r_gas * t).sqrt();
        Setup {
            n: [n[0] as usize, n[1] as usize],
            x,
            r_max,
            gamma,
            free: (rho, u, p),
            body,
            cfl: 0.45,
            scheme: match self.flux {
                FluxChoice::Hll => Scheme::Hll,
                FluxChoice::Hllc => Scheme::Hllc,
            },
            second_order: true,
            limiter: Limiter::VanAlbada,
            planar: false,
            levels: if duct { 1 } else { self.levels as usize },
            sources: None,
            duct,
            start: None,
        }
    }

    /// The flow in a duct with a plane normal shock at its inlet (see
    /// [`EulerHllConfig::normal_shock`]) at the free stream's temperature `t` (K) and
    /// pressure `p` (Pa).
    fn duct(&self, ctx: &BuildCtx, t: f64, p: f64, center: Vec3) -> Result<Prepared, ParamError> {
        let mach = self.mach.si();
        if self.radius.is_some() || ctx.scene.obstacle.is_some() {
            return Err(ctx.error(
                "normal_shock",
                "a duct with a plane normal shock has no body: remove `radius` and the [obstacle]",
            ));
        }
        let (Some([a, b]), Some(r_max)) = (self.x, self.r_max) else {
            return Err(ctx.error(
                "normal_shock",
                "the duct needs its length `x = [x_min, x_max]` and its radius `r_max`",
            ));
        };
        let x = [a.si(), b.si()];
        let [nx, nr] = self.cells;
        if !(8..=100_000).contains(&nx) || !(2..=4000).contains(&nr) {
            return Err(ctx.error(
                "cells",
                format!(
                    "a duct takes [8, 100000] cells along x and [2, 4000] along r, got {:?}",
                    self.cells
                ),
            ));
        }
        if x[1].partial_cmp(&x[0]) != Some(std::cmp::Ordering::Greater) {
            return Err(ctx.error("x", format!("must increase, got {x:?}")));
        }
        let r_max = ctx.positive("r_max", r_max.si())?;
        let drop = ctx.positive("residual", self.residual.si())?;
        let setup = self.setup([nx, nr], x, r_max, no_body(), (t, p), true);
        self.finish(ctx, setup, (t, p, mach), center, drop)
    }

    /// The prepared solve of `setup`: the sources and the start taken from the coupled
    /// run, and the cache key (every input of the solution, those sources and that start).
    fn finish(
        &self,
        ctx: &BuildCtx,
        mut setup: Setup,
        (t, p, mach): (f64, f64, f64),
        center: Vec3,
        drop: f64,
    ) -> Result<Prepared, ParamError> {
        let ([nx, nr], x, r_max) = (setup.n, setup.x, setup.r_max);
        // the body enters the key through its distance and normal at every cell centre
        let mut shape = FNV_BASIS;
        for j in 0..nr {
            for i in 0..nx {
                let (cx, cr) = setup.center(i, j);
                let (d, n) = (setup.body)(cx, cr);
                shape = fnv(shape, [d, n[0], n[1]].map(f64::to_bits));
            }
        }
        let mut key = fnv(
            FNV_BASIS,
            format!(
            "euler_hll v3 {t:e} {p:e} {mach:e} {nx} {nr} {:e} {:e} {r_max:e} {:?} {drop:e} {} {:x} {}",
            x[0], x[1], setup.scheme, setup.levels, shape, setup.duct
            )
            .bytes()
            .map(u64::from),
        );
        let grid = RingGrid {
            center,
            x,
            r_max,
            n: [nx, nr],
        };
        // the particles' sources of a two-way coupled run: on this grid, and in the key
        // (a one-way field keeps its key), with the field the particles ran in as the
        // start of the solve
        if let Some(src) = ctx.particle_sources {
            if src.grid != grid || src.rate.len() != grid.cells() {
                return Err(ctx.error(
                    "cells",
                    format!(
                        "the particles' sources are on the grid {:?}, not on this field's {grid:?}: \
                         the gas of a coupled run must keep its grid between iterations",
                        src.grid
                    ),
                ));
            }
            if let Some((c, bad)) = src
                .rate
                .iter()
                .enumerate()
                .find(|(_, r)| r.iter().any(|v| !v.is_finite()))
            {
                return Err(ctx.error(
                    "",
                    format!("the particles' source in cell {c} is not finite: {bad:?}"),
                ));
            }
            key = fnv(key, src.rate.iter().flatten().map(|v| v.to_bits()));
            setup.sources = Some(std::sync::Arc::new(Sources {
                rate: src.rate.clone(),
            }));
            if let (Some(w), false) = (&src.start, setup.duct) {
                if w.len() != grid.cells() || w.iter().flatten().any(|v| !v.is_finite()) {
                    return Err(ctx.error(
                        "",
                        format!(
                            "the start of the solve has {} states for {} cells, or one that is \
                             not finite",
                            w.len(),
                            grid.cells()
                        ),
                    ));
                }
                key = fnv(key, w.iter().flatten().map(|v| v.to_bits()));
                setup.start = Some(std::sync::Arc::new(
                    w.iter()
                        .map(|q| Prim {
                            rho: q[0],
                            un: q[1],
                            ut: q[2],
                            p: q[3],
                        })
                        .collect(),
                ));
            }
        }
        let file = (ctx.case_dir.join(".dusty_cache")).join(format!("euler_{key:016x}.csv"));
        let (rho, u, _) = setup.free;
        Ok(Prepared {
            grid,
            setup,
            center,
            free: (t, p, rho, u),
            drop,
            max_iterations: self.max_iterations as usize,
            file,
        })
    }
}

impl Prepared {
    /// The tabulated field of the cached solution.
    fn field(&self, data: super::grid_io::GridData) -> Box<dyn GasField> {
        let gas = super::PerfectGas::AIR;
        // the cells' states, in the solver's order (the grid's nodes are its cell centres)
        let cells = match (&data.density, &data.pressure) {
            (Some(rho), Some(p)) => (0..rho.len())
                .map(|c| [rho[c], data.velocity[0][c], data.velocity[1][c], p[c]])
                .collect(),
            _ => Vec::new(),
        };
        Box::new(SolvedField {
            cells,
            field: GridGas::new(data, Geometry::Axisymmetric, self.center, None, gas, None),
            grid: self.grid.clone(),
            free: self.free_state(),
        })
    }

    /// The free stream's state.
    fn free_state(&self) -> GasState {
        let (t, p, _, u) = self.free;
        let (gamma, r_gas) = (air::GAMMA, air::R_AIR);
        let v = Vec3::new(u, 0.0, 0.0);
        air::perfect_gas(t, p, v, gamma, r_gas, air::PRANDTL, air::sutherland(t))
    }

    /// The free stream as a uniform field (what `dusty check` stands in for the flow).
    fn free_stream(&self) -> Box<dyn GasField> {
        Box::new(UniformGas {
            state: self.free_state(),
        })
    }

    /// The field of the cache file.
    fn cached(&self, ctx: &BuildCtx) -> Result<Box<dyn GasField>, ParamError> {
        let data = read_grid(&self.file, Geometry::Axisymmetric).map_err(|e| {
            ctx.error(
                "",
                format!("the cached field is unreadable ({e}): delete it"),
            )
        })?;
        Ok(self.field(data))
    }

    /// Solves the flow to the residual asked; checks that the grid holds the bow shock.
    fn solve(&self) -> Result<Solution, SolveFailure> {
        let clock = std::time::Instant::now();
        let sol = self.setup.solve(self.max_iterations, self.drop, &mut |p| {
            if p.iteration % 1000 == 0 {
                eprintln!(
                    "euler_hll: {} x {} cells, iteration {}, density residual {:.3e}",
                    p.n[0], p.n[1], p.iteration, p.residual
                );
            }
        });
        let last = *sol.residuals.last().unwrap_or(&f64::INFINITY);
        if !last.is_finite() {
            return Err(SolveFailure::Diverged(sol.iterations));
        }
        if last > self.drop {
            return Err(SolveFailure::NotConverged(last, sol.iterations));
        }
        // the grid must hold the bow shock: the upstream column still the free stream (a
        // duct's shock stands at its inlet)
        let [nx, nr] = self.setup.n;
        let rho = self.free.2;
        let upstream = (0..nr)
            .map(|j| j * nx)
            .filter(|&c| !sol.solid[c])
            .map(|c| (sol.w[c].rho / rho - 1.0).abs())
            .fold(0.0, f64::max);
        if upstream > 0.01 && !self.setup.duct {
            return Err(SolveFailure::ShockOutside(upstream));
        }
        let grids: Vec<String> = sol
            .levels
            .iter()
            .map(|l| format!("{} x {}: {}", l.n[0], l.n[1], l.iterations))
            .collect();
        eprintln!(
            "euler_hll: converged in {} iterations ({}), residual {last:.2e}, {:.1} s; cached in {}",
            sol.iterations,
            grids.join(", "),
            clock.elapsed().as_secs_f64(),
            self.file.display()
        );
        Ok(sol)
    }

    /// Writes the cache: the grid CSV format, and a VTK twin.
    fn write(&self, sol: &Solution) -> std::io::Result<()> {
        let [nx, nr] = self.setup.n;
        let (x, r_max) = (self.setup.x, self.setup.r_max);
        let r_gas = air::R_AIR;
        let mut csv = String::from("x,r,u,v,rho,p,T\n");
        for j in 0..nr {
            for i in 0..nx {
                let (cx, cr) = self.setup.center(i, j);
                let q = sol.w[i + nx * j];
                let _ = writeln!(
                    csv,
                    "{cx:e},{cr:e},{:e},{:e},{:e},{:e},{:e}",
                    q.un,
                    q.ut,
                    q.rho,
                    q.p,
                    q.p / (q.rho * r_gas)
                );
            }
        }
        if let Some(dir) = self.file.parent() {
            std::fs::create_dir_all(dir)?;
        }
        dusty_core::output::write_atomic(&self.file, csv.as_bytes())?;
        let (hx, hr) = ((x[1] - x[0]) / nx as f64, r_max / nr as f64);
        let col = |f: &dyn Fn(&super::euler::flux::Prim) -> f64| {
            sol.w.iter().map(f).collect::<Vec<f64>>()
        };
        let (rho, pr, tt) = (
            col(&|q| q.rho),
            col(&|q| q.p),
            col(&|q| q.p / (q.rho * r_gas)),
        );
        let solid: Vec<f64> = sol.solid.iter().map(|&s| s as u8 as f64).collect();
        let vel: Vec<Vec3> = sol.w.iter().map(|q| Vec3::new(q.un, q.ut, 0.0)).collect();
        let vtk = dusty_core::vtk::structured_points(
            "dusty euler_hll field (x, r)",
            [nx, nr, 1],
            Vec3::new(x[0] + 0.5 * hx, 0.5 * hr, 0.0),
            Vec3::new(hx, hr, 1.0),
            &[
                ("density", &rho),
                ("pressure", &pr),
                ("temperature", &tt),
                ("solid", &solid),
            ],
            &[("velocity", &vel)],
        );
        dusty_core::output::write_atomic(&self.file.with_extension("vtk"), vtk.as_bytes())
    }
}

impl SolveFailure {
    /// The error, at the key to change.
    fn error(&self, ctx: &BuildCtx, prep: &Prepared) -> ParamError {
        let (drop, x0) = (prep.drop, prep.setup.x[0]);
        let e = self.bare_error(ctx, prep, drop, x0);
        match (self, &prep.setup.sources) {
            (SolveFailure::Diverged(_) | SolveFailure::NotConverged(..), Some(_))
                if !prep.setup.duct =>
            {
                ParamError {
                    message: format!(
                        "{} (this solve carries the particles' sources of a coupled iteration: \
                         sources too noisy or too strong can keep the steady solver from \
                         settling; lower [coupling] relaxation, or lower the weight F for less \
                         noise)",
                        e.message
                    ),
                    ..e
                }
            }
            _ => e,
        }
    }

    /// The error without the coupled iteration's part.
    fn bare_error(&self, ctx: &BuildCtx, prep: &Prepared, drop: f64, x0: f64) -> ParamError {
        match *self {
            SolveFailure::Diverged(_) if prep.setup.duct => ctx.error(
                "normal_shock",
                "the particles' sources choke the duct: no subsonic state of the gas carries \
                 the free stream's fluxes with them (their heat or push is too strong for the \
                 gas); lower the loading, or lower [coupling] relaxation",
            ),
            SolveFailure::Diverged(iterations) => ctx.error(
                "cells",
                format!(
                    "the flow solution diverged after {iterations} iterations (a residual that is not finite); please report it with the case: take flux = \"hll\" or other cells meanwhile"
                ),
            ),
            SolveFailure::NotConverged(last, iterations) => ctx.error(
                "max_iterations",
                format!(
                    "the flow did not converge: residual {last:.3e} after {iterations} iterations, {drop:e} asked; raise max_iterations, coarsen `cells`, or take flux = \"hll\""
                ),
            ),
            SolveFailure::ShockOutside(upstream) => ctx.error(
                "x",
                format!(
                    "the bow shock reaches the grid's upstream end x = {x0:e} m (the density \
                     there is up to {:.2} times the free stream's): the grid does not hold the \
                     flow; start `x` further upstream (a flat-faced or blunt body holds its \
                     shock farther off than a sphere, whose standoff sets the default)",
                    1.0 + upstream
                ),
            ),
        }
    }
}

/// The solved field: the tabulated solution, the solver's cells (on which a coupled run
/// gives the particles' sources) and the free stream of the parameters, which the plan
/// of a solve gives too (so a run that solves the field and its repetition from the cache
/// take the same free stream, bit for bit, not the solution's upstream corner).
#[derive(Debug)]
struct SolvedField {
    field: GridGas,
    /// Per cell of `grid`: density, axial and radial velocity, pressure.
    cells: Vec<[f64; 4]>,
    grid: RingGrid,
    free: GasState,
}

impl GasField for SolvedField {
    fn sample(&self, points: &[Vec3], out: &mut [GasState]) {
        self.field.sample(points, out);
    }

    fn free_stream(&self) -> GasState {
        self.free
    }

    fn vorticity(&self, points: &[Vec3], out: &mut [Vec3]) {
        self.field.vorticity(points, out);
    }

    fn source_grid(&self) -> Option<RingGrid> {
        Some(self.grid.clone())
    }

    fn cell_states(&self) -> Option<Vec<[f64; 4]>> {
        (self.cells.len() == self.grid.cells()).then(|| self.cells.clone())
    }
}

/// A flow whose parameters are checked, to be solved once the whole case is.
struct Pending(Prepared);

impl std::fmt::Debug for Pending {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "euler_hll solve, cached in {}", self.0.file.display())
    }
}

impl GasSolve for Pending {
    fn free_stream(&self) -> GasState {
        self.0.free_state()
    }

    /// Solves the flow, writes it to the cache and reads it back (the field is the
    /// cached one, so a run and its repetition from the cache are the same bits).
    fn solve(self: Box<Self>, ctx: &BuildCtx) -> Result<Box<dyn GasField>, ParamError> {
        let prep = &self.0;
        let sol = prep.solve().map_err(|f| f.error(ctx, prep))?;
        prep.write(&sol).map_err(|e| {
            ctx.error(
                "",
                format!("cannot write the cache {}: {e}", prep.file.display()),
            )
        })?;
        let data = read_grid(&prep.file, Geometry::Axisymmetric).map_err(|e| ctx.error("", e))?;
        Ok(prep.field(data))
    }
}

/// The field: the cached solution where there is one, the free stream for `dusty check`,
/// else the solution, solved (and cached) when the scene has built everything else.
#[typetag::serde(name = "euler_hll")]
impl GasFieldConfig for EulerHllConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Option<Box<dyn GasField>>, ParamError> {
        self.plan(ctx)?.field(ctx)
    }

    fn takes_sources(&self) -> bool {
        true
    }

    fn plan(&self, ctx: &BuildCtx) -> Result<GasPlan, ParamError> {
        let prep = self.prepare(ctx)?;
        if prep.file.is_file() {
            return Ok(GasPlan::Ready(prep.cached(ctx)?));
        }
        if ctx.check_only {
            return Ok(GasPlan::Ready(prep.free_stream()));
        }
        Ok(GasPlan::Solve(Box::new(Pending(prep))))
    }
}
dusty_core::register_plugin!(
    GasField,
    "euler_hll",
    "the flow around the sphere solved here: axisymmetric Euler, HLL/HLLC, cached"
);
