//! `surface`: what the particles deliver to the obstacle, per band of polar angle theta
//! from the stagnation point (the paper's figures 5 to 9), written to `surface.csv`:
//!
//! `theta_lo_deg,theta_hi_deg,area,impacts,intensity,normal_velocity,energy_flux,impacts_real`
//!
//! - `area`: the band's surface (m^2), in a `sector` domain its part in the wedge
//!   (times Phi / 2 pi), so that the other columns are those of the whole body;
//! - `impacts`: computational impacts in the sampling window;
//! - `intensity`: real impacts per unit area and time over the free-stream flux
//!   N_inf = n V_inf;
//! - `normal_velocity`: mean normal impact speed (weighted by real impacts) over V_inf;
//! - `energy_flux`: kinetic energy delivered per unit area and time, sum of (1/2) m v^2
//!   over real impacts, over Q_inf = (1/2) rho_p,inf V_inf^3;
//! - `impacts_real`: real impacts (F-weighted).
//!
//! With it, `surface.vtp` (for ParaView): the body's triangulation (`Obstacle::surface_mesh`)
//! with each triangle's band values as cell data (`band_theta_deg`, `intensity`,
//! `normal_velocity`, `energy_flux`; NaN past `max_angle`).
//!
//! Sampling runs from `start` (s) to the end of the run; for a steady method
//! (`trajectories`) the weights are already rates and every hit counts. Pair collisions are counted near
//! the surface (distance d <= `near` R) and away from it (the paper's figure 8), into
//! `summary.json` as `collisions_near_surface` and `collisions_away` (computational) and
//! their `_real` twins.

use dusty_core::build::{BuildCtx, FreeStream, ParamError};
use dusty_core::output::OutputDir;
use dusty_core::plugin::{Diagnostic, DiagnosticConfig, Frame, Needs};
use dusty_core::units::{Angle, Ratio, Time};
use serde::{Deserialize, Serialize};
use serde_json::json;

fn bands() -> u32 {
    18
}
fn ninety() -> Angle {
    Angle::new(std::f64::consts::FRAC_PI_2)
}
fn zero() -> Time {
    Time::new(0.0)
}
fn near() -> Ratio {
    Ratio::new(0.02)
}

/// Config of `surface`.
///
/// ```toml
/// [[diagnostics]]
/// type = "surface"
/// bands = 18            # bands of theta from 0 to max_angle
/// max_angle = "90 deg"
/// start = "50 us"       # sampling starts here (skip the transient)
/// near = 0.02           # near-surface distance, in obstacle radii
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceConfig {
    /// Number of bands.
    #[serde(default = "bands")]
    pub bands: u32,
    /// Largest polar angle (rad).
    #[serde(default = "ninety")]
    pub max_angle: Angle,
    /// Start of sampling (s).
    #[serde(default = "zero")]
    pub start: Time,
    /// Distance from the surface, in reference lengths, below which a pair collision is
    /// "near the surface".
    #[serde(default = "near")]
    pub near: Ratio,
}

#[typetag::serde(name = "surface")]
impl DiagnosticConfig for SurfaceConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn Diagnostic>, ParamError> {
        if !(1..=10_000).contains(&self.bands) {
            return Err(ctx.error(
                "bands",
                format!("must lie in [1, 10000], got {}", self.bands),
            ));
        }
        let max = ctx.within("max_angle", self.max_angle.si(), 1e-6, std::f64::consts::PI)?;
        let free = ctx.scene.free_stream.ok_or_else(|| {
            ctx.error(
                "",
                "needs a particle stream to normalise by: give a species an `inflow`",
            )
        })?;
        if !ctx.scene.has_obstacle {
            return Err(ctx.error("", "needs an [obstacle]"));
        }
        Ok(Box::new(Surface {
            max,
            start: ctx.sampling_start("start", self.start.si())?,
            near: ctx.non_negative("near", self.near.si())?,
            free,
            sums: SurfaceSums {
                count: vec![0; self.bands as usize],
                weight: vec![0.0; self.bands as usize],
                vn: vec![0.0; self.bands as usize],
                energy: vec![0.0; self.bands as usize],
                sampled: 0.0,
                near_count: [0, 0],
                near_real: [0.0, 0.0],
            },
            areas: Vec::new(),
            mesh: None,
            share: ctx.scene.angular_fraction,
            steady: ctx.scene.steady,
        }))
    }
}
dusty_core::register_plugin!(
    Diagnostic,
    "surface",
    "surface.csv: impact intensity, normal velocity and energy flux per polar-angle band"
);

