//! `concentration`: the time-averaged number density of real particles on a grid of
//! cells, written to `concentration.csv` and `concentration.vtk` (legacy ASCII structured
//! points at the cell centres, for ParaView; rings as the (x, r) plane with r along y):
//!
//! `x,y,z,fluid_fraction,number_density,volume_fraction,mass_density,relative` (3-D) or
//! `x,r,...` (axisymmetric about the x axis through `center`), one row per cell centre:
//!
//! - `fluid_fraction`: the part of the cell outside the obstacle (`Obstacle::fluid_fraction`;
//!   for rings, 6 x 6 sub-points of the section weighted by r), so cells cut by the body are
//!   not diluted;
//! - in a `sector` domain a ring holds the domain's part of a turn (Phi / 2 pi) of its
//!   volume; a 3-D grid there reads 0 in cells outside the wedge;
//! - `number_density` n = sum over steps and particles in the cell of F dt, over
//!   (V_cell fluid_fraction T) with T the sampled time (1/m^3); for a steady method
//!   (`trajectories`) F is a rate (1/s), the sum is the number resident, and T = 1;
//! - `volume_fraction`: the same with F times the particle volume pi d^3 / 6;
//! - `mass_density`: with F times the particle mass (kg/m^3 of mixture);
//! - `relative`: n / n_inf of the free stream (NaN without an inflow).
//!
//! Particles are binned at the end of each step; sampling starts at `start` (s). A cell
//! wholly inside the body has fluid fraction 0 and densities 0. The summary gets
//! `concentration_sampled_time` and the real particles binned outside the grid,
//! `concentration_outside`, averaged like the cells.

use dusty_core::Vec3;
use dusty_core::build::{BuildCtx, FreeStream, ParamError};
use dusty_core::error::StateError;
use dusty_core::output::OutputDir;
use dusty_core::plugin::{Diagnostic, DiagnosticConfig, Frame, Needs, Obstacle};
use dusty_core::units::{Length, Time};
use serde::{Deserialize, Serialize};
use serde_json::json;

fn default_start() -> Time {
    Time::new(0.0)
}

/// The `geometry` key of `concentration`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum CellGeometry {
    /// Box cells over `min` to `max`.
    #[default]
    #[serde(rename = "3d")]
    ThreeD,
    /// Rings about the x axis through `center`: x over `x_range`, r from 0 to `r_max`.
    #[serde(rename = "axisymmetric")]
    Axisymmetric,
}

/// Config of `concentration`.
///
/// ```toml
/// [[diagnostics]]
/// type = "concentration"
/// geometry = "axisymmetric"   # or "3d" (default)
/// cells = [120, 60]           # x, r (3-D: x, y, z)
/// start = "50 us"
/// # 3-D: min, max (default the domain's box); axisymmetric: x_range, r_max, center
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConcentrationConfig {
    /// `"3d"` (default) or `"axisymmetric"`.
    #[serde(default)]
    pub geometry: CellGeometry,
    /// Cells along each axis: `[nx, ny, nz]`, or `[nx, nr]` when axisymmetric.
    pub cells: Vec<u32>,
    /// Start of sampling (s).
    #[serde(default = "default_start")]
    pub start: Time,
    /// 3-D: lower corner of the grid (m); default the domain's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<[Length; 3]>,
    /// 3-D: upper corner of the grid (m); default the domain's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<[Length; 3]>,
    /// Axisymmetric: x extent (m); default the domain's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_range: Option<[Length; 2]>,
    /// Axisymmetric: outer radius (m); default the largest that stays in the domain.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_max: Option<Length>,
    /// Axisymmetric: a point of the axis (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<[Length; 3]>,
}

fn vec3(v: &[Length; 3]) -> Vec3 {
    Vec3::from_fn(|k, _| v[k].si())
}

