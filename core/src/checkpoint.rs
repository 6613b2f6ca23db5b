//! Checkpoints: everything a run carries from one step to the next, so that a run
//! restarted from one is bit-identical to the uninterrupted run.
//!
//! Written as `checkpoint.json` in the output folder (atomically): the step, the running
//! counts, the inflow's carried fractions, the initial totals, the particle store in its
//! current order, the state of the collision detector and of every diagnostic
//! (`save_state`), and what the summary adds up over the segments of a resumed run (wall
//! time, work counters). Random numbers need no state: every stream is keyed by
//! (seed, step, particle or cell). JSON keeps every f64 exactly (shortest round-trip
//! digits, parsed with correct rounding); a store of 10^5 particles takes about 25 MB.
//!
//! The file is one header line, then the JSON body:
//!
//! ```text
//! dusty-checkpoint 2 fnv1a64=0123456789abcdef
//! {"version":2,"dusty_version":"0.1.0","case_hash":"...", ...}
//! ```
//!
//! The header's FNV-1a hash is of the body's bytes, so a damaged or edited file is
//! refused ([`decode`]); the body names the dusty version that wrote it and the hash of
//! the run's `case.toml`, so a checkpoint is refused by another dusty and by an edited or
//! foreign case ([`Checkpoint::check_origin`]); every restored array is checked against
//! the case ([`Simulation::restore`]). The hash detects accidents, not tampering.

use crate::events::RunCounts;
use crate::math::Vec3;
use crate::particles::{ParticleState, Totals};
use crate::sim::Simulation;
use serde::{Deserialize, Serialize};

/// The format version.
pub const VERSION: u32 = 2;

/// The first word of a checkpoint file.
const MAGIC: &str = "dusty-checkpoint";

/// The 64-bit FNV-1a hash of `bytes` (offset basis 0xcbf29ce484222325, prime
/// 0x100000001b3): detects accidental changes of a file, not deliberate ones.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The hash of a run's resolved case text (`case.toml`), as a checkpoint records it.
pub fn case_hash(case_toml: &str) -> String {
    format!("{:016x}", fnv1a64(case_toml.as_bytes()))
}

/// The bytes of a checkpoint file: the header line with the body's hash, then `body`.
pub fn seal(body: &[u8]) -> Vec<u8> {
    let mut out = format!("{MAGIC} {VERSION} fnv1a64={:016x}\n", fnv1a64(body)).into_bytes();
    out.extend_from_slice(body);
    out
}

/// Reads a checkpoint file's bytes: the header, the body's hash, the JSON body. Every
/// failure is a message (the caller names the file).
pub fn decode(bytes: &[u8]) -> Result<Checkpoint, String> {
    let nl = bytes
        .iter()
        .position(|&b| b == b'\n')
        .filter(|&k| k < 200)
        .ok_or("it is not a dusty checkpoint (no header line)")?;
    let header = std::str::from_utf8(&bytes[..nl]).map_err(|_| "its header line is not text")?;
    let words: Vec<&str> = header.split(' ').collect();
    if words.len() != 3 || words[0] != MAGIC {
        return Err(format!(
            "it is not a dusty checkpoint (its first line is `{}`, not `{MAGIC} VERSION fnv1a64=HASH`)",
            crate::units::clipped(header)
        ));
    }
    if words[1] != VERSION.to_string() {
        return Err(format!(
            "it is in checkpoint format {}, this dusty reads format {VERSION}: resume it with the dusty that wrote it",
            crate::units::clipped(words[1])
        ));
    }
    let body = &bytes[nl + 1..];
    let want = words[2].strip_prefix("fnv1a64=").unwrap_or("");
    let got = format!("{:016x}", fnv1a64(body));
    if want != got {
        return Err(format!(
            "it is damaged: its body hashes to {got}, its header says {}; the file was changed or cut after it was written",
            crate::units::clipped(want)
        ));
    }
    serde_json::from_slice(body).map_err(|e| format!("its body is not a checkpoint: {e}"))
}