/// A triangulation (vertices, triangles) and each triangle's band.
type BandMesh = (Vec<dusty_core::Vec3>, Vec<[u32; 3]>, Vec<usize>);

/// The sums of the `surface` diagnostic, per band: impacts, real impacts (weights), sum
/// of normal impact speeds (m/s, weighted) and of kinetic energies (J, weighted); the
/// time sampled (s); pair collisions near the surface and away from it (computational
/// and real).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct SurfaceSums {
    count: Vec<u64>,
    weight: Vec<f64>,
    vn: Vec<f64>,
    energy: Vec<f64>,
    sampled: f64,
    near_count: [u64; 2],
    near_real: [f64; 2],
}

/// The `surface` diagnostic.
#[derive(Clone, Debug)]
pub struct Surface {
    max: f64,
    start: f64,
    near: f64,
    free: FreeStream,
    /// What is summed over the sampling: the state a checkpoint keeps.
    sums: SurfaceSums,
    areas: Vec<f64>,
    /// The body's triangulation and each triangle's band (`usize::MAX` past `max_angle`),
    /// from the first frame, for `surface.vtp`.
    mesh: Option<BandMesh>,
    /// The domain's part of a full turn about x (`sector`: Phi / 2 pi): the band area the
    /// particles can reach.
    share: f64,
    /// Weights are rates (a steady method): no sampling time.
    steady: bool,
}

impl Diagnostic for Surface {
    fn save_state(&self) -> serde_json::Value {
        serde_json::to_value(&self.sums).unwrap_or_default()
    }

    fn load_state(&mut self, state: &serde_json::Value) -> Result<(), String> {
        let sums: SurfaceSums =
            serde_json::from_value(state.clone()).map_err(|e| format!("bad surface state: {e}"))?;
        let n = self.sums.count.len();
        for (name, len) in [
            ("count", sums.count.len()),
            ("weight", sums.weight.len()),
            ("vn", sums.vn.len()),
            ("energy", sums.energy.len()),
        ] {
            if len != n {
                return Err(format!(
                    "bad surface state: {name} has {len} bands, the case {n}"
                ));
            }
        }
        self.sums = sums;
        Ok(())
    }

    fn needs(&self) -> Needs {
        Needs {
            pair_events: true,
            wall_events: true,
            totals: false,
        }
    }

    fn record(&mut self, frame: &Frame<'_>) {
        let Some(ob) = frame.obstacle else { return };
        let nb = self.sums.count.len();
        if self.areas.is_empty() {
            self.mesh = ob.surface_mesh().map(|(v, t)| {
                let band = t
                    .iter()
                    .map(|tri| {
                        let c = tri.iter().map(|&k| v[k as usize]).sum::<dusty_core::Vec3>() / 3.0;
                        let th = ob.polar_angle(&ob.closest_point(&c));
                        if th >= self.max {
                            usize::MAX
                        } else {
                            ((th / self.max * nb as f64) as usize).min(nb - 1)
                        }
                    })
                    .collect();
                (v, t, band)
            });
            self.areas = (0..nb)
                .map(|b| {
                    let lo = self.max * b as f64 / nb as f64;
                    ob.band_area(lo, lo + self.max / nb as f64) * self.share
                })
                .collect();
        }
        if frame.step == 0 {
            return;
        }
        let t1 = frame.time;
        let t0 = t1 - frame.dt;
        self.sums.sampled += (t1 - t0.max(self.start)).max(0.0);
        for e in &frame.log.walls {
            if e.time < self.start && !self.steady {
                continue;
            }
            let th = ob.polar_angle(&e.point);
            if th >= self.max {
                continue;
            }
            let b = ((th / self.max * nb as f64) as usize).min(nb - 1);
            self.sums.count[b] += 1;
            self.sums.weight[b] += e.weight;
            self.sums.vn[b] += e.weight * e.normal_speed;
            self.sums.energy[b] += e.weight * 0.5 * e.mass * e.speed * e.speed;
        }
        let limit = self.near * ob.reference_length();
        for e in &frame.log.pairs {
            if e.time < self.start {
                continue;
            }
            let k = usize::from(ob.signed_distance(&e.position) > limit);
            self.sums.near_count[k] += 1;
            self.sums.near_real[k] += frame.particles.weight;
        }
    }