#[typetag::serde(name = "concentration")]
impl DiagnosticConfig for ConcentrationConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn Diagnostic>, ParamError> {
        let axes = match self.geometry {
            CellGeometry::ThreeD => 3,
            CellGeometry::Axisymmetric => 2,
        };
        if self.cells.len() != axes {
            return Err(ctx.error(
                "cells",
                format!(
                    "give {axes} counts ({}), got {}",
                    if axes == 3 { "x, y, z" } else { "x, r" },
                    self.cells.len()
                ),
            ));
        }
        let total: u64 = self.cells.iter().map(|&c| c as u64).product();
        if self.cells.contains(&0) || total > 50_000_000 {
            return Err(ctx.error(
                "cells",
                format!(
                    "each count must be positive and the grid at most 5e7 cells, got {:?}",
                    self.cells
                ),
            ));
        }
        let bounds = ctx.scene.bounds;
        let need_bounds = |key: &str| {
            bounds.ok_or_else(|| ctx.error(key, "missing: the domain has no box to default to"))
        };
        let (lo, hi, center) = match self.geometry {
            CellGeometry::ThreeD => {
                for (key, given) in [
                    ("x_range", self.x_range.is_some()),
                    ("r_max", self.r_max.is_some()),
                    ("center", self.center.is_some()),
                ] {
                    if given {
                        return Err(ctx.error(key, "only for geometry = \"axisymmetric\"; a 3-D grid takes `min` and `max`"));
                    }
                }
                let lo = match &self.min {
                    Some(m) => vec3(m),
                    None => need_bounds("min")?.min,
                };
                let hi = match &self.max {
                    Some(m) => vec3(m),
                    None => need_bounds("max")?.max,
                };
                (lo, hi, Vec3::zeros())
            }
            CellGeometry::Axisymmetric => {
                for (key, given) in [("min", self.min.is_some()), ("max", self.max.is_some())] {
                    if given {
                        return Err(ctx.error(key, "only for geometry = \"3d\"; an axisymmetric grid takes `x_range`, `r_max` and `center`"));
                    }
                }
                let c = self.center.as_ref().map_or(Vec3::zeros(), vec3);
                let (x0, x1) = match &self.x_range {
                    Some([a, b]) => (a.si(), b.si()),
                    None => {
                        let b = need_bounds("x_range")?;
                        (b.min.x, b.max.x)
                    }
                };
                let r = match self.r_max {
                    Some(r) => ctx.positive("r_max", r.si())?,
                    None => {
                        let b = need_bounds("r_max")?;
                        if ctx.scene.angular_fraction < 1.0 {
                            // a sector about the x axis: its radius
                            b.max.y - c.y
                        } else {
                            (c.y - b.min.y)
                                .min(b.max.y - c.y)
                                .min(c.z - b.min.z)
                                .min(b.max.z - c.z)
                        }
                    }
                };
                (Vec3::new(x0, 0.0, 0.0), Vec3::new(x1, r, 1.0), c)
            }
        };
        for k in 0..axes {
            if hi[k] <= lo[k] || !lo[k].is_finite() || !hi[k].is_finite() {
                let key = match self.geometry {
                    CellGeometry::ThreeD => "max",
                    CellGeometry::Axisymmetric => {
                        if k == 0 {
                            "x_range"
                        } else {
                            "r_max"
                        }
                    }
                };
                return Err(ctx.error(
                    key,
                    format!(
                        "the grid must have a positive extent along {}",
                        ["x", "y or r", "z"][k]
                    ),
                ));
            }
        }
        let n: [usize; 3] = std::array::from_fn(|k| self.cells.get(k).map_or(1, |&c| c as usize));
        let cells = n.iter().product();
        Ok(Box::new(Concentration {
            axisymmetric: self.geometry == CellGeometry::Axisymmetric,
            share: ctx.scene.angular_fraction,
            lo,
            hi,
            center,
            n,
            start: ctx.sampling_start("start", self.start.si())?,
            free: ctx.scene.free_stream,
            steady: ctx.scene.steady,
            sums: ConcentrationSums {
                number: vec![0.0; cells],
                volume: vec![0.0; cells],
                mass: vec![0.0; cells],
                outside: 0.0,
                sampled: 0.0,
            },
            fluid: Vec::new(),
        }))
    }
}
dusty_core::register_plugin!(
    Diagnostic,
    "concentration",
    "concentration.csv (and .vtk): time-averaged particle number density on a 3-D or x-r grid"
);

/// The `concentration` diagnostic.
#[derive(Clone, Debug)]
pub struct Concentration {
    axisymmetric: bool,
    /// The domain's part of a full turn about x: a ring of a `sector` run holds that part
    /// of its volume.
    share: f64,
    /// Grid corners: (x, y, z), or (x, 0, -) to (x, r_max, -) when axisymmetric (m).
    lo: Vec3,
    hi: Vec3,
    center: Vec3,
    n: [usize; 3],
    start: f64,
    free: Option<FreeStream>,
    steady: bool,
    /// What is summed over the sampling: the state a checkpoint keeps.
    sums: ConcentrationSums,
    /// Fluid fraction per cell, at the first frame.
    fluid: Vec<f64>,
}

/// The sums of the `concentration` diagnostic: F dt, F dt V_p (m^3 s) and F dt m (kg s)
/// per cell, F dt of the particles outside the grid, and the time sampled (s).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct ConcentrationSums {
    number: Vec<f64>,
    volume: Vec<f64>,
    mass: Vec<f64>,
    outside: f64,
    sampled: f64,
}

