//! `grid`: a gas field tabulated on a rectilinear grid, read from a CSV or legacy VTK file
//! (any CFD code's output, exported), 3-D or axisymmetric about the x axis.
//!
//! Between nodes the field is interpolated trilinearly (bilinearly in x-r): with
//! f_a in [0, 1] the fraction of the cell along axis a, a quantity q is
//! q = sum over the cell's corners of q_corner prod_a (f_a or 1 - f_a), so a field that
//! is linear in each coordinate is reproduced exactly and a smooth one to second order in
//! the spacing. Points outside the grid take the value at the nearest point of its box
//! (coordinates clamped), so the field is continuous everywhere.
//!
//! Interpolated are the temperature T, the velocity, and the pressure p and density rho
//! where the file gives them; with one of the two missing it follows from p = rho R T.
//! The sound speed is sqrt(gamma R T), the viscosity Sutherland's law of T unless
//! `viscosity` is given, the conductivity mu c_p / Pr. In an axisymmetric field a point
//! (x, y, z) relative to `center` has r = sqrt(y^2 + z^2) and velocity
//! (u, v y / r, v z / r), v radial. Vorticity (for particle spin) is the curl of the
//! interpolated velocity by central differences over a quarter of the smallest spacing.
//!
//! The free stream (inflow velocity defaults, normalisations) is the field at
//! `free_stream` if given, otherwise at the grid's upstream corner: (x_min, y_min, z_min)
//! in 3-D, (x_min, r_max) when axisymmetric.

use super::grid_io::{Geometry, GridData, read_grid};
use super::{default_gamma, default_gas_constant, default_prandtl};
use dusty_core::Vec3;
use dusty_core::air;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{GasField, GasFieldConfig, GasState};
use dusty_core::units::{Length, Ratio, SpecificHeat, Viscosity};
use serde::{Deserialize, Serialize};

/// The `geometry` key of `grid`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum GridGeometry {
    /// Nodes at (x, y, z).
    #[default]
    #[serde(rename = "3d")]
    ThreeD,
    /// Nodes at (x, r), symmetric about the x axis through `center`.
    #[serde(rename = "axisymmetric")]
    Axisymmetric,
}

/// Config of gas `grid`.
///
/// ```toml
/// [gas]
/// type = "grid"
/// file = "flow.csv"            # or .vtk; relative to the case file
/// geometry = "axisymmetric"    # columns x, r, T, u, v and rho and/or p
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridGasConfig {
    /// The field file, `.csv` or `.vtk` (ASCII legacy), in SI units.
    pub file: String,
    /// `"3d"` (default) or `"axisymmetric"`.
    #[serde(default)]
    pub geometry: GridGeometry,
    /// Where the file's origin lies (m); the axis of an axisymmetric field runs along x
    /// through it.
    #[serde(default)]
    pub center: [Length; 3],
    /// The point (m) whose state is the free stream; default the upstream corner.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub free_stream: Option<[Length; 3]>,
    /// Dynamic viscosity (Pa s), constant; default Sutherland's law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscosity: Option<Viscosity>,
    /// Ratio of specific heats.
    #[serde(default = "default_gamma")]
    pub gamma: Ratio,
    /// Specific gas constant (J/(kg K)).
    #[serde(default = "default_gas_constant")]
    pub gas_constant: SpecificHeat,
    /// Prandtl number.
    #[serde(default = "default_prandtl")]
    pub prandtl: Ratio,
}

#[typetag::serde(name = "grid")]
impl GasFieldConfig for GridGasConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Option<Box<dyn GasField>>, ParamError> {
        let gas = super::gas_constants(ctx, self.gamma, self.gas_constant, self.prandtl)?;
        let mu = match self.viscosity {
            Some(m) => Some(ctx.positive("viscosity", m.si())?),
            None => None,
        };
        let geometry = match self.geometry {
            GridGeometry::ThreeD => Geometry::ThreeD,
            GridGeometry::Axisymmetric => Geometry::Axisymmetric,
        };
        let path = ctx.case_dir.join(&self.file);
        let data = read_grid(&path, geometry).map_err(|e| ctx.error("file", e))?;
        let center = Vec3::from_fn(|k, _| self.center[k].si());
        let free = self.free_stream.map(|p| Vec3::from_fn(|k, _| p[k].si()));
        Ok(Some(Box::new(GridGas::new(
            data, geometry, center, free, gas, mu,
        ))))
    }
}
dusty_core::register_plugin!(
    GasField,
    "grid",
    "a tabulated field (CSV or legacy VTK; 3-D or axisymmetric x-r), trilinear"
);

