//! Case files: their schema (`case.rs`), reading them with located errors (`load.rs`),
//! and the error type (`error.rs`). Physics code never sees TOML: it gets the configs
//! deserialized here and built through [`crate::build::BuildCtx`].

mod case;
mod error;
mod load;
mod particles_file;

pub use case::*;
pub use error::InputError;
pub(crate) use load::split_key_lines;
pub use load::{LoadedCase, line_of_path, load, parse};
pub use particles_file::{InitialParticles, parse_particles, read_particles};