impl Concentration {
    /// Grid coordinates of a point: (x, y, z), or (x, r, 0).
    #[inline]
    fn coords(&self, p: &Vec3) -> Vec3 {
        if self.axisymmetric {
            let q = p - self.center;
            Vec3::new(p.x, (q.y * q.y + q.z * q.z).sqrt(), 0.5)
        } else {
            *p
        }
    }

    /// The cell holding grid coordinates `c`, if any.
    #[inline]
    fn cell(&self, c: &Vec3) -> Option<usize> {
        let mut idx = [0usize; 3];
        for k in 0..3 {
            let f = (c[k] - self.lo[k]) / (self.hi[k] - self.lo[k]);
            if !(0.0..1.0).contains(&f) {
                return None;
            }
            idx[k] = ((f * self.n[k] as f64) as usize).min(self.n[k] - 1);
        }
        Some(idx[0] + self.n[0] * (idx[1] + self.n[1] * idx[2]))
    }

    /// The centre of cell (i, j, k) in grid coordinates, and its volume (m^3).
    fn cell_geometry(&self, i: usize, j: usize, k: usize) -> (Vec3, f64) {
        let h = Vec3::from_fn(|a, _| (self.hi[a] - self.lo[a]) / self.n[a] as f64);
        let c = self.lo
            + Vec3::new(
                (i as f64 + 0.5) * h.x,
                (j as f64 + 0.5) * h.y,
                (k as f64 + 0.5) * h.z,
            );
        let v = if self.axisymmetric {
            // a ring from r_j to r_j + h_r
            let full = std::f64::consts::PI
                * h.x
                * ((c.y + 0.5 * h.y).powi(2) - (c.y - 0.5 * h.y).powi(2));
            full * self.share
        } else {
            h.x * h.y * h.z
        };
        (c, v)
    }

    /// The point of space at grid coordinates `c` (axisymmetric: in the plane z = centre).
    fn point(&self, c: &Vec3) -> Vec3 {
        if self.axisymmetric {
            Vec3::new(c.x, self.center.y + c.y, self.center.z)
        } else {
            *c
        }
    }

    /// Fluid fractions: 1 or 0 by the centre where the surface is farther than the cell's
    /// half diagonal, otherwise from 4 x 4 (x 4) sub-points (weighted by r in x-r).
    fn fluid_fractions(&self, ob: Option<&dyn Obstacle>) -> Vec<f64> {
        let cells = self.n.iter().product();
        let Some(ob) = ob else {
            return vec![1.0; cells];
        };
        let h = Vec3::from_fn(|a, _| (self.hi[a] - self.lo[a]) / self.n[a] as f64);
        let mut out = Vec::with_capacity(cells);
        for k in 0..self.n[2] {
            for j in 0..self.n[1] {
                for i in 0..self.n[0] {
                    let (c, _) = self.cell_geometry(i, j, k);
                    out.push(if self.axisymmetric {
                        self.ring_fluid_fraction(ob, &c, &h)
                    } else {
                        ob.fluid_fraction(&dusty_core::math::Aabb::new(c - 0.5 * h, c + 0.5 * h))
                    });
                }
            }
        }
        out
    }

    /// The fluid fraction of the ring whose x-r section has centre `c` and sides `h`: by
    /// the centre where the surface is farther than the half diagonal, else from 6 x 6
    /// sub-points of the section weighted by r (the body is taken symmetric about the
    /// axis: the section is read in the plane z = centre).
    fn ring_fluid_fraction(&self, ob: &dyn Obstacle, c: &Vec3, h: &Vec3) -> f64 {
        let d = ob.signed_distance(&self.point(c));
        if d.abs() > 0.5 * (h.x * h.x + h.y * h.y).sqrt() {
            return if d > 0.0 { 1.0 } else { 0.0 };
        }
        const SUB: usize = 6;
        let off = |m: usize, w: f64| ((m as f64 + 0.5) / SUB as f64 - 0.5) * w;
        let (mut fluid, mut all) = (0.0, 0.0);
        for a in 0..SUB {
            for b in 0..SUB {
                let q = c + Vec3::new(off(a, h.x), off(b, h.y), 0.0);
                all += q.y;
                if ob.signed_distance(&self.point(&q)) > 0.0 {
                    fluid += q.y;
                }
            }
        }
        fluid / all
    }
}

impl Diagnostic for Concentration {
    fn save_state(&self) -> serde_json::Value {
        serde_json::to_value(&self.sums).unwrap_or_default()
    }