/// One axis of the grid: node coordinates, and a direct index when evenly spaced.
#[derive(Clone, Debug)]
struct Axis {
    c: Vec<f64>,
    /// (first node, 1 / spacing) when the spacing is even to 1e-12.
    even: Option<(f64, f64)>,
}

impl Axis {
    fn new(c: Vec<f64>) -> Self {
        let even = (c.len() > 1).then(|| {
            let h = (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64;
            let ok = c
                .iter()
                .enumerate()
                .all(|(i, x)| (x - (c[0] + i as f64 * h)).abs() <= 1e-12 * h.abs().max(x.abs()));
            ok.then_some((c[0], 1.0 / h))
        });
        Self {
            c,
            even: even.flatten(),
        }
    }

    /// The cell of `x` (clamped to the axis): lower node, upper node, fraction.
    #[inline]
    fn locate(&self, x: f64) -> (usize, usize, f64) {
        let n = self.c.len();
        if n == 1 {
            return (0, 0, 0.0);
        }
        let x = x.clamp(self.c[0], self.c[n - 1]);
        let i = match self.even {
            Some((x0, inv)) => (((x - x0) * inv) as usize).min(n - 2),
            None => self.c.partition_point(|&c| c <= x).clamp(1, n - 1) - 1,
        };
        let f = ((x - self.c[i]) / (self.c[i + 1] - self.c[i])).clamp(0.0, 1.0);
        (i, i + 1, f)
    }

    fn min_spacing(&self) -> f64 {
        self.c
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min)
    }
}

/// A gas field tabulated on a rectilinear grid; see the module doc.
#[derive(Clone, Debug)]
pub struct GridGas {
    geometry: Geometry,
    center: Vec3,
    axes: [Axis; 3],
    data: GridData,
    gamma: f64,
    r: f64,
    prandtl: f64,
    viscosity: Option<f64>,
    /// Central-difference steps for the vorticity along x, y, z (m).
    steps: [f64; 3],
    free: GasState,
}

impl GridGas {
    /// The field of `data` with its origin at `center` (m); the free stream is read at
    /// `free_stream` (m) or at the upstream corner. A perfect gas of constants `gas`, and a
    /// constant viscosity (Pa s) instead of Sutherland's law.
    pub fn new(
        data: GridData,
        geometry: Geometry,
        center: Vec3,
        free_stream: Option<Vec3>,
        gas: super::PerfectGas,
        viscosity: Option<f64>,
    ) -> Self {
        let super::PerfectGas { gamma, r, prandtl } = gas;
        let axes: [Axis; 3] = std::array::from_fn(|a| Axis::new(data.coords[a].clone()));
        let h: [f64; 3] = std::array::from_fn(|a| 0.25 * axes[a].min_spacing());
        let steps = match geometry {
            Geometry::ThreeD => h,
            Geometry::Axisymmetric => [h[0], h[1], h[1]],
        }
        .map(|s| if s.is_finite() { s } else { f64::INFINITY });
        let mut field = Self {
            geometry,
            center,
            axes,
            data,
            gamma,
            r,
            prandtl,
            viscosity,
            steps,
            free: GasState::default(),
        };
        let corner = free_stream.unwrap_or_else(|| {
            let c = &field.data.coords;
            let last = |a: usize| c[a][c[a].len() - 1];
            center
                + match geometry {
                    Geometry::ThreeD => Vec3::new(c[0][0], c[1][0], c[2][0]),
                    Geometry::Axisymmetric => Vec3::new(c[0][0], last(1), 0.0),
                }
        });
        field.free = field.at(&corner);
        field
    }

