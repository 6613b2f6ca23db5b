//! `collision_angles`: the histogram `collision_angles.csv` of the angle between the
//! relative velocity and the line of centres (for DSMC: the sampled normal) at each pair
//! collision, 0 to 90 degrees in `bins` equal bins (default 18), with columns
//! `angle_lo_deg,angle_hi_deg,count,fraction` (the paper's figure 3). An approaching pair
//! has an angle in [0, 90) degrees; a head-on collision has angle 0.
//!
//! For isotropic hard spheres the density of the angle chi is sin(2 chi) (derived: the
//! impact parameter b = D sin chi is distributed with density 2b/D^2), so the fraction in
//! [a, b] is (cos 2a - cos 2b)/2.

use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::error::StateError;
use dusty_core::output::OutputDir;
use dusty_core::plugin::{Diagnostic, DiagnosticConfig, Frame, Needs};
use serde::{Deserialize, Serialize};

fn bins() -> u32 {
    18
}

/// Config of `collision_angles`.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollisionAnglesConfig {
    /// Number of bins from 0 to 90 degrees.
    #[serde(default = "bins")]
    pub bins: u32,
}

#[typetag::serde(name = "collision_angles")]
impl DiagnosticConfig for CollisionAnglesConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn Diagnostic>, ParamError> {
        if !(1..=10_000).contains(&self.bins) {
            return Err(ctx.error("bins", format!("must lie in [1, 10000], got {}", self.bins)));
        }
        Ok(Box::new(CollisionAngles::new(self.bins as usize)))
    }
}
dusty_core::register_plugin!(
    Diagnostic,
    "collision_angles",
    "collision_angles.csv: histogram of the angle between relative velocity and normal"
);

/// The `collision_angles` diagnostic.
#[derive(Clone, Debug, PartialEq)]
pub struct CollisionAngles {
    /// Counts per bin.
    pub counts: Vec<u64>,
}

impl CollisionAngles {
    /// An empty histogram of `bins` bins.
    pub fn new(bins: usize) -> Self {
        Self {
            counts: vec![0; bins],
        }
    }

    /// The bin of an angle whose cosine is `c` (clamped into 0..90 degrees).
    pub fn bin(&self, c: f64) -> usize {
        let deg = c.clamp(-1.0, 1.0).acos().to_degrees();
        let n = self.counts.len();
        ((deg / 90.0 * n as f64).floor().max(0.0) as usize).min(n - 1)
    }
}

impl Diagnostic for CollisionAngles {
    fn save_state(&self) -> serde_json::Value {
        serde_json::json!(self.counts)
    }

    fn load_state(&mut self, state: &serde_json::Value) -> Result<(), StateError> {
        let c: Vec<u64> = serde_json::from_value(state.clone())
            .map_err(|e| StateError::new("collision_angles", e.to_string()))?;
        if c.len() != self.counts.len() {
            return Err(StateError::new("collision_angles", "bin count differs"));
        }
        self.counts = c;
        Ok(())
    }

    fn needs(&self) -> Needs {
        Needs {
            pair_events: true,
            ..Needs::default()
        }
    }

    fn record(&mut self, frame: &Frame<'_>) {
        for e in &frame.log.pairs {
            let b = self.bin(e.cos_angle);
            self.counts[b] += 1;
        }
    }

    fn write(&self, out: &OutputDir) -> std::io::Result<()> {
        let n = self.counts.len() as f64;
        let total: u64 = self.counts.iter().sum();
        let rows: Vec<Vec<f64>> = self
            .counts
            .iter()
            .enumerate()
            .map(|(k, &c)| {
                vec![
                    90.0 * k as f64 / n,
                    90.0 * (k + 1) as f64 / n,
                    c as f64,
                    if total > 0 {
                        c as f64 / total as f64
                    } else {
                        0.0
                    },
                ]
            })
            .collect();
        out.write_csv(
            "collision_angles.csv",
            "angle_lo_deg,angle_hi_deg,count,fraction",
            &rows,
        )
    }
}
