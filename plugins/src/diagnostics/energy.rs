//! `energy`: the time series `energy.csv` with columns
//! `time,kinetic_energy,dissipated,pair_collisions,wall_collisions`: time (s), kinetic
//! energy of the real particles (J), kinetic energy dissipated by collisions since t = 0
//! (J, pairs plus walls), and the numbers of pair and wall collisions since t = 0
//! (computational events), one row at t = 0 and one per output interval.

use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::error::StateError;
use dusty_core::output::OutputDir;
use dusty_core::plugin::{Diagnostic, DiagnosticConfig, Frame, Needs};
use serde::{Deserialize, Serialize};

/// Config of `energy` (no parameters).
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnergyConfig {}

#[typetag::serde(name = "energy")]
impl DiagnosticConfig for EnergyConfig {
    fn build(&self, _ctx: &BuildCtx) -> Result<Box<dyn Diagnostic>, ParamError> {
        Ok(Box::new(Energy::default()))
    }
}
dusty_core::register_plugin!(
    Diagnostic,
    "energy",
    "energy.csv: kinetic energy, dissipated energy and collision counts over time"
);

/// The `energy` diagnostic.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Energy {
    /// Rows: time, kinetic energy, dissipated, pair collisions, wall collisions.
    pub rows: Vec<Vec<f64>>,
}

impl Diagnostic for Energy {
    fn save_state(&self) -> serde_json::Value {
        serde_json::json!(self.rows)
    }

    fn load_state(&mut self, state: &serde_json::Value) -> Result<(), StateError> {
        let rows: Vec<Vec<f64>> = serde_json::from_value(state.clone())
            .map_err(|e| StateError::new("energy", e.to_string()))?;
        if let Some(k) = rows.iter().position(|r| r.len() != 5) {
            return Err(StateError::new(
                "energy",
                format!("row {k} has {} values, not 5", rows[k].len()),
            ));
        }
        self.rows = rows;
        Ok(())
    }

    fn needs(&self) -> Needs {
        Needs {
            totals: true,
            ..Needs::default()
        }
    }

    fn record(&mut self, frame: &Frame<'_>) {
        if let (true, Some(t)) = (frame.output_due, frame.totals) {
            let c = frame.counts;
            self.rows.push(vec![
                frame.time,
                t.kinetic_energy,
                c.dissipated_pairs + c.dissipated_walls,
                c.pair_collisions as f64,
                c.wall_collisions as f64,
            ]);
        }
    }

    fn write(&self, out: &OutputDir) -> std::io::Result<()> {
        out.write_csv(
            "energy.csv",
            "time,kinetic_energy,dissipated,pair_collisions,wall_collisions",
            &self.rows,
        )
    }
}
