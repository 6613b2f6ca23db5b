//! `surface`: what the particles deliver to the obstacle, per band of polar angle theta
//! from the stagnation point (the paper's figures 5 to 9), written to `surface.csv`:
//!
//! `theta_lo_deg,theta_hi_deg,area,impacts,intensity,normal_velocity,energy_flux,impacts_real,`
//! `impacts_first,intensity_first,normal_velocity_first,energy_flux_first,`
//! `impacts_repeat,intensity_repeat,normal_velocity_repeat,energy_flux_repeat`
//!
//! - `area`: the band's surface (m^2), in a `sector` domain its part in the wedge
//!   (times Phi / 2 pi), so that the other columns are those of the whole body;
//! - `impacts`: computational impacts in the sampling window;
//! - `intensity`: real impacts per unit area and time over the free-stream flux
//!   N_inf = n V_inf;
//! - `normal_velocity`: mean normal impact speed (weighted by real impacts) over V_inf;
//! - `energy_flux`: kinetic energy delivered per unit area and time, sum of (1/2) m v^2
//!   over real impacts, over Q_inf = (1/2) rho_p,inf V_inf^3;
//! - `impacts_real`: real impacts (F-weighted);
//! - the same four (`impacts`, `intensity`, `normal_velocity`, `energy_flux`) over the
//!   *first* impacts only (a particle's first hit on the body since the start of the run,
//!   whether or not that was inside the sampling window) and over the *repeat* impacts
//!   (every later hit of the same particle: reflected particles knocked back into the wall
//!   by collisions, or returning of their own). First plus repeat is the total; the
//!   normal velocity of each is its own impact-weighted mean. In a collisionless run
//!   without repeat hits the first columns equal the totals; the screening effect of
//!   the paper lowers the first impacts, while collisions raise the repeat ones.
//!
//! With it, `surface.vtp` (for ParaView): the body's triangulation (`Obstacle::surface_mesh`)
//! with each triangle's band values as cell data (`band_theta_deg`, `intensity`,
//! `normal_velocity`, `energy_flux`, `intensity_first`, `intensity_repeat`; NaN past
//! `max_angle`).
//!
//! Sampling runs from `start` (s) to the end of the run; for a steady method
//! (`trajectories`) the weights are already rates and every hit counts. Pair collisions are counted near
//! the surface (distance d <= `near` R) and away from it (the paper's figure 8), into
//! `summary.json` as `collisions_near_surface` and `collisions_away` (computational) and
//! their `_real` twins.

use dusty_core::build::{BuildCtx, FreeStream, ParamError};
use dusty_core::error::StateError;
use dusty_core::output::OutputDir;
use dusty_core::plugin::{Diagnostic, DiagnosticConfig, Frame, Needs};
use dusty_core::units::{Angle, Ratio, Time};
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::collections::HashSet;

fn bands() -> u32 {
    18
}
fn ninety() -> Angle {
    Angle::new(std::f64::consts::FRAC_PI_2)
}
fn default_start() -> Time {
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
    #[serde(default = "default_start")]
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
                first: BandSums::new(self.bands as usize),
                repeat: BandSums::new(self.bands as usize),
                sampled: 0.0,
                near_count: [0, 0],
                near_real: [0.0, 0.0],
                hit: Vec::new(),
                blocks: vec![vec![0; self.bands as usize]; BLOCKS],
                near_blocks: vec![[0; 2]; BLOCKS],
            },
            hit: HashSet::new(),
            end: ctx.scene.dt * ctx.scene.steps as f64,
            dt: ctx.scene.dt,
            steps: ctx.scene.steps,
            finished: false,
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
/// of normal impact speeds (m/s, weighted) and of kinetic energies (J, weighted), of all
/// impacts, of first impacts and of repeat impacts; the time sampled (s); pair collisions near the
/// surface and away from it (computational and real); the ids of the particles in the
/// store that have hit the body (sorted in a checkpoint).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct SurfaceSums {
    count: Vec<u64>,
    weight: Vec<f64>,
    vn: Vec<f64>,
    energy: Vec<f64>,
    first: BandSums,
    repeat: BandSums,
    sampled: f64,
    near_count: [u64; 2],
    near_real: [f64; 2],
    hit: Vec<u64>,
    /// Impacts per band in each of the [`BLOCKS`] equal parts of the window.
    blocks: Vec<Vec<u64>>,
    /// Pair collisions near the surface and away from it in each part.
    near_blocks: Vec<[u64; 2]>,
}

