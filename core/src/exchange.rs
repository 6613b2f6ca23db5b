//! What the particles exchange with the gas over a step: the momentum and energy that drag
//! and convection carry between them, per computational particle, for two-way coupling
//! (docs/theory.md section 14).
//!
//! Drag and heat act only along the particles' flights. Every other change of a
//! particle's state within a step happens at an event (a collision with another particle,
//! the body or a reflecting face), which the detector records as a [`Kick`] where the
//! scene measures the exchange ([`EventLog::keep_kicks`](crate::events::EventLog)). Over
//! the step the particle's momentum and specific energy then balance as
//!
//! - m (v1 - v0) = J_gas + m g dt + m sum(dv),
//! - m (e1 - e0) = Q_gas + m g.(x1 - x0) + m sum(de),
//!
//! with e = |v|^2 / 2 + (I/m) |omega|^2 / 2 + c T, g the body acceleration, the sums over
//! the particle's kicks, and J_gas, Q_gas what the gas gave it (drag impulse, N s; drag
//! work and convective heat, J). The gas receives -F J_gas and -F Q_gas from a
//! computational particle of weight F. The balance uses only the states the step
//! produced, so it holds to rounding for every collision method and integrator; the
//! positions are taken before the domain's boundaries move or remove particles, so a
//! particle that leaves in the step has its exchange counted. Radiation is not an
//! exchange with the gas: a scene that measures the exchange refuses it.

use crate::events::Kick;
use crate::math::Vec3;
use crate::particles::Particles;
use crate::species::SpeciesTable;
use rayon::prelude::*;

/// What one computational particle gave the gas over a step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Exchange {
    /// The particle's id.
    pub id: u64,
    /// Where it is given: the middle of the particle's start and end positions (m).
    pub position: Vec3,
    /// Momentum given to the gas, -F J_gas (N s), for the F real particles.
    pub momentum: Vec3,
    /// Energy given to the gas, -F Q_gas (J), for the F real particles.
    pub energy: f64,
}

/// A particle's state at the step start.
#[derive(Clone, Copy, Debug)]
struct Start {
    id: u64,
    pos: Vec3,
    vel: Vec3,
    /// Specific energy e (J/kg).
    e: f64,
}

/// Measures the exchange of every particle over each step: [`ExchangeMeter::start`] before
/// the particles move, [`ExchangeMeter::finish`] after the detector's events.
#[derive(Debug, Default)]
pub struct ExchangeMeter {
    /// The step's start states, by id.
    starts: Vec<Start>,
    /// The step's kicks, by id (stable: each particle's in event order).
    kicks: Vec<Kick>,
    /// The last step's exchanges, in store order.
    last: Vec<Exchange>,
}

/// The specific energy e = |v|^2 / 2 + (I/m) |omega|^2 / 2 + c T (J/kg) of particle `i`.
fn specific_energy(p: &Particles, species: &SpeciesTable, i: usize) -> f64 {
    let sp = species.get(p.species[i]);
    let mut e = 0.5 * p.vel[i].norm_squared();
    if !p.omega.is_empty() {
        e += 0.5 * sp.inertia / sp.mass * p.omega[i].norm_squared();
    }
    if !p.temp.is_empty() {
        e += sp.material.heat_capacity * p.temp[i];
    }
    e
}

impl ExchangeMeter {
    /// Takes the particles' states at the step start.
    pub fn start(&mut self, p: &Particles, species: &SpeciesTable) {
        self.starts.clear();
        self.starts
            .par_extend((0..p.len()).into_par_iter().map(|i| Start {
                id: p.id.get(i),
                pos: p.pos[i],
                vel: p.vel[i],
                e: specific_energy(p, species, i),
            }));
        self.starts.par_sort_unstable_by_key(|s| s.id);
    }

    /// The exchange of every particle over the step from its start state, its end state
    /// in `p` (before the boundaries) and its `kicks`; `g` the body acceleration (m/s^2),
    /// `dt` the step (s). Errors name a particle whose start is unknown (a detector that
    /// made particles within the step).
    pub fn finish(
        &mut self,
        p: &Particles,
        species: &SpeciesTable,
        kicks: &[Kick],
        g: Vec3,
        dt: f64,
    ) -> Result<(), String> {
        self.kicks.clear();
        self.kicks.extend_from_slice(kicks);
        self.kicks.sort_by_key(|k| k.id);
        let (starts, sorted) = (&self.starts, &self.kicks);
        let start_of = |id: u64| starts.binary_search_by_key(&id, |s| s.id).ok();
        let unknown = (0..p.len())
            .into_par_iter()
            .map(|i| p.id.get(i))
            .find_first(|&id| start_of(id).is_none());
        if let Some(id) = unknown {
            return Err(format!(
                "particle {id} has no state at the step start: its exchange with the gas is \
                 unknown"
            ));
        }
        let weight = p.weight;
        self.last.clear();
        self.last.par_extend((0..p.len()).into_par_iter().map(|i| {
            let id = p.id.get(i);
            let s = starts[start_of(id).expect("checked above")];
            let lo = sorted.partition_point(|k| k.id < id);
            let (mut dv, mut de) = (Vec3::zeros(), 0.0);
            for k in sorted[lo..].iter().take_while(|k| k.id == id) {
                dv += k.dv;
                de += k.de;
            }
            let x1 = p.pos[i];
            let m = species.get(p.species[i]).mass * weight;
            let e1 = specific_energy(p, species, i);
            Exchange {
                id,
                position: s.pos + 0.5 * (x1 - s.pos),
                momentum: -m * (p.vel[i] - s.vel - dt * g - dv),
                energy: -m * (e1 - s.e - g.dot(&(x1 - s.pos)) - de),
            }
        }));
        Ok(())
    }

