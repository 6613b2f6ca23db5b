//! `vtk`: files for ParaView.
//!
//! - Particle snapshots as a time series: `particles_NNNNNN.vtp` (XML PolyData, one vertex
//!   per particle, NNNNNN the step) every `every` steps (default: the output interval)
//!   and at the first and last steps, listed with their times in `particles.pvd` (open
//!   that one). Point data: `velocity` (m/s, 3 components), `temperature` (K, where
//!   temperatures are tracked), `weight` (real particles per computational one, F),
//!   `collisions` (pair and wall collisions of the particle since the start), `diameter`
//!   (m), `species` (index) and `id`.
//! - With `gas = [nx, ny, nz]`: the gas field sampled once at the centres of that grid of
//!   cells over the domain's box, `gas.vtk` (legacy structured points): `density`
//!   (kg/m^3), `pressure` (Pa), `temperature` (K), `mach` and `velocity` (m/s).
//!
//! Snapshots are written as they are taken (each atomically) and `particles.pvd` is
//! rewritten after each, so a run stopped early leaves a readable series. The obstacle's
//! surface with the impact statistics is the `surface` diagnostic's `surface.vtp`; the
//! particle concentration on a grid is the `concentration` diagnostic's
//! `concentration.vtk`.

use dusty_core::Vec3;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::error::StateError;
use dusty_core::math::Aabb;
use dusty_core::output::OutputDir;
use dusty_core::plugin::{Diagnostic, DiagnosticConfig, Frame, GasState, Needs};
use dusty_core::vtk::{self, Array};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

fn yes() -> bool {
    true
}

/// Config of `vtk`.
///
/// ```toml
/// [[diagnostics]]
/// type = "vtk"
/// every = 100          # steps between particle snapshots (default: [output] every)
/// particles = true     # default
/// gas = [120, 80, 80]  # optional: the gas field on this grid of cells
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VtkConfig {
    /// Steps between particle snapshots; 0 (default): at every output time.
    #[serde(default)]
    pub every: u64,
    /// Whether to write particle snapshots.
    #[serde(default = "yes")]
    pub particles: bool,
    /// Cells of the grid over the domain box on which the gas field is written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gas: Option<[u32; 3]>,
}

#[typetag::serde(name = "vtk")]
impl DiagnosticConfig for VtkConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn Diagnostic>, ParamError> {
        let gas = match self.gas {
            None => None,
            Some(n) => {
                if !ctx.scene.has_gas {
                    return Err(ctx.error("gas", "the scene has no [gas] to write"));
                }
                if n.iter().any(|&k| k == 0 || k > 4096)
                    || n.iter().map(|&k| k as u64).product::<u64>() > 50_000_000
                {
                    return Err(ctx.error(
                        "gas",
                        format!("cells per axis must lie in [1, 4096] and 5e7 in all, got {n:?}"),
                    ));
                }
                let bounds = ctx
                    .scene
                    .bounds
                    .ok_or_else(|| ctx.error("gas", "the domain has no box to lay the grid on"))?;
                Some((n.map(|k| k as usize), bounds))
            }
        };
        if !self.particles && gas.is_none() {
            return Err(ctx.error(
                "particles",
                "with `particles = false` and no `gas` grid there is nothing to write",
            ));
        }
        Ok(Box::new(Vtk {
            every: self.every,
            particles: self.particles,
            gas,
            last_step: ctx.scene.steps,
            collisions: HashMap::new(),
            pending: Vec::new(),
            series: Vec::new(),
        }))
    }
}
dusty_core::register_plugin!(
    Diagnostic,
    "vtk",
    "ParaView files: particle snapshots (.vtp series in particles.pvd), the gas field (gas.vtk)"
);

/// The `vtk` diagnostic.
#[derive(Debug)]
pub struct Vtk {
    every: u64,
    particles: bool,
    gas: Option<([usize; 3], Aabb)>,
    last_step: u64,
    /// Collisions per particle id (only particles that collided).
    collisions: HashMap<u64, u32>,
    /// Files taken but not yet written.
    pending: Vec<(String, String)>,
    /// (time, file) of every snapshot written.
    series: Vec<(f64, String)>,
}

