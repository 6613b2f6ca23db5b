//! dusty-core: the core of dusty, a simulator of the particles of a supersonic dusty gas
//! flow around an obstacle (Vinnikov, Reviznikov, Sposobin; see `shared/paper`).
//!
//! What lives here (one module each):
//!
//! - [`math`], [`units`], [`rng`]: vectors and sums, quantities with units in case files,
//!   keyed random streams;
//! - [`particles`], [`species`]: the structure-of-arrays particle store and the species
//!   table;
//! - [`plugin`]: the traits every model implements (domain, gas, drag, heat, integrator,
//!   collision detector, normal sampler, collision model, restitution law, obstacle, wall
//!   model, diagnostic), each with its typetag config trait;
//! - [`registry`]: names of plugins, their lookup and listing;
//! - [`input`], [`build`]: case files and building physics objects from them;
//! - [`scene`], [`fill`], [`sim`], [`events`], [`work`]: the scene, the initial fill, the
//!   step loop, the event log and the work counters;
//! - [`ntc`]: the NTC DSMC collision loop and its plug points (pair selection,
//!   cross-section, acceptance, normal sampler, collision model);
//! - [`event_loop`]: the event-driven DEM loop and its plug points (contact prediction,
//!   the broad phase's cell size, what a pair event does);
//! - [`walls`]: hits on the obstacle (shared by every collision method);
//! - [`exchange`]: what the particles exchange with the gas over a step (two-way coupling);
//! - [`output`], [`runner`], [`coupling`]: atomic output files, a whole run, and the
//!   iterations of a two-way coupled run;
//! - [`ids`]: the particle id column (4 bytes an id while they fit);
//! - [`parallel`]: keeping the pool's workers awake through a step;
//! - [`air`]: the standard atmosphere and perfect-gas relations;
//! - [`error`]: error types.
//!
//! The models themselves are in the crate `dusty-plugins`; a binary must link it (name it
//! in code) for the registry to hold them.

#![warn(missing_docs)]

pub mod air;
pub mod build;
pub mod checkpoint;
pub mod coupling;
pub mod error;
pub mod event_loop;
pub mod events;
pub mod exchange;
pub mod fill;
pub mod ids;
pub mod input;
pub mod math;
pub mod ntc;
pub mod output;
pub mod parallel;
pub mod particles;
pub mod plugin;
pub mod registry;
pub mod reorder;
pub mod rng;
pub mod runner;
pub mod scene;
pub mod sim;
pub mod species;
pub mod units;
pub mod vtk;
pub mod walls;
pub mod work;

pub use inventory;
pub use math::Vec3;
pub use serde;
pub use typetag;
