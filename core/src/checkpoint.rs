//! Checkpoints: everything a run carries from one step to the next, so that a run
//! restarted from one is bit-identical to the uninterrupted run.
//!
//! Written as `checkpoint.json` in the output folder (atomically): the step, the running
//! counts, the inflow's carried fractions, the initial totals, the particle store in its
//! current order, and the state of the collision detector and of every diagnostic
//! (`save_state`). Random numbers need no state: every stream is keyed by
//! (seed, step, particle or cell). JSON keeps every f64 exactly (shortest round-trip
//! digits, parsed with correct rounding); a store of 10^5 particles takes about 25 MB.

use crate::events::RunCounts;
use crate::math::Vec3;
use crate::particles::{ParticleState, Totals};
use crate::sim::Simulation;
use serde::{Deserialize, Serialize};

/// The format version.
pub const VERSION: u32 = 1;

/// The particle store.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StoreState {
    /// Positions (m).
    pub pos: Vec<[f64; 3]>,
    /// Velocities (m/s).
    pub vel: Vec<[f64; 3]>,
    /// Angular velocities (rad/s), empty when rotation is not tracked.
    pub omega: Vec<[f64; 3]>,
    /// Temperatures (K), empty when not tracked.
    pub temp: Vec<f64>,
    /// Species indices.
    pub species: Vec<u16>,
    /// Ids.
    pub id: Vec<u64>,
    /// The next id to give.
    pub next_id: u64,
    /// F.
    pub weight: f64,
}

/// A checkpoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// [`VERSION`].
    pub version: u32,
    /// Steps done.
    pub step: u64,
    /// Running counts.
    pub counts: RunCounts,
    /// Fractional particles carried per injector.
    pub inflow_carry: Vec<f64>,
    /// Kinetic energy (J) and momentum (kg m/s) at t = 0.
    pub initial: (f64, [f64; 3]),
    /// Computational particles at t = 0.
    pub initial_count: usize,
    /// The particles.
    pub particles: StoreState,
    /// The detector's state.
    pub detector: serde_json::Value,
    /// Each diagnostic's state, in case order.
    pub diagnostics: Vec<serde_json::Value>,
}

fn a3(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn v3(a: &[f64; 3]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

impl Simulation {
    /// The checkpoint of the run as it stands.
    pub fn checkpoint(&self) -> Checkpoint {
        let p = &self.particles;
        Checkpoint {
            version: VERSION,
            step: self.step,
            counts: self.counts,
            inflow_carry: self.inflow_carry().to_vec(),
            initial: (self.initial.kinetic_energy, a3(&self.initial.momentum)),
            initial_count: self.initial_count,
            particles: StoreState {
                pos: p.pos.iter().map(a3).collect(),
                vel: p.vel.iter().map(a3).collect(),
                omega: p.omega.iter().map(a3).collect(),
                temp: p.temp.clone(),
                species: p.species.clone(),
                id: p.id.to_vec(),
                next_id: p.next_id(),
                weight: p.weight,
            },
            detector: self.scene.detector.save_state(),
            diagnostics: self
                .scene
                .diagnostics
                .iter()
                .map(|d| d.save_state())
                .collect(),
        }
    }

    /// Puts the run in the state of `c` (made by the same case). The frame at t = 0 that
    /// `Simulation::new` recorded is replaced.
    pub fn restore(&mut self, c: &Checkpoint) -> Result<(), String> {
        if c.version != VERSION {
            return Err(format!(
                "checkpoint format {} is not this dusty's ({VERSION})",
                c.version
            ));
        }
        let s = &c.particles;
        let n = s.pos.len();
        let rot = self.particles.tracks_rotation();
        let heat = self.particles.tracks_temperature();
        if s.vel.len() != n
            || s.species.len() != n
            || s.id.len() != n
            || s.omega.len() != if rot { n } else { 0 }
            || s.temp.len() != if heat { n } else { 0 }
        {
            return Err("the checkpoint's particle arrays do not match the case (rotation or temperature tracking differs, or the file is damaged)".into());
        }
        if c.diagnostics.len() != self.scene.diagnostics.len() {
            return Err(format!(
                "the checkpoint has {} diagnostics, the case {}",
                c.diagnostics.len(),
                self.scene.diagnostics.len()
            ));
        }
        if c.inflow_carry.len() != self.scene.injectors.len() {
            return Err("the checkpoint's inflow does not match the case".into());
        }
        let mut p = crate::particles::Particles::new(s.weight, rot, heat);
        p.reserve(n);
        for k in 0..n {
            p.push(ParticleState {
                pos: v3(&s.pos[k]),
                vel: v3(&s.vel[k]),
                omega: s.omega.get(k).map_or(Vec3::zeros(), v3),
                temp: s.temp.get(k).copied().unwrap_or(0.0),
                species: s.species[k],
            });
        }
        p.id = crate::ids::Ids::from_vec(s.id.clone());
        p.set_next_id(s.next_id);
        self.particles = p;
        self.step = c.step;
        self.counts = c.counts;
        self.set_inflow_carry(c.inflow_carry.clone());
        self.initial = Totals {
            kinetic_energy: c.initial.0,
            momentum: v3(&c.initial.1),
        };
        self.initial_count = c.initial_count;
        self.scene
            .detector
            .load_state(&c.detector)
            .map_err(|e| format!("collision detector: {e}"))?;
        for (k, (d, st)) in self
            .scene
            .diagnostics
            .iter_mut()
            .zip(&c.diagnostics)
            .enumerate()
        {
            d.load_state(st)
                .map_err(|e| format!("diagnostics[{k}]: {e}"))?;
        }
        Ok(())
    }
}