impl Vtk {
    fn snapshot(&self, frame: &Frame<'_>) -> String {
        let p = frame.particles;
        let n = p.len();
        let vel: Vec<f64> = p.vel.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
        let weight = vec![p.weight; n];
        let count: Vec<f64> =
            p.id.iter()
                .map(|id| self.collisions.get(&id).copied().unwrap_or(0) as f64)
                .collect();
        let diameter: Vec<f64> = p
            .species
            .iter()
            .map(|&s| frame.species.get(s).diameter)
            .collect();
        let species: Vec<f64> = p.species.iter().map(|&s| s as f64).collect();
        let id: Vec<f64> = p.id.iter().map(|i| i as f64).collect();
        let one = |name, values| Array {
            name,
            components: 1,
            values,
        };
        let mut arrays = vec![
            Array {
                name: "velocity",
                components: 3,
                values: &vel,
            },
            one("weight", &weight),
            one("collisions", &count),
            one("diameter", &diameter),
            one("species", &species),
            one("id", &id),
        ];
        if p.tracks_temperature() {
            arrays.push(one("temperature", &p.temp));
        }
        vtk::polydata(&p.pos, None, &arrays, &[])
    }

    fn gas_file(&self, frame: &Frame<'_>) -> Option<String> {
        let gas = frame.gas?;
        let (n, b) = self.gas?;
        let h = Vec3::from_fn(|a, _| (b.max[a] - b.min[a]) / n[a] as f64);
        let o = b.min + 0.5 * h;
        let mut pts = Vec::with_capacity(n.iter().product());
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    pts.push(o + Vec3::new(i as f64 * h.x, j as f64 * h.y, k as f64 * h.z));
                }
            }
        }
        let mut st = vec![GasState::default(); pts.len()];
        gas.sample(&pts, &mut st);
        let col = |f: &dyn Fn(&GasState) -> f64| st.iter().map(f).collect::<Vec<f64>>();
        let (rho, p, t) = (
            col(&|s| s.density),
            col(&|s| s.pressure),
            col(&|s| s.temperature),
        );
        let mach = col(&|s| s.velocity.norm() / s.sound_speed);
        let vel: Vec<Vec3> = st.iter().map(|s| s.velocity).collect();
        Some(vtk::structured_points(
            "dusty gas field",
            n,
            o,
            h,
            &[
                ("density", &rho),
                ("pressure", &p),
                ("temperature", &t),
                ("mach", &mach),
            ],
            &[("velocity", &vel)],
        ))
    }
}

impl Diagnostic for Vtk {
    fn save_state(&self) -> serde_json::Value {
        let mut c: Vec<(u64, u32)> = self.collisions.iter().map(|(&k, &v)| (k, v)).collect();
        c.sort_by_key(|x| x.0);
        serde_json::json!({ "collisions": c, "series": self.series })
    }

    fn load_state(&mut self, state: &serde_json::Value) -> Result<(), StateError> {
        let bad = |e: serde_json::Error| StateError::new("vtk", e.to_string());
        let c: Vec<(u64, u32)> =
            serde_json::from_value(state["collisions"].clone()).map_err(bad)?;
        self.collisions = c.into_iter().collect();
        self.series = serde_json::from_value(state["series"].clone()).map_err(bad)?;
        // the restarted run's frame at t = 0 is not part of this run's files
        self.pending.clear();
        Ok(())
    }

    fn needs(&self) -> Needs {
        Needs {
            pair_events: self.particles,
            wall_events: self.particles,
            totals: false,
        }
    }

    fn record(&mut self, frame: &Frame<'_>) {
        if frame.step == 0 {
            if let Some(text) = self.gas_file(frame) {
                self.pending.push(("gas.vtk".into(), text));
            }
        }
        if !self.particles {
            return;
        }
        for e in &frame.log.pairs {
            *self.collisions.entry(e.id_i).or_insert(0) += 1;
            *self.collisions.entry(e.id_j).or_insert(0) += 1;
        }
        for e in &frame.log.walls {
            *self.collisions.entry(e.id).or_insert(0) += 1;
        }
        let due = frame.step == 0
            || frame.step == self.last_step
            || if self.every > 0 {
                frame.step % self.every == 0
            } else {
                frame.output_due
            };
        if due {
            let name = format!("particles_{:06}.vtp", frame.step);
            let text = self.snapshot(frame);
            self.series.push((frame.time, name.clone()));
            self.pending.push((name, text));
        }
    }

    fn flush(&mut self, out: &OutputDir) -> std::io::Result<()> {
        if self.pending.is_empty() {
            return Ok(());
        }
        let snapshots = self.pending.iter().any(|(n, _)| n.ends_with(".vtp"));
        for (name, text) in self.pending.drain(..) {
            out.write(&name, text.as_bytes())?;
        }
        if snapshots {
            out.write("particles.pvd", vtk::pvd(&self.series).as_bytes())?;
        }
        Ok(())
    }

    fn write(&self, out: &OutputDir) -> std::io::Result<()> {
        // everything went out in `flush`; a run driven without it still gets the series
        for (name, text) in &self.pending {
            out.write(name, text.as_bytes())?;
        }
        if self.particles {
            out.write("particles.pvd", vtk::pvd(&self.series).as_bytes())?;
        }
        Ok(())
    }
}