    fn write(&self, out: &OutputDir) -> std::io::Result<()> {
        let nb = self.sums.count.len();
        let n_inf = self.free.impact_flux();
        let q_inf = self.free.energy_flux();
        let v_inf = self.free.velocity.norm();
        let t = if self.steady {
            1.0
        } else {
            self.sums.sampled.max(f64::MIN_POSITIVE)
        };
        let rows: Vec<Vec<f64>> = (0..nb)
            .map(|b| {
                let deg = self.max.to_degrees();
                let a = self.areas.get(b).copied().unwrap_or(f64::NAN);
                let w = self.sums.weight[b];
                // per unit area; a band without surface has no flux (NaN should a hit be
                // counted in one, which the band areas rule out to their accuracy)
                let per_area = |x: f64| {
                    if a > 0.0 {
                        x / (a * t)
                    } else if x == 0.0 {
                        0.0
                    } else {
                        f64::NAN
                    }
                };
                vec![
                    deg * b as f64 / nb as f64,
                    deg * (b + 1) as f64 / nb as f64,
                    a,
                    self.sums.count[b] as f64,
                    per_area(w) / n_inf,
                    if w > 0.0 {
                        self.sums.vn[b] / w / v_inf
                    } else {
                        0.0
                    },
                    per_area(self.sums.energy[b]) / q_inf,
                    w,
                ]
            })
            .collect();
        out.write_csv(
            "surface.csv",
            "theta_lo_deg,theta_hi_deg,area,impacts,intensity,normal_velocity,energy_flux,impacts_real",
            &rows,
        )?;
        if let Some((v, t, band)) = &self.mesh {
            // per triangle: its band's values (NaN past max_angle)
            let col = |k: usize| -> Vec<f64> {
                band.iter()
                    .map(|&b| rows.get(b).map_or(f64::NAN, |r| r[k]))
                    .collect()
            };
            let (theta, intensity, vn, q) = (col(0), col(4), col(5), col(6));
            let theta: Vec<f64> = theta
                .iter()
                .zip(band)
                .map(|(lo, &b)| {
                    if b == usize::MAX {
                        f64::NAN
                    } else {
                        lo + 0.5 * self.max.to_degrees() / nb as f64
                    }
                })
                .collect();
            fn arr<'a>(name: &'a str, values: &'a [f64]) -> dusty_core::vtk::Array<'a> {
                dusty_core::vtk::Array {
                    name,
                    components: 1,
                    values,
                }
            }
            let text = dusty_core::vtk::polydata(
                v,
                Some(t),
                &[],
                &[
                    arr("band_theta_deg", &theta),
                    arr("intensity", &intensity),
                    arr("normal_velocity", &vn),
                    arr("energy_flux", &q),
                ],
            );
            out.write("surface.vtp", text.as_bytes())?;
        }
        Ok(())
    }

    fn summary(&self, s: &mut serde_json::Map<String, serde_json::Value>) {
        s.insert(
            "collisions_near_surface".into(),
            json!(self.sums.near_count[0]),
        );
        s.insert("collisions_away".into(), json!(self.sums.near_count[1]));
        s.insert(
            "collisions_near_surface_real".into(),
            json!(self.sums.near_real[0]),
        );
        s.insert("collisions_away_real".into(), json!(self.sums.near_real[1]));
        s.insert("surface_sampled_time".into(), json!(self.sums.sampled));
        s.insert(
            "surface_impacts".into(),
            json!(self.sums.count.iter().sum::<u64>()),
        );
    }
}
