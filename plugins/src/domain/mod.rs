//! Domains: `box` (a boundary condition per face) and `periodic_box` (periodic on every
//! face). Both build a [`BoxDomain`].

mod box_domain;
mod periodic_box;

pub use box_domain::{BoxConfig, BoxDomain, Faces};
pub use periodic_box::PeriodicBoxConfig;
