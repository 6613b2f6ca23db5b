//! `sphere`: a sphere of radius R at `center`. A particle of radius a touches it when its
//! centre is at R + a from the sphere's centre: the contact time on the path
//! r(s) = r0 + r1 s + r2 s^2 is the first root of |r(s) - c|^2 = (R + a)^2 with the
//! particle approaching, found by the same solver as pair contacts (stable quadratic for
//! straight paths, bracketed quartic for curved ones), exact to rounding, and a tangent
//! path is no hit.
//!
//! Polar angles are measured from the stagnation point c - R x (the stream runs along +x):
//! theta = acos(-(p - c).x / |p - c|); the band between theta1 and theta2 has the area
//! 2 pi R^2 (cos theta1 - cos theta2).

use dusty_core::Vec3;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::event_loop::contact_time;
use dusty_core::math::Aabb;
use dusty_core::plugin::{
    Obstacle, ObstacleConfig, ObstacleParts, Segment, WallHit, WallModelConfig,
};
use dusty_core::registry::Plugin;
use dusty_core::units::Length;
use serde::{Deserialize, Serialize};

/// Config of `sphere`.
///
/// ```toml
/// [obstacle]
/// type = "sphere"
/// radius = "3 cm"
/// center = [0, 0, 0]
/// wall = { type = "restitution", normal = 0.5, tangential = 1.0 }
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereConfig {
    /// Radius R (m).
    pub radius: Length,
    /// Centre (m).
    #[serde(default)]
    pub center: [Length; 3],
    /// What a hit does.
    pub wall: Plugin<dyn WallModelConfig>,
}

#[typetag::serde(name = "sphere")]
impl ObstacleConfig for SphereConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<ObstacleParts, ParamError> {
        let radius = ctx.positive("radius", self.radius.si())?;
        let center = Vec3::from_fn(|k, _| self.center[k].si());
        let wall = self.wall.build(&ctx.child("wall"))?;
        Ok(ObstacleParts {
            body: std::sync::Arc::new(SphereObstacle { center, radius }),
            wall,
        })
    }
}
dusty_core::register_plugin!(
    Obstacle,
    "sphere",
    "a sphere: radius, center; exact contact times"
);

/// A sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereObstacle {
    /// Centre (m).
    pub center: Vec3,
    /// Radius (m).
    pub radius: f64,
}

impl Obstacle for SphereObstacle {
    fn first_hit(&self, seg: &Segment, radius: f64, s_max: f64) -> Option<WallHit> {
        let a0 = seg.r0 - self.center;
        // a path that stays farther than the contact distance: |r(s) - c| >= |a0| -
        // |r1| s - |r2| s^2 over [0, s_max] (the triangle inequality; the L1 norms of r1
        // and r2 bound theirs, and the test is squared: no square root), with a margin of
        // 1e-9 of the distance for rounding; most particles of a step end here
        let l1 = |v: &Vec3| v[0].abs() + v[1].abs() + v[2].abs();
        let reach = l1(&seg.r1) * s_max + l1(&seg.r2) * s_max * s_max;
        let near = (self.radius + radius) * (1.0 + 1e-9) + reach;
        if a0.norm_squared() > near * near {
            return None;
        }
        let v_eps = 1e-10 * seg.r1.norm();
        let s = contact_time(a0, seg.r1, seg.r2, self.radius + radius, s_max, v_eps)?;
        let center = seg.position(s);
        let d = center - self.center;
        let normal = d / d.norm();
        Some(WallHit {
            s,
            center,
            point: self.center + self.radius * normal,
            normal,
        })
    }

    fn signed_distance(&self, point: &Vec3) -> f64 {
        (point - self.center).norm() - self.radius
    }

    fn closest_point(&self, point: &Vec3) -> Vec3 {
        self.center + self.radius * self.normal_at(point)
    }

    fn normal_at(&self, point: &Vec3) -> Vec3 {
        let d = point - self.center;
        let n = d.norm();
        if n == 0.0 { -Vec3::x() } else { d / n }
    }

    fn aabb(&self) -> Aabb {
        Aabb::new(
            self.center - Vec3::repeat(self.radius),
            self.center + Vec3::repeat(self.radius),
        )
    }

    fn volume(&self) -> f64 {
        4.0 / 3.0 * std::f64::consts::PI * self.radius.powi(3)
    }

    fn reference_length(&self) -> f64 {
        self.radius
    }

    fn polar_angle(&self, point: &Vec3) -> f64 {
        let d = point - self.center;
        let n = d.norm();
        if n == 0.0 {
            0.0
        } else {
            (-d.x / n).clamp(-1.0, 1.0).acos()
        }
    }

    fn band_area(&self, lo: f64, hi: f64) -> f64 {
        2.0 * std::f64::consts::PI * self.radius * self.radius * (lo.cos() - hi.cos())
    }

    /// Rings of constant polar angle theta = k pi / 90 about the stream axis (the
    /// stagnation point at theta = 0, upstream), 72 points per ring: 2 x 72 x 89 + ...
    /// triangles, fans at the two poles.
    fn surface_mesh(&self) -> Option<(Vec<Vec3>, Vec<[u32; 3]>)> {
        const RINGS: usize = 90;
        const AROUND: usize = 72;
        let (c, r) = (self.center, self.radius);
        let mut v = vec![c - r * Vec3::x()];
        for k in 1..RINGS {
            let th = std::f64::consts::PI * k as f64 / RINGS as f64;
            for m in 0..AROUND {
                let ph = std::f64::consts::TAU * m as f64 / AROUND as f64;
                v.push(c + r * Vec3::new(-th.cos(), th.sin() * ph.cos(), th.sin() * ph.sin()));
            }
        }
        v.push(c + r * Vec3::x());
        let ring = |k: usize, m: usize| (1 + (k - 1) * AROUND + m % AROUND) as u32;
        let mut t = Vec::new();
        for m in 0..AROUND {
            t.push([0, ring(1, m + 1), ring(1, m)]);
        }
        for k in 1..RINGS - 1 {
            for m in 0..AROUND {
                let (a, b) = (ring(k, m), ring(k, m + 1));
                let (c2, d) = (ring(k + 1, m), ring(k + 1, m + 1));
                t.push([a, b, d]);
                t.push([a, d, c2]);
            }
        }
        let last = (v.len() - 1) as u32;
        for m in 0..AROUND {
            t.push([last, ring(RINGS - 1, m), ring(RINGS - 1, m + 1)]);
        }
        Some((v, t))
    }
}