/// Per-band sums over one class of impacts: count, real impacts, weighted normal speed
/// (m/s) and weighted kinetic energy (J).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
struct BandSums {
    count: Vec<u64>,
    weight: Vec<f64>,
    vn: Vec<f64>,
    energy: Vec<f64>,
}

impl BandSums {
    fn new(n: usize) -> Self {
        Self {
            count: vec![0; n],
            weight: vec![0.0; n],
            vn: vec![0.0; n],
            energy: vec![0.0; n],
        }
    }
}

/// The `surface` diagnostic.
#[derive(Clone, Debug)]
pub struct Surface {
    max: f64,
    start: f64,
    near: f64,
    free: FreeStream,
    /// What is summed over the sampling: the state a checkpoint keeps (its `hit` is
    /// filled from [`Surface::hit`] only when saved).
    sums: SurfaceSums,
    /// Ids of the particles that have hit the body since the start of the run (pruned of
    /// those no longer in the store once it holds twice as many as the store).
    hit: HashSet<u64>,
    areas: Vec<f64>,
    /// The body's triangulation and each triangle's band (`usize::MAX` past `max_angle`),
    /// from the first frame, for `surface.vtp`.
    mesh: Option<BandMesh>,
    /// The domain's part of a full turn about x (`sector`: Phi / 2 pi): the band area the
    /// particles can reach.
    share: f64,
    /// Weights are rates (a steady method): no sampling time.
    steady: bool,
    /// The run's end (s): the window is [start, end], its halves meet at the midpoint.
    end: f64,
    /// The run's step (s) and steps, for the advice of a warning.
    dt: f64,
    steps: u64,
    /// Whether a frame at the run's end has been recorded (halves are compared then).
    finished: bool,
}

/// The standard errors by which the rates of the two halves of the sampling window
/// differ, beyond which they are reported as different.
pub const HALVES_Z: f64 = 4.0;

/// The equal parts of the sampling window counted apart (half of them a half), whose
/// scatter measures the noise of correlated counts.
pub const BLOCKS: usize = 16;

impl Surface {
    /// The midpoint of the sampling window (s).
    fn mid(&self) -> f64 {
        0.5 * (self.start + self.end)
    }