/// Reads and decodes the checkpoint file at `path`.
pub fn read(path: &std::path::Path) -> Result<Checkpoint, crate::error::Error> {
    let bytes = std::fs::read(path).map_err(|e| crate::error::Error::Io {
        action: "cannot read the checkpoint",
        path: path.to_path_buf(),
        source: e,
    })?;
    decode(&bytes).map_err(|e| {
        crate::error::RunError::new(format!("cannot resume from {}: {e}", path.display())).into()
    })
}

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
#[serde(deny_unknown_fields)]
pub struct Checkpoint {
    /// [`VERSION`].
    pub version: u32,
    /// The version of dusty that wrote it ([`crate::runner::VERSION`]).
    pub dusty_version: String,
    /// [`case_hash`] of the run's `case.toml`.
    pub case_hash: String,
    /// The run's checkpoint interval in steps (a resumed run keeps it).
    pub checkpoint_every: u64,
    /// Wall time of the run's segments so far (s).
    pub wall_time_s: f64,
    /// Work counters of the run so far.
    pub work: crate::work::WorkCounts,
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

impl Checkpoint {
    /// The checkpoint file's bytes ([`seal`] of the JSON body).
    pub fn encode(&self) -> Vec<u8> {
        seal(&serde_json::to_vec(self).expect("checkpoint serializes"))
    }

