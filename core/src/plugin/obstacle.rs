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

    /// [`first_hit`](Obstacle::first_hit) of a batch: of sphere k of radius `radius[k]`
    /// (m) along `segs[k]` within `s_max[k]` (s); a `radius` or `s_max` of one value
    /// stands for every path. Appends `(k, hit)` to `hits` for each path that hits, in
    /// the order of `segs`. The default asks `first_hit` path by path (a static call in
    /// each implementation).
    fn first_hits(
        &self,
        segs: &[Segment],
        radius: &[f64],
        s_max: &[f64],
        hits: &mut Vec<(usize, WallHit)>,
    ) {
        let at = |v: &[f64], k: usize| if v.len() == 1 { v[0] } else { v[k] };
        for (k, seg) in segs.iter().enumerate() {
            if let Some(h) = self.first_hit(seg, at(radius, k), at(s_max, k)) {
                hits.push((k, h));
            }
        }
    }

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

    /// A triangulation of the surface, vertices (m) and triangles as vertex indices
    /// (counter-clockwise seen from outside), for output (the `surface` diagnostic's
    /// `surface.vtp`); None where the body offers none.
    fn surface_mesh(&self) -> Option<(Vec<Vec3>, Vec<[u32; 3]>)> {
        None
    }

    /// The fraction of the box `cell` outside the body: 1 or 0 when the surface is farther
    /// from the box's centre than its half diagonal (the signed distance decides), else the
    /// fraction of the centres of 6 x 6 x 6 sub-boxes that lie outside (a cut box's
    /// fraction to about 1/12, usually far better).
    ///
    /// ```
    /// # use dusty_core::math::{Aabb, Vec3};
    /// # use dusty_core::plugin::{Obstacle, Segment, WallHit};
    /// # #[derive(Debug)] struct HalfSpace;
    /// # impl Obstacle for HalfSpace {
    /// #     fn first_hit(&self, _: &Segment, _: f64, _: f64) -> Option<WallHit> { None }
    /// #     fn signed_distance(&self, p: &Vec3) -> f64 { -p.x }
    /// #     fn closest_point(&self, p: &Vec3) -> Vec3 { Vec3::new(0.0, p.y, p.z) }
    /// #     fn normal_at(&self, _: &Vec3) -> Vec3 { -Vec3::x() }
    /// #     fn aabb(&self) -> Aabb { Aabb::new(Vec3::zeros(), Vec3::repeat(1.0)) }
    /// #     fn volume(&self) -> f64 { 1.0 }
    /// #     fn reference_length(&self) -> f64 { 1.0 }
    /// #     fn polar_angle(&self, _: &Vec3) -> f64 { 0.0 }
    /// #     fn band_area(&self, _: f64, _: f64) -> f64 { 0.0 }
    /// # }
    /// // the body fills x > 0: a unit box from x = -2/3 to 1/3 is two-thirds fluid
    /// let cell = Aabb::new(Vec3::new(-2.0 / 3.0, 0.0, 0.0), Vec3::new(1.0 / 3.0, 1.0, 1.0));
    /// assert!((HalfSpace.fluid_fraction(&cell) - 2.0 / 3.0).abs() < 1e-12);
    /// assert_eq!(HalfSpace.fluid_fraction(&Aabb::new(Vec3::repeat(-3.0), Vec3::repeat(-2.0))), 1.0);
    /// ```
    fn fluid_fraction(&self, cell: &Aabb) -> f64 {
        let c = 0.5 * (cell.min + cell.max);
        let size = cell.max - cell.min;
        let d = self.signed_distance(&c);
        if d.abs() > 0.5 * size.norm() {
            return if d > 0.0 { 1.0 } else { 0.0 };
        }
        const SUB: usize = 6;
        let mut outside = 0usize;
        for i in 0..SUB {
            for j in 0..SUB {
                for k in 0..SUB {
                    let f = |m: usize| (m as f64 + 0.5) / SUB as f64;
                    let p = cell.min + Vec3::new(f(i) * size.x, f(j) * size.y, f(k) * size.z);
                    if self.signed_distance(&p) > 0.0 {
                        outside += 1;
                    }
                }
            }
        }
        outside as f64 / (SUB * SUB * SUB) as f64
    }
}

/// A built obstacle: geometry and wall model.
#[derive(Debug)]
pub struct ObstacleParts {
    /// The geometry.
    pub body: std::sync::Arc<dyn Obstacle>,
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