    /// The comparison of the window's halves [start, mid) and [mid, end] (unsteady runs
    /// that reached their end): the impacts of each band with at least 20 in the window,
    /// all impacts, and the pair collisions near and away from the surface, as rates
    /// c / T of each half. Rates a = c_a / T_a and b = c_b / T_b differ by
    /// z = (b - a) / sqrt(V_a / T_a^2 + V_b / T_b^2) standard errors, where the variance
    /// V of a half's count is the larger of the Poisson one (c) and the one its
    /// [`BLOCKS`] / 2 parts show, (B/2) s^2 with s^2 their sample variance (pair
    /// collisions come in chains, and repeat impacts with their particle, so that their
    /// counts scatter more than Poisson ones). A warning names the (at most three)
    /// largest |z| above [`HALVES_Z`] and the step to take. None if the halves agree.
    pub fn halves_warning(&self) -> Option<String> {
        if self.steady || !self.finished {
            return None;
        }
        let mid = self.mid();
        let (ta, tb) = (mid - self.start, self.end - mid);
        if ta <= 0.0 || tb <= 0.0 {
            return None;
        }
        let nb = self.sums.count.len();
        let deg = self.max.to_degrees();
        let half = BLOCKS / 2;
        let mut found: Vec<(f64, f64, String)> = Vec::new();
        // a half's count and its variance, from the counts of its parts
        let stats = |parts: &[u64]| -> (f64, f64) {
            let c: f64 = parts.iter().map(|&x| x as f64).sum();
            let m = c / parts.len() as f64;
            let s2 = parts.iter().map(|&x| (x as f64 - m).powi(2)).sum::<f64>()
                / (parts.len() - 1) as f64;
            (c, c.max(parts.len() as f64 * s2))
        };
        let mut test = |parts: Vec<u64>, what: String| {
            let (a, va) = stats(&parts[..half]);
            let (b, vb) = stats(&parts[half..]);
            if a + b < 20.0 {
                return;
            }
            let (ra, rb) = (a / ta, b / tb);
            let z = (rb - ra) / (va / (ta * ta) + vb / (tb * tb)).sqrt();
            if z.abs() > HALVES_Z {
                found.push((z, rb / ra - 1.0, what));
            }
        };
        let blocks = &self.sums.blocks;
        for b in 0..nb {
            let lo = deg * b as f64 / nb as f64;
            let hi = deg * (b + 1) as f64 / nb as f64;
            test(
                blocks.iter().map(|x| x[b]).collect(),
                format!("impacts at {lo:.3}-{hi:.3} deg"),
            );
        }
        test(
            blocks.iter().map(|x| x.iter().sum()).collect(),
            "all impacts".to_string(),
        );
        let near = &self.sums.near_blocks;
        test(
            near.iter().map(|x| x[0]).collect(),
            "pair collisions near the surface".to_string(),
        );
        test(
            near.iter().map(|x| x[1]).collect(),
            "pair collisions away from it".to_string(),
        );
        if found.is_empty() {
            return None;
        }
        found.sort_by(|x, y| y.0.abs().total_cmp(&x.0.abs()));
        let us = |t: f64| format!("{} us", (t * 1e9).round() / 1e3);
        let what: Vec<String> = found
            .iter()
            .take(3)
            .map(|(z, rel, what)| {
                if rel.is_finite() {
                    format!("{what} {:+.1} % ({z:+.1} standard errors)", 100.0 * rel)
                } else {
                    format!("{what} from none ({z:+.1} standard errors)")
                }
            })
            .collect();
        let steps = self.steps + ((mid - self.start) / self.dt).ceil() as u64;
        Some(format!(
            "surface: the second half of the sampling window ({} to {}) differs from the \
             first ({} to {}) beyond its noise: {}{}. The flow had not settled when \
             sampling started: sample later, from start = \"{}\" (the second half), and \
             to keep the window's length run longer too ([run] steps = {steps})",
            us(mid),
            us(self.end),
            us(self.start),
            us(mid),
            what.join(", "),
            if found.len() > 3 {
                format!(" and {} more", found.len() - 3)
            } else {
                String::new()
            },
            us(mid)
        ))
    }
}

impl Diagnostic for Surface {
    fn warnings(&self) -> Vec<String> {
        self.halves_warning().into_iter().collect()
    }

    fn save_state(&self) -> serde_json::Value {
        let mut sums = self.sums.clone();
        sums.hit = self.hit.iter().copied().collect();
        sums.hit.sort_unstable();
        serde_json::to_value(&sums).unwrap_or_default()
    }