    /// Refuses a checkpoint written by another dusty or for another case: `case_toml` is
    /// the text of the run folder's `case.toml`.
    pub fn check_origin(&self, case_toml: &str) -> Result<(), String> {
        if self.dusty_version != crate::runner::VERSION {
            return Err(format!(
                "it was written by dusty {}, this is dusty {}: resume it with the dusty that wrote it",
                crate::units::clipped(&self.dusty_version),
                crate::runner::VERSION
            ));
        }
        let h = case_hash(case_toml);
        if self.case_hash != h {
            return Err(format!(
                "it belongs to another case: the folder's case.toml hashes to {h}, the run \
                 that wrote the checkpoint had {}; case.toml was edited after the run started, \
                 or the checkpoint was copied from another run. Put the original case.toml \
                 back, or start a new run with the changed case",
                crate::units::clipped(&self.case_hash)
            ));
        }
        Ok(())
    }
}

impl Simulation {
    /// The checkpoint of the run as it stands; `case_toml` is the text of its `case.toml`,
    /// `checkpoint_every` its interval, `wall_time_s` the wall time of its segments so far.
    pub fn checkpoint(
        &self,
        case_toml: &str,
        checkpoint_every: u64,
        wall_time_s: f64,
    ) -> Checkpoint {
        let p = &self.particles;
        Checkpoint {
            version: VERSION,
            dusty_version: crate::runner::VERSION.to_string(),
            case_hash: case_hash(case_toml),
            checkpoint_every,
            wall_time_s,
            work: self.work.counts(),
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

    /// Puts the run in the state of `c` (made by the same case: [`Checkpoint::check_origin`]
    /// first). The frame at t = 0 that `Simulation::new` recorded is replaced. Every array
    /// is checked against the case before anything is changed: its length, species indices
    /// below the species count, finite positions, velocities and spins, positive finite
    /// temperatures, ids distinct and below the next id, the weight F of the case, carried
    /// inflow fractions in [0, 1), a step before the run's end; an error names the first
    /// entry that fails.
    pub fn restore(&mut self, c: &Checkpoint) -> Result<(), String> {
        if c.version != VERSION {
            return Err(format!(
                "checkpoint format {} is not this dusty's ({VERSION})",
                c.version
            ));
        }
        self.check_checkpoint(c)?;
        let s = &c.particles;
        let n = s.pos.len();
        let rot = self.particles.tracks_rotation();
        let heat = self.particles.tracks_temperature();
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
        self.work.restore(&c.work);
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

impl Simulation {
    /// The checks of [`Simulation::restore`], before anything is changed.
    fn check_checkpoint(&self, c: &Checkpoint) -> Result<(), String> {
        let steps = self.scene.steps;
        if c.step >= steps {
            return Err(format!(
                "it is at step {} of a run of {steps} steps: {}",
                c.step,
                if c.step == steps {
                    "the run is finished, there is nothing to resume"
                } else {
                    "past the run's end (the file is damaged)"
                }
            ));
        }
        let s = &c.particles;
        let n = s.pos.len();
        let rot = self.particles.tracks_rotation();
        let heat = self.particles.tracks_temperature();
        let lengths = [
            ("vel", s.vel.len(), n),
            ("species", s.species.len(), n),
            ("id", s.id.len(), n),
            ("omega", s.omega.len(), if rot { n } else { 0 }),
            ("temp", s.temp.len(), if heat { n } else { 0 }),
        ];
        for (name, got, want) in lengths {
            if got != want {
                let tracked = match name {
                    "omega" => format!(
                        ", spins {}tracked by the case",
                        if rot { "" } else { "not " }
                    ),
                    "temp" => format!(
                        ", temperatures {}tracked by the case",
                        if heat { "" } else { "not " }
                    ),
                    _ => String::new(),
                };
                return Err(format!(
                    "particles.{name} has {got} entries where the case needs {want} ({n} \
                     particles{tracked}): the file is damaged"
                ));
            }
        }
        let bad = |what: &str, k: usize, v: String| {
            Err(format!(
                "particles.{what}[{k}] = {v} {}: the file is damaged",
                match what {
                    "species" => format!(
                        "is not one of the case's {} species",
                        self.scene.species.len()
                    ),
                    "temp" => "is not a positive finite temperature (K)".to_string(),
                    "id" => "is repeated or not below next_id".to_string(),
                    _ => "is not finite".to_string(),
                }
            ))
        };
        let nspecies = self.scene.species.len();
        for (k, &sp) in s.species.iter().enumerate() {
            if sp as usize >= nspecies {
                return bad("species", k, sp.to_string());
            }
        }
        for (name, arr) in [("pos", &s.pos), ("vel", &s.vel), ("omega", &s.omega)] {
            if let Some(k) = arr.iter().position(|v| !v.iter().all(|x| x.is_finite())) {
                return bad(name, k, format!("{:?}", arr[k]));
            }
        }
        if let Some(k) = s.temp.iter().position(|t| !(t.is_finite() && *t > 0.0)) {
            return bad("temp", k, s.temp[k].to_string());
        }
        let mut ids = s.id.clone();
        ids.sort_unstable();
        if let Some(w) = ids.windows(2).position(|w| w[0] == w[1]) {
            let k = s.id.iter().position(|&i| i == ids[w]).unwrap_or(0);
            return bad("id", k, ids[w].to_string());
        }
        if let Some(&last) = ids.last()
            && last >= s.next_id
        {
            let k = s.id.iter().position(|&i| i == last).unwrap_or(0);
            return bad("id", k, last.to_string());
        }
        if s.weight.to_bits() != self.particles.weight.to_bits() {
            return Err(format!(
                "particles.weight = {} is not the case's factor F = {}: the file is damaged",
                s.weight, self.particles.weight
            ));
        }
        if c.inflow_carry.len() != self.scene.injectors.len()
            || c.inflow_carry.iter().any(|x| !(0.0..1.0).contains(x))
        {
            return Err(format!(
                "inflow_carry {:?} is not one fraction in [0, 1) for each of the case's {} \
                 inflow faces: the file is damaged",
                &c.inflow_carry[..c.inflow_carry.len().min(8)],
                self.scene.injectors.len()
            ));
        }
        if c.diagnostics.len() != self.scene.diagnostics.len() {
            return Err(format!(
                "it has {} diagnostics, the case {}",
                c.diagnostics.len(),
                self.scene.diagnostics.len()
            ));
        }
        let finite = [
            ("initial kinetic energy", c.initial.0),
            ("counts.dissipated_pairs", c.counts.dissipated_pairs),
            ("counts.dissipated_walls", c.counts.dissipated_walls),
            ("wall_time_s", c.wall_time_s),
        ];
        for (name, x) in finite {
            if !x.is_finite() || x < 0.0 {
                return Err(format!(
                    "its {name} = {x} is not a non-negative finite number: the file is damaged"
                ));
            }
        }
        if !c.initial.1.iter().all(|x| x.is_finite()) {
            return Err("its initial momentum is not finite: the file is damaged".into());
        }
        Ok(())
    }
}
