//! Domains: `box` (a boundary condition per face) and `periodic_box` (periodic on every
//! face), both building a [`BoxDomain`]; `sector` (a wedge about the x axis with
//! rotationally periodic sides) builds a [`Sector`].

mod box_domain;
mod periodic_box;
mod sector;

pub use box_domain::{BoxConfig, BoxDomain, Faces};
pub use periodic_box::PeriodicBoxConfig;
pub use sector::{Sector, SectorConfig, SectorFaces};