    fn load_state(&mut self, state: &serde_json::Value) -> Result<(), StateError> {
        let sums: SurfaceSums = serde_json::from_value(state.clone())
            .map_err(|e| StateError::new("surface", e.to_string()))?;
        let n = self.sums.count.len();
        for (name, len) in [
            ("count", sums.count.len()),
            ("weight", sums.weight.len()),
            ("vn", sums.vn.len()),
            ("energy", sums.energy.len()),
            ("first.count", sums.first.count.len()),
            ("first.weight", sums.first.weight.len()),
            ("first.vn", sums.first.vn.len()),
            ("first.energy", sums.first.energy.len()),
            ("repeat.count", sums.repeat.count.len()),
            ("repeat.weight", sums.repeat.weight.len()),
            ("repeat.vn", sums.repeat.vn.len()),
            ("repeat.energy", sums.repeat.energy.len()),
        ] {
            if len != n {
                return Err(StateError::new(
                    "surface",
                    format!("{name} has {len} bands, the case {n}"),
                ));
            }
        }
        if sums.blocks.len() != BLOCKS
            || sums.near_blocks.len() != BLOCKS
            || sums.blocks.iter().any(|b| b.len() != n)
        {
            return Err(StateError::new(
                "surface",
                format!("the window's parts are not {BLOCKS} of {n} bands"),
            ));
        }
        self.hit = sums.hit.iter().copied().collect();
        self.sums = sums;
        self.sums.hit = Vec::new();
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
        self.finished = frame.step >= self.steps;
        let part = |t: f64| -> usize {
            let f = (t - self.start) / (self.end - self.start);
            ((f * BLOCKS as f64) as usize).min(BLOCKS - 1)
        };
        let t1 = frame.time;
        let t0 = t1 - frame.dt;
        self.sums.sampled += (t1 - t0.max(self.start)).max(0.0);
        for e in &frame.log.walls {
            // every hit marks its particle, also before the window
            let first = self.hit.insert(e.id);
            if e.time < self.start && !self.steady {
                continue;
            }
            let th = ob.polar_angle(&e.point);
            if th >= self.max {
                continue;
            }
            let b = ((th / self.max * nb as f64) as usize).min(nb - 1);
            let energy = e.weight * 0.5 * e.mass * e.speed * e.speed;
            self.sums.count[b] += 1;
            if !self.steady {
                self.sums.blocks[part(e.time)][b] += 1;
            }
            self.sums.weight[b] += e.weight;
            self.sums.vn[b] += e.weight * e.normal_speed;
            self.sums.energy[b] += energy;
            let f = if first {
                &mut self.sums.first
            } else {
                &mut self.sums.repeat
            };
            f.count[b] += 1;
            f.weight[b] += e.weight;
            f.vn[b] += e.weight * e.normal_speed;
            f.energy[b] += energy;
        }
        if self.hit.len() > 2 * frame.particles.len().max(1024) {
            let alive: HashSet<u64> = frame.particles.id.iter().collect();
            self.hit.retain(|id| alive.contains(id));
        }
        let limit = self.near * ob.reference_length();
        for e in &frame.log.pairs {
            if e.time < self.start {
                continue;
            }
            let k = usize::from(ob.signed_distance(&e.position) > limit);
            self.sums.near_count[k] += 1;
            self.sums.near_blocks[part(e.time)][k] += 1;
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
                // impacts, intensity, normal velocity and energy flux of one class
                let class = |count: u64, w: f64, vn: f64, energy: f64| {
                    [
                        count as f64,
                        per_area(w) / n_inf,
                        if w > 0.0 { vn / w / v_inf } else { 0.0 },
                        per_area(energy) / q_inf,
                    ]
                };
                let s = &self.sums;
                let (f, r) = (&s.first, &s.repeat);
                let all = class(s.count[b], s.weight[b], s.vn[b], s.energy[b]);
                let first = class(f.count[b], f.weight[b], f.vn[b], f.energy[b]);
                let repeat = class(r.count[b], r.weight[b], r.vn[b], r.energy[b]);
                let mut row = vec![
                    deg * b as f64 / nb as f64,
                    deg * (b + 1) as f64 / nb as f64,
                    a,
                ];
                row.extend_from_slice(&all);
                row.push(s.weight[b]);
                row.extend_from_slice(&first);
                row.extend_from_slice(&repeat);
                row
            })
            .collect();
        out.write_csv(
            "surface.csv",
            "theta_lo_deg,theta_hi_deg,area,impacts,intensity,normal_velocity,energy_flux,impacts_real,\
             impacts_first,intensity_first,normal_velocity_first,energy_flux_first,\
             impacts_repeat,intensity_repeat,normal_velocity_repeat,energy_flux_repeat",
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
            let (first, repeat) = (col(9), col(13));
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
                    arr("intensity_first", &first),
                    arr("intensity_repeat", &repeat),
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
        s.insert(
            "surface_impacts_first".into(),
            json!(self.sums.first.count.iter().sum::<u64>()),
        );
        s.insert(
            "surface_impacts_repeat".into(),
            json!(self.sums.repeat.count.iter().sum::<u64>()),
        );
        // the rates over the window: real impacts (1/s) and their kinetic energy (W)
        let per = |x: f64| {
            if self.sums.sampled > 0.0 {
                x / self.sums.sampled
            } else {
                0.0
            }
        };
        s.insert(
            "surface_impact_rate_real".into(),
            json!(per(self.sums.weight.iter().sum::<f64>())),
        );
        s.insert(
            "surface_energy_rate".into(),
            json!(per(self.sums.energy.iter().sum::<f64>())),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obstacles::SphereObstacle;
    use dusty_core::Vec3;
    use dusty_core::events::{EventLog, RunCounts, WallEvent};
    use dusty_core::particles::Particles;
    use dusty_core::species::{Material, Species, SpeciesTable};

    fn surface(start: f64) -> Surface {
        let free = FreeStream {
            velocity: Vec3::new(1000.0, 0.0, 0.0),
            volume_fraction: 1e-4,
            number_density: 1e9,
            mass: 1e-12,
            density: 0.4,
        };
        let sums = SurfaceSums {
            count: vec![0; 2],
            weight: vec![0.0; 2],
            vn: vec![0.0; 2],
            energy: vec![0.0; 2],
            first: BandSums::new(2),
            repeat: BandSums::new(2),
            sampled: 0.0,
            near_count: [0, 0],
            near_real: [0.0, 0.0],
            hit: Vec::new(),
            blocks: vec![vec![0; 2]; BLOCKS],
            near_blocks: vec![[0; 2]; BLOCKS],
        };
        Surface {
            max: std::f64::consts::FRAC_PI_2,
            start,
            near: 0.02,
            free,
            sums,
            hit: HashSet::new(),
            areas: Vec::new(),
            mesh: None,
            share: 1.0,
            steady: false,
            end: 4.0,
            dt: 1.0,
            steps: 4,
            finished: false,
        }
    }

    /// A hit of particle `id` at time `t` on the unit sphere at polar angle 10 degrees
    /// (band 0) or 60 degrees (band 1), at normal speed `vn`.
    fn hit(id: u64, t: f64, band: usize, vn: f64) -> WallEvent {
        let th = if band == 0 { 10f64 } else { 60f64 }.to_radians();
        let point = Vec3::new(-th.cos(), th.sin(), 0.0);
        WallEvent {
            time: t,
            i: 0,
            id,
            point,
            normal: point,
            normal_speed: vn,
            speed: 2.0 * vn,
            mass: 1e-12,
            weight: 3.0,
            dissipated: 0.0,
        }
    }

    fn record(s: &mut Surface, step: u64, walls: Vec<WallEvent>) {
        let ob = SphereObstacle {
            center: Vec3::zeros(),
            radius: 1.0,
        };
        let species = SpeciesTable::new(vec![Species::new(
            "dust",
            Material {
                density: 3987.0,
                heat_capacity: 753.0,
                emissivity: 0.0,
                melting_point: None,
            },
            1e-5,
        )]);
        let log = EventLog {
            walls,
            ..EventLog::default()
        };
        let particles = Particles::new(3.0, false, false);
        let counts = RunCounts::default();
        s.record(&Frame {
            step,
            time: step as f64,
            dt: 1.0,
            output_due: false,
            particles: &particles,
            species: &species,
            log: &log,
            counts: &counts,
            totals: None,
            obstacle: Some(&ob),
            gas: None,
        });
    }

    #[test]
    fn a_particle_s_second_hit_is_a_repeat_impact_even_when_its_first_came_before_the_window() {
        // the window starts at t = 2: particle 7 hits at 1.5 (not sampled) and at 2.5;
        // particle 8 hits at 2.2 and 2.7; particle 9 once, at 2.9
        let mut s = surface(2.0);
        record(&mut s, 0, vec![]);
        record(&mut s, 2, vec![hit(7, 1.5, 0, 10.0)]);
        record(&mut s, 3, vec![hit(8, 2.2, 0, 20.0), hit(7, 2.5, 1, 30.0)]);
        // a checkpoint and restore between the steps keeps who has hit
        let state = s.save_state();
        let mut s2 = surface(2.0);
        record(&mut s2, 0, vec![]);
        s2.load_state(&state).unwrap();
        record(&mut s2, 3, vec![hit(8, 2.7, 0, 40.0), hit(9, 2.9, 1, 50.0)]);
        let (f, r) = (&s2.sums.first, &s2.sums.repeat);
        assert_eq!(s2.sums.count, vec![2, 2]);
        assert_eq!((f.count.clone(), r.count.clone()), (vec![1, 1], vec![1, 1]));
        // band 0: first = 8 at 20, repeat = 8 at 40; band 1: first = 9, repeat = 7
        assert_eq!((f.vn[0], r.vn[0]), (3.0 * 20.0, 3.0 * 40.0));
        assert_eq!((f.vn[1], r.vn[1]), (3.0 * 50.0, 3.0 * 30.0));
        assert_eq!(s2.sums.vn[0], 3.0 * 60.0);
        assert_eq!(f.energy[1], 3.0 * 0.5 * 1e-12 * 100.0 * 100.0);
        let mut ids: Vec<u64> = s2.hit.iter().copied().collect();
        ids.sort_unstable();
        assert_eq!(ids, vec![7, 8, 9]);
    }

    #[test]
    fn the_halves_of_the_window_are_compared_against_their_noise() {
        // window [0, 4]: halves [0, 2) and [2, 4]; 400 impacts in band 0 in the first
        // half, spread over its parts; then 400 in the second (steady), 500 (z = 100 /
        // sqrt(900) = 3.3: within the noise), 600 (z = 200 / sqrt(1000) = 6.3: reported),
        // and 600 all in one part of the second half (their parts scatter: within it)
        let spread = |n: u64, t0: f64, id0: u64| -> Vec<WallEvent> {
            (0..n)
                .map(|k| hit(id0 + k, t0 + 2.0 * (k as f64 + 0.5) / n as f64, 0, 10.0))
                .collect()
        };
        for (second, bunched, warned) in [
            (400u64, false, false),
            (500, false, false),
            (600, false, true),
            (600, true, false),
        ] {
            let mut s = surface(0.0);
            record(&mut s, 0, vec![]);
            record(&mut s, 2, spread(400, 0.0, 0));
            let b = if bunched {
                (0..second).map(|k| hit(1000 + k, 3.1, 0, 10.0)).collect()
            } else {
                spread(second, 2.0, 1000)
            };
            record(&mut s, 3, b);
            // not before the run's end
            assert_eq!(s.halves_warning(), None);
            record(&mut s, 4, vec![]);
            let w = s.halves_warning();
            assert_eq!(w.is_some(), warned, "{second} {bunched}: {w:?}");
            if let Some(w) = w {
                assert!(w.contains("impacts at 0.000-45.000 deg +50.0 %"), "{w}");
                assert!(w.contains("all impacts +50.0 %"), "{w}");
                // the advice: sample from the midpoint, run two steps longer
                assert!(
                    w.contains("start = \"2000000 us\"") && w.contains("steps = 6"),
                    "{w}"
                );
            }
        }
    }
}