    fn load_state(&mut self, state: &serde_json::Value) -> Result<(), StateError> {
        let sums: ConcentrationSums = serde_json::from_value(state.clone())
            .map_err(|e| StateError::new("concentration", e.to_string()))?;
        let n = self.sums.number.len();
        for (name, len) in [
            ("number", sums.number.len()),
            ("volume", sums.volume.len()),
            ("mass", sums.mass.len()),
        ] {
            if len != n {
                return Err(StateError::new(
                    "concentration",
                    format!("{name} has {len} cells, the case {n}"),
                ));
            }
        }
        self.sums = sums;
        Ok(())
    }

    fn needs(&self) -> Needs {
        Needs::default()
    }

    fn record(&mut self, frame: &Frame<'_>) {
        if self.fluid.is_empty() {
            self.fluid = self.fluid_fractions(frame.obstacle);
        }
        if frame.step == 0 {
            return;
        }
        let t1 = frame.time;
        let dt = if self.steady {
            frame.dt
        } else {
            (t1 - (t1 - frame.dt).max(self.start)).max(0.0)
        };
        if dt <= 0.0 {
            return;
        }
        self.sums.sampled += dt;
        let p = frame.particles;
        let w = p.weight * dt;
        for (pos, &s) in p.pos.iter().zip(&p.species) {
            let sp = frame.species.get(s);
            match self.cell(&self.coords(pos)) {
                Some(c) => {
                    self.sums.number[c] += w;
                    self.sums.volume[c] += w * std::f64::consts::PI / 6.0 * sp.diameter.powi(3);
                    self.sums.mass[c] += w * sp.mass;
                }
                None => self.sums.outside += w,
            }
        }
    }

    fn write(&self, out: &OutputDir) -> std::io::Result<()> {
        let t = if self.steady {
            1.0
        } else {
            self.sums.sampled.max(f64::MIN_POSITIVE)
        };
        let n_inf = self.free.map_or(f64::NAN, |f| f.number_density);
        let mut rows = Vec::with_capacity(self.sums.number.len());
        let mut c = 0;
        for k in 0..self.n[2] {
            for j in 0..self.n[1] {
                for i in 0..self.n[0] {
                    let (x, v) = self.cell_geometry(i, j, k);
                    let f = self.fluid.get(c).copied().unwrap_or(1.0);
                    let vol = v * f * t;
                    let per = |s: f64| if f > 0.0 { s / vol } else { 0.0 };
                    let n = per(self.sums.number[c]);
                    let mut row = if self.axisymmetric {
                        vec![x.x, x.y]
                    } else {
                        vec![x.x, x.y, x.z]
                    };
                    row.extend([
                        f,
                        n,
                        per(self.sums.volume[c]),
                        per(self.sums.mass[c]),
                        n / n_inf,
                    ]);
                    rows.push(row);
                    c += 1;
                }
            }
        }
        let coords = if self.axisymmetric { "x,r" } else { "x,y,z" };
        out.write_csv(
            "concentration.csv",
            &format!(
                "{coords},fluid_fraction,number_density,volume_fraction,mass_density,relative"
            ),
            &rows,
        )?;
        // the VTK grid: cell centres as points; rings in the (x, r) plane, r along y
        let h = Vec3::from_fn(|a, _| (self.hi[a] - self.lo[a]) / self.n[a] as f64);
        let (o, spacing) = if self.axisymmetric {
            (
                Vec3::new(self.lo.x + 0.5 * h.x, self.lo.y + 0.5 * h.y, 0.0),
                Vec3::new(h.x, h.y, 1.0),
            )
        } else {
            (self.lo + 0.5 * h, h)
        };
        let base = if self.axisymmetric { 2 } else { 3 };
        let cols: Vec<(&str, Vec<f64>)> = [
            "fluid_fraction",
            "number_density",
            "volume_fraction",
            "mass_density",
            "relative",
        ]
        .iter()
        .enumerate()
        .map(|(k, name)| (*name, rows.iter().map(|r| r[base + k]).collect()))
        .collect();
        let scalars: Vec<(&str, &[f64])> = cols.iter().map(|(n, v)| (*n, v.as_slice())).collect();
        let text = dusty_core::vtk::structured_points(
            "dusty concentration",
            self.n,
            o,
            spacing,
            &scalars,
            &[],
        );
        out.write("concentration.vtk", text.as_bytes())?;
        Ok(())
    }

    fn summary(&self, s: &mut serde_json::Map<String, serde_json::Value>) {
        let t = if self.steady {
            1.0
        } else {
            self.sums.sampled.max(f64::MIN_POSITIVE)
        };
        s.insert(
            "concentration_sampled_time".into(),
            json!(self.sums.sampled),
        );
        s.insert("concentration_outside".into(), json!(self.sums.outside / t));
    }
}
