//! Case files: their schema (`case.rs`), reading them with located errors (`load.rs`),
//! plugin selections from TOML values (`plugin_value.rs`), the resolved case written back
//! (`resolved.rs`), particle files (`particles_file.rs`) and the error type (`error.rs`).
//! This module is the only one of core that uses the `toml` crate: physics code never
//! sees TOML; it gets the configs deserialized here, each table built into its object by
//! its config's `build` through [`crate::build::BuildCtx`].

mod case;
mod error;
mod load;
mod particles_file;
mod plugin_value;
mod resolved;

pub use case::*;
pub use error::InputError;
pub(crate) use load::split_key_lines;
pub use load::{LoadedCase, line_of_path, load, parse};
pub use particles_file::{InitialParticles, parse_particles, read_particles};
pub(crate) use plugin_value::plugin_from_unordered_map;
pub use resolved::resolved_text;
