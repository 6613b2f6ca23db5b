//! The plugin traits: one file per kind, each with the physics trait (batch-oriented: a
//! call handles many particles) and its config trait (what a case-file table deserializes
//! into, selected by `type = "name"` through typetag, and built into the physics object).
//!
//! | file               | physics trait          | config trait                  |
//! |--------------------|------------------------|-------------------------------|
//! | `domain.rs`        | [`Domain`]             | [`DomainConfig`]              |
//! | `gas.rs`           | [`GasField`]           | [`GasFieldConfig`]            |
//! | `drag.rs`          | [`DragLaw`]            | [`DragLawConfig`]             |
//! | `heat.rs`          | [`HeatLaw`]            | [`HeatLawConfig`]             |
//! | `integrator.rs`    | [`ParticleIntegrator`] | [`IntegratorConfig`]          |
//! | `detector.rs`      | [`CollisionDetector`]  | [`CollisionDetectorConfig`]   |
//! | `sampler.rs`       | [`NormalSampler`]      | [`NormalSamplerConfig`]       |
//! | `cross_section.rs` | [`CrossSection`]       | [`CrossSectionConfig`]        |
//! | `collision.rs`     | [`CollisionModel`]     | [`CollisionModelConfig`]      |
//! | `restitution.rs`   | [`RestitutionLaw`]     | [`RestitutionLawConfig`]      |
//! | `obstacle.rs`      | [`Obstacle`]           | [`ObstacleConfig`]            |
//! | `wall.rs`          | [`WallModel`]          | [`WallModelConfig`]           |
//! | `diagnostic.rs`    | [`Diagnostic`]         | [`DiagnosticConfig`]          |
//!
//! The config traits are typetag trait objects with the tag `type`; each config struct
//! rejects unknown keys (`#[serde(deny_unknown_fields)]`) and returns a
//! [`crate::build::ParamError`] naming the key for a bad value.

mod collision;
mod cross_section;
mod detector;
mod diagnostic;
mod domain;
mod drag;
mod gas;
mod heat;
mod integrator;
mod obstacle;
mod restitution;
mod sampler;
mod wall;

pub use collision::*;
pub use cross_section::*;
pub use detector::*;
pub use diagnostic::*;
pub use domain::*;
pub use drag::*;
pub use gas::*;
pub use heat::*;
pub use integrator::*;
pub use obstacle::*;
pub use restitution::*;
pub use sampler::*;
pub use wall::*;

/// Declares a kind's config trait object as a [`crate::registry::PluginConfig`].
macro_rules! plugin_kind {
    ($cfg:ident, $kind:ident) => {
        impl $crate::registry::PluginConfig for dyn $cfg {
            const KIND: $crate::registry::Kind = $crate::registry::Kind::$kind;
        }
    };
}
pub(crate) use plugin_kind;
