//! `dsmc_ntc`: No-Time-Counter DSMC with a pluggable collision-normal sampler (engine in
//! `dsmc/`).

use crate::cross_sections::HardSphereCrossSection;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::ntc::{CellSpec, Dsmc, Remainder};
use dusty_core::plugin::{
    CollisionDetector, CollisionDetectorConfig, CollisionModelConfig, CrossSectionConfig,
    NormalSamplerConfig,
};
use dusty_core::registry::Plugin;
use dusty_core::units::{Length, Ratio};
use serde::{Deserialize, Serialize};

fn default_factor() -> Ratio {
    Ratio::new(1.0)
}

fn default_sort_every() -> u32 {
    8
}

/// Config of `dsmc_ntc`.
///
/// ```toml
/// [collisions]
/// type = "dsmc_ntc"
/// sampler = { type = "bird" }          # centers | isotropic | bird | a plugin's
/// model = { type = "hard_sphere", restitution = 0.5 }
/// cross_section = { type = "hard_sphere" }  # sigma g of a pair (the default)
/// cell_size = "50 um"                  # or cells = [20, 20, 20]
/// factor = 1.0                         # F, real particles per computational one
/// remainder = "carry"                  # or "random"
/// sort_every = 8                       # steps between reorderings of the store by cell
///                                      # (at most; sooner where the store is small)
/// reorder_memory = 5.0                 # bytes a particle a reordering may take
/// max_attempts = 1000                  # collision attempts a particle of a cell in one
///                                      # step before the run stops
/// batch = 64                           # attempts given to the plug points at once, at
///                                      # most (the results do not depend on it)
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DsmcNtcConfig {
    /// The collision-normal sampler.
    pub sampler: Plugin<dyn NormalSamplerConfig>,
    /// The collision model.
    pub model: Plugin<dyn CollisionModelConfig>,
    /// The cross-section (default `hard_sphere`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cross_section: Option<Plugin<dyn CrossSectionConfig>>,
    /// Target cell edge (m); the cells tile the domain box.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell_size: Option<Length>,
    /// Cells per axis, instead of `cell_size`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cells: Option<[u32; 3]>,
    /// F >= 1.
    #[serde(default = "default_factor")]
    pub factor: Ratio,
    /// What to do with the fractional attempt count.
    #[serde(default)]
    pub remainder: Remainder,
    /// Steps between reorderings of the store by cell, at most (sooner where the
    /// reordering would take more than `reorder_memory`); 0 never reorders.
    #[serde(default = "default_sort_every")]
    pub sort_every: u32,
    /// The most working memory of a reordering of the store (bytes a particle, >= 0;
    /// default 5, which keeps a one-species store at 64 bytes a particle at its peak).
    #[serde(default = "default_reorder_memory")]
    pub reorder_memory: f64,
    /// The most collision attempts a cell may draw in one step, per particle in it
    /// (> 0; default 1000): more means a step far too long for the collision rate, and
    /// the run stops with an error naming the cell rather than loop through them.
    #[serde(default = "max_attempts")]
    pub max_attempts: Ratio,
    /// Attempts of a cell given to the cross-section, acceptance, sampler and collision
    /// model at once, at most (>= 1; default 64); a batch also ends before an attempt
    /// that shares a particle with an earlier one of it, so the results do not depend on
    /// it.
    #[serde(default = "default_batch")]
    pub batch: u32,
}

fn default_batch() -> u32 {
    dusty_core::ntc::BATCH as u32
}

fn max_attempts() -> Ratio {
    Ratio::new(dusty_core::ntc::MAX_ATTEMPTS)
}

fn default_reorder_memory() -> f64 {
    dusty_core::ntc::REORDER_BYTES
}

#[typetag::serde(name = "dsmc_ntc")]
impl CollisionDetectorConfig for DsmcNtcConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn CollisionDetector>, ParamError> {
        let f = ctx.at_least("factor", self.factor.si(), 1.0)?;
        let cells = match (self.cell_size, self.cells) {
            (Some(h), None) => CellSpec::Size(ctx.positive("cell_size", h.si())?),
            (None, Some(n)) => {
                if n.contains(&0) {
                    return Err(ctx.error(
                        "cells",
                        format!("every count must be at least 1, got {n:?}"),
                    ));
                }
                CellSpec::Count(n.map(|c| c as usize))
            }
            (Some(_), Some(_)) => {
                return Err(ctx.error("cells", "give `cell_size` or `cells`, not both"));
            }
            (None, None) => {
                return Err(ctx.error(
                    "cell_size",
                    "missing: give `cell_size` (m) or `cells` (per axis); a cell should hold about 20 particles",
                ));
            }
        };
        let sampler = self.sampler.build(&ctx.child("sampler"))?;
        let model = self.model.build(&ctx.child("model"))?;
        let cross_section = match &self.cross_section {
            Some(c) => c.build(&ctx.child("cross_section"))?,
            None => Box::new(HardSphereCrossSection),
        };
        let plugs = (cross_section, sampler, model);
        let mut dsmc = Dsmc::new(f, self.remainder, self.sort_every, cells, plugs);
        // the cells' state (32 to 40 bytes a cell) is visited every step: the run's bound
        // on particles holds for the cells too
        if let Some(b) = &ctx.scene.bounds {
            let size = b.size();
            let n = dsmc.cell_counts(&size);
            let total = n.iter().fold(1.0, |a, &c| a * c as f64);
            if total > ctx.scene.max_particles as f64 {
                let key = if self.cell_size.is_some() {
                    "cell_size"
                } else {
                    "cells"
                };
                return Err(ctx.error(
                    key,
                    format!(
                        "makes {n:?} = {total:.3e} cells over the domain's {:e} x {:e} x {:e} m, \
                         more than [run] max_particles = {} (every step visits every cell, 32 to 40 bytes \
                         each); take larger cells (a cell should hold about 20 \
                         particles) or raise max_particles",
                        size.x,
                        size.y,
                        size.z,
                        ctx.scene.max_particles
                    ),
                ));
            }
        }
        dsmc.reorder_bytes = ctx.non_negative("reorder_memory", self.reorder_memory)?;
        dsmc.max_attempts = ctx.positive("max_attempts", self.max_attempts.si())?;
        if self.batch == 0 {
            return Err(ctx.error("batch", "must be at least 1 (attempts a batch), got 0"));
        }
        dsmc.batch = self.batch as usize;
        Ok(Box::new(dsmc))
    }
}
dusty_core::register_plugin!(
    CollisionDetector,
    "dsmc_ntc",
    "No-Time-Counter DSMC: cell-wise statistical trials, pluggable collision-normal sampler"
);
