//! The obstacle: the body in the stream that particles hit.
//!
//! The stream runs along +x; the stagnation point of a body faces -x; polar angles on the
//! body are measured from it.

use crate::build::{BuildCtx, ParamError};
use crate::math::{Aabb, Vec3};
use crate::plugin::{Segment, WallModel};
use std::fmt;

/// The contact of a moving sphere with the obstacle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallHit {
    /// Time of contact after the segment start (s).
    pub s: f64,
    /// Centre of the particle at contact (m).
    pub center: Vec3,
    /// Contact point on the surface (m).
    pub point: Vec3,
    /// Outward unit normal of the surface at the contact point.
    pub normal: Vec3,
}

/// The body's geometry.
pub trait Obstacle: Send + Sync + fmt::Debug {
    /// The first contact with s in (0, s_max] of a sphere of radius `radius` (m) whose
    /// centre moves along `seg` while approaching the surface; `None` if there is none.
    fn first_hit(&self, seg: &Segment, radius: f64, s_max: f64) -> Option<WallHit>;

    /// Signed distance of `point` from the surface (m): positive outside, negative inside.
    fn signed_distance(&self, point: &Vec3) -> f64;

    /// The surface point nearest to `point` (m).
    fn closest_point(&self, point: &Vec3) -> Vec3;

    /// The outward unit normal of the surface at the point nearest to `point`.
    fn normal_at(&self, point: &Vec3) -> Vec3;

    /// Bounding box (m).
    fn aabb(&self) -> Aabb;

    /// Volume (m^3).
    fn volume(&self) -> f64;

    /// Reference length R (m): the radius of a sphere, the half-width of other bodies.
    fn reference_length(&self) -> f64;

    /// Polar angle (rad) of a surface point from the stagnation point.
    fn polar_angle(&self, point: &Vec3) -> f64;

    /// Surface area (m^2) between polar angles `lo` and `hi` (rad).
    fn band_area(&self, lo: f64, hi: f64) -> f64;
}

/// A built obstacle: geometry and wall model.
#[derive(Debug)]
pub struct ObstacleParts {
    /// The geometry.
    pub body: Box<dyn Obstacle>,
    /// What a hit does.
    pub wall: Box<dyn WallModel>,
}

/// Config of an [`Obstacle`] (`[obstacle]`).
#[typetag::serde(tag = "type")]
pub trait ObstacleConfig: fmt::Debug + Send + Sync {
    /// Builds the obstacle and its wall model.
    fn build(&self, ctx: &BuildCtx) -> Result<ObstacleParts, ParamError>;
}
super::plugin_kind!(ObstacleConfig, Obstacle);