    /// The grid coordinates of a point, and the unit radial direction (axisymmetric).
    #[inline]
    fn local(&self, p: &Vec3) -> ([f64; 3], Vec3) {
        let q = p - self.center;
        match self.geometry {
            Geometry::ThreeD => ([q.x, q.y, q.z], Vec3::zeros()),
            Geometry::Axisymmetric => {
                let r = (q.y * q.y + q.z * q.z).sqrt();
                let er = if r > 0.0 {
                    Vec3::new(0.0, q.y / r, q.z / r)
                } else {
                    Vec3::zeros()
                };
                ([q.x, r, 0.0], er)
            }
        }
    }

    /// The trilinear corner weights and node indices at grid coordinates `x`.
    #[inline]
    fn corners(&self, x: &[f64; 3]) -> [(usize, f64); 8] {
        let cell = [
            self.axes[0].locate(x[0]),
            self.axes[1].locate(x[1]),
            self.axes[2].locate(x[2]),
        ];
        let (nx, ny) = (self.axes[0].c.len(), self.axes[1].c.len());
        std::array::from_fn(|k| {
            let pick = |a: usize| {
                let (lo, hi, f) = cell[a];
                if k >> a & 1 == 1 {
                    (hi, f)
                } else {
                    (lo, 1.0 - f)
                }
            };
            let ((i, wi), (j, wj), (l, wl)) = (pick(0), pick(1), pick(2));
            (i + nx * (j + ny * l), wi * wj * wl)
        })
    }

    #[inline]
    fn interp(values: &[f64], corners: &[(usize, f64); 8]) -> f64 {
        corners.iter().map(|&(n, w)| w * values[n]).sum()
    }

    /// The interpolated velocity at a point (m/s).
    fn velocity_at(&self, p: &Vec3) -> Vec3 {
        let (x, er) = self.local(p);
        let c = self.corners(&x);
        let v = &self.data.velocity;
        let (u0, u1) = (Self::interp(&v[0], &c), Self::interp(&v[1], &c));
        match self.geometry {
            Geometry::ThreeD => Vec3::new(u0, u1, Self::interp(&v[2], &c)),
            Geometry::Axisymmetric => Vec3::new(u0, 0.0, 0.0) + u1 * er,
        }
    }

    /// The gas state at one point.
    pub fn at(&self, p: &Vec3) -> GasState {
        let (x, er) = self.local(p);
        let c = self.corners(&x);
        let d = &self.data;
        let t = Self::interp(&d.temperature, &c);
        let rho = d.density.as_ref().map(|v| Self::interp(v, &c));
        let pres = match &d.pressure {
            Some(v) => Self::interp(v, &c),
            None => rho.unwrap_or_default() * self.r * t,
        };
        let (u0, u1) = (
            Self::interp(&d.velocity[0], &c),
            Self::interp(&d.velocity[1], &c),
        );
        let u = match self.geometry {
            Geometry::ThreeD => Vec3::new(u0, u1, Self::interp(&d.velocity[2], &c)),
            Geometry::Axisymmetric => Vec3::new(u0, 0.0, 0.0) + u1 * er,
        };
        let mu = self.viscosity.unwrap_or_else(|| air::sutherland(t));
        let mut s = air::perfect_gas(t, pres, u, self.gamma, self.r, self.prandtl, mu);
        if let Some(rho) = rho {
            s.density = rho;
        }
        s
    }
}

impl GasField for GridGas {
    fn sample(&self, points: &[Vec3], out: &mut [GasState]) {
        for (p, o) in points.iter().zip(out.iter_mut()) {
            *o = self.at(p);
        }
    }

    fn free_stream(&self) -> GasState {
        self.free
    }

    fn vorticity(&self, points: &[Vec3], out: &mut [Vec3]) {
        for (p, o) in points.iter().zip(out.iter_mut()) {
            // d u_i / d x_j by central differences; an axis of one node has none
            let mut grad = [[0.0; 3]; 3];
            for (j, row) in grad.iter_mut().enumerate() {
                let h = self.steps[j];
                if !h.is_finite() {
                    continue;
                }
                let mut e = Vec3::zeros();
                e[j] = h;
                let d = (self.velocity_at(&(p + e)) - self.velocity_at(&(p - e))) / (2.0 * h);
                *row = [d.x, d.y, d.z];
            }
            // grad[j][i] = d u_i / d x_j
            *o = Vec3::new(
                grad[1][2] - grad[2][1],
                grad[2][0] - grad[0][2],
                grad[0][1] - grad[1][0],
            );
        }
    }
}
