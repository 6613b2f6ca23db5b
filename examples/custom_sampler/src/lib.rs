//! An out-of-tree dusty plugin crate. It adds, by name, to any binary that links it:
//!
//! - the normal sampler `cosine_power` (`cosine_power.rs`): a family between `isotropic`
//!   (power 0) and `bird` (power 1);
//! - the cross-section `power_law` (`power_law.rs`): sigma = pi d^2 (g_ref / g)^(2 nu),
//!   the variable-hard-sphere form;
//! - the restitution law `exponential_decay` (`exponential_decay.rs`): e falls from e0 at
//!   rest to e_min at high impact speed.
//!
//! A plugin is a config struct (what its case-file table deserializes into), the
//! `#[typetag::serde(name = ...)]` impl of the kind's config trait that builds the physics
//! object, and a `dusty::register_plugin!` line for `dusty plugins` and error messages.

mod cosine_power;
mod exponential_decay;
mod power_law;

pub use cosine_power::CosinePower;
pub use exponential_decay::ExponentialDecay;
pub use power_law::PowerLaw;