    /// The last step's exchanges, one a particle, in the store's order at the step's end
    /// (before the boundaries).
    pub fn last(&self) -> &[Exchange] {
        &self.last
    }
}

/// Cells of rings about an axis along x, on which the exchanges are gathered as a gas
/// solver's sources: cell (i, j) spans x in [x0 + i hx, x0 + (i + 1) hx] and r in
/// [j hr, (j + 1) hr], with x measured along the axis from `center` and r the distance
/// from the axis; x fastest. Its volume is pi ((j + 1)^2 - j^2) hr^2 hx.
#[derive(Clone, Debug, PartialEq)]
pub struct RingGrid {
    /// A point of the axis (m).
    pub center: Vec3,
    /// The x range relative to `center` (m).
    pub x: [f64; 2],
    /// The outer radius (m).
    pub r_max: f64,
    /// Cells along x and r.
    pub n: [usize; 2],
}

impl RingGrid {
    /// The cell holding point `p` (m), if the grid does.
    pub fn cell_of(&self, p: &Vec3) -> Option<usize> {
        let d = p - self.center;
        let r = d.y.hypot(d.z);
        let fx = (d.x - self.x[0]) / (self.x[1] - self.x[0]) * self.n[0] as f64;
        let fr = r / self.r_max * self.n[1] as f64;
        let inside = (0.0..self.n[0] as f64).contains(&fx) && (0.0..self.n[1] as f64).contains(&fr);
        inside.then(|| fx as usize + self.n[0] * fr as usize)
    }

    /// The volume of a cell of row `j` (m^3).
    pub fn volume(&self, j: usize) -> f64 {
        let hx = (self.x[1] - self.x[0]) / self.n[0] as f64;
        let hr = self.r_max / self.n[1] as f64;
        let (a, b) = (j as f64 * hr, (j + 1) as f64 * hr);
        std::f64::consts::PI * (b * b - a * a) * hx
    }

    /// The cells.
    pub fn cells(&self) -> usize {
        self.n[0] * self.n[1]
    }
}

/// The exchanges of a sampling window gathered on a [`RingGrid`]: per cell, the axial
/// and radial momentum (N s) and the energy (J) the gas received, and the time sampled.
#[derive(Clone, Debug, PartialEq)]
pub struct Deposit {
    /// The grid.
    pub grid: RingGrid,
    /// Per cell: axial momentum, radial momentum (N s), energy (J).
    pub sums: Vec<[f64; 3]>,
    /// What was given outside the grid: axial and radial momentum (N s), energy (J).
    pub outside: [f64; 3],
    /// The time sampled (s).
    pub time: f64,
}

impl Deposit {
    /// An empty deposit on `grid`.
    pub fn new(grid: RingGrid) -> Self {
        let cells = grid.cells();
        Self {
            grid,
            sums: vec![[0.0; 3]; cells],
            outside: [0.0; 3],
            time: 0.0,
        }
    }

    /// Adds a step of `dt` (s) of exchanges, in their order (so the sums are the same bits
    /// on any thread count). The radial momentum is the momentum along the unit vector
    /// from the axis to the exchange's position (zero on the axis).
    pub fn add(&mut self, exchanges: &[Exchange], dt: f64) {
        for x in exchanges {
            let d = x.position - self.grid.center;
            let r = d.y.hypot(d.z);
            let radial = if r > 0.0 {
                (x.momentum.y * d.y + x.momentum.z * d.z) / r
            } else {
                0.0
            };
            let into = match self.grid.cell_of(&x.position) {
                Some(c) => &mut self.sums[c],
                None => &mut self.outside,
            };
            into[0] += x.momentum.x;
            into[1] += radial;
            into[2] += x.energy;
        }
        self.time += dt;
    }

    /// The deposit of both `self`'s and `other`'s steps (on the same grid).
    pub fn merged(&self, other: &Deposit) -> Deposit {
        assert_eq!(self.grid, other.grid, "deposits on one grid");
        Deposit {
            grid: self.grid.clone(),
            sums: self
                .sums
                .iter()
                .zip(&other.sums)
                .map(|(a, b)| std::array::from_fn(|k| a[k] + b[k]))
                .collect(),
            outside: std::array::from_fn(|k| self.outside[k] + other.outside[k]),
            time: self.time + other.time,
        }
    }

    /// The sources per unit volume and time: per cell S_x, S_r (N/m^3) and S_E (W/m^3),
    /// each sum over the time sampled and the cell's volume (zeros before any step).
    pub fn rates(&self) -> Vec<[f64; 3]> {
        let nx = self.grid.n[0];
        self.sums
            .iter()
            .enumerate()
            .map(|(c, s)| {
                let scale = if self.time > 0.0 {
                    1.0 / (self.time * self.grid.volume(c / nx))
                } else {
                    0.0
                };
                s.map(|v| v * scale)
            })
            .collect()
    }
}

/// The particles' sources handed to a gas that is solved here (two-way coupling): per
/// cell of `grid`, S_x and S_r (N/m^3) and S_E (W/m^3), as [`Deposit::rates`] gives them.
#[derive(Clone, Debug, PartialEq)]
pub struct GasSources {
    /// The cells (the gas solver's own, [`crate::plugin::GasField::source_grid`]).
    pub grid: RingGrid,
    /// Per cell: S_x, S_r (N/m^3), S_E (W/m^3).
    pub rate: Vec<[f64; 3]>,
    /// The gas state per cell the solve starts from, (density (kg/m^3), axial and radial
    /// velocity (m/s), pressure (Pa)): the field the particles ran in
    /// ([`crate::plugin::GasField::cell_states`]); `None` for the solver's own start.
    pub start: Option<Vec<[f64; 4]>>,
}
