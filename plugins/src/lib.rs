//! dusty-plugins: the built-in models of dusty, one model per file, each registering
//! itself by name (`#[typetag::serde(name = ...)]` on its config plus
//! `dusty_core::register_plugin!`). `dusty plugins` lists them.
//!
//! | folder         | kind                | plugins                  |
//! |----------------|---------------------|--------------------------|
//! | `domain/`      | domain              | `box`, `periodic_box`    |
//! | `gas/`         | gas field           | `none`, `uniform`, `shock_layer`, `grid` |
//! | `drag/`        | drag law            | `stokes`, `henderson`, `loth` |
//! | `heat/`        | heat law            | `ranz_marshall`, `kavanau` |
//! | `integrator/`  | integrator          | `exponential`            |
//! | `collisions/`  | collision detector  | `none`, `dem_exact`, `dem_probe`, `dsmc_ntc` |
//! | `samplers/`    | normal sampler      | `centers`, `isotropic`, `bird` |
//! | `cross_sections/` | cross-section    | `hard_sphere`            |
//! | `obstacles/`   | obstacle            | `sphere`, `cuboid`, `cylinder`, `cone`, `compound`, `mesh` |
//! | `walls/`       | wall model          | `restitution`, `hard_sphere_wall` |
//! | `models/`      | collision model     | `hard_sphere`            |
//! | `restitution/` | restitution law     | `constant`, `thornton`   |
//! | `diagnostics/` | diagnostic          | `energy`, `collision_angles`, `surface`, `concentration` |
//!
//! A binary that needs the plugins must name this crate in code (`use dusty_plugins as _;`
//! or call [`link`]); otherwise the linker drops the registrations.

#![warn(missing_docs)]

pub mod collisions;
pub mod cross_sections;
pub mod diagnostics;
pub mod domain;
pub mod drag;
pub mod gas;
pub mod heat;
pub mod integrator;
pub mod models;
pub mod obstacles;
pub mod restitution;
pub mod samplers;
pub mod walls;

/// Does nothing; calling it guarantees that this crate, and with it every registration,
/// is linked into the binary.
#[inline(never)]
pub fn link() {}
