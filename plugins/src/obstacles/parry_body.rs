//! Obstacles of any parry3d-f64 shape: what `cuboid`, `cylinder`, `cone`, `compound` and
//! `mesh` build.
//!
//! Contact of a particle of radius a: the ball of radius a cast along the path against the
//! shape (parry's `cast_shapes`; for a straight path the time at which the ball's centre
//! reaches distance a from the surface, to the cast's tolerance). A curved path is cut
//! into chords short enough that the parabola's sag on each is below 1e-6 a, and the first
//! chord with a hit gives the contact. Either way the time is then refined on the true
//! path: a bracket where the clearance (point-surface distance minus a) changes sign, and
//! bisection to the last bits. A path that starts on the surface and leaves it, or a cast
//! touching within its tolerance a path that passes by, moves the search on.
//!
//! Polar angles are measured about `reference` (the body's centre unless given) from the
//! stagnation direction -x. Band areas come from the shape's triangulated surface, each
//! triangle sampled at 36 points into 3600 bins of polar angle.

use dusty_core::Vec3;
use dusty_core::math::Aabb;
use dusty_core::plugin::{Obstacle, Segment, WallHit};
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::{ShapeCastOptions, cast_shapes};
use parry3d_f64::shape::{Ball, SharedShape};

#[inline]
pub(crate) fn dv(v: &Vec3) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

#[inline]
pub(crate) fn nv(v: Vector) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

/// Fine bins of polar angle for band areas.
const BINS: usize = 3600;

/// A body of any parry shape.
#[derive(Clone)]
pub struct ParryBody {
    shape: SharedShape,
    pose: Pose,
    reference: Vec3,
    length: f64,
    volume: f64,
    aabb: Aabb,
    /// Cumulative surface area by polar angle: `areas[k]` between 0 and k pi / BINS.
    cumulative: Vec<f64>,
    /// The surface triangles in the world frame (m), for output.
    mesh: (Vec<Vec3>, Vec<[u32; 3]>),
}

impl std::fmt::Debug for ParryBody {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParryBody")
            .field("reference", &self.reference)
            .field("length", &self.length)
            .field("volume", &self.volume)
            .field("aabb", &self.aabb)
            .finish()
    }
}

impl ParryBody {
    /// A body of `shape` at `pose`, whose surface is the triangles `(vertices, indices)` in
    /// the shape's frame, with `volume` (m^3), reference length (m) and the centre of its
    /// polar angles.
    pub fn new(
        shape: SharedShape,
        pose: Pose,
        surface: (Vec<Vector>, Vec<[u32; 3]>),
        volume: f64,
        length: f64,
        reference: Vec3,
    ) -> Self {
        let bb = shape.compute_aabb(&pose);
        let aabb = Aabb::new(nv(bb.mins), nv(bb.maxs));
        let mut bins = vec![0.0; BINS];
        let (vtx, idx) = surface;
        for t in &idx {
            let [a, b, c] = t.map(|k| nv(pose.transform_point(vtx[k as usize])));
            // the triangle halved across its longest edge until each piece spans less
            // than 1 degree of polar angle (a long thin triangle, a cone's from apex to
            // rim or a base's from rim to rim, spans tens of degrees), each piece's area
            // spread evenly over the polar angles it spans
            let mut stack = vec![(a, b, c, 0u32)];
            while let Some((a, b, c, depth)) = stack.pop() {
                // the span over corners and edge midpoints (a chord of a disk about the
                // axis has its extreme polar angle inside, not at its ends)
                let th = [a, b, c, 0.5 * (a + b), 0.5 * (b + c), 0.5 * (c + a)]
                    .map(|p| polar(&reference, &p));
                let lo = th.iter().fold(f64::INFINITY, |m, &t| m.min(t));
                let hi = th.iter().fold(f64::NEG_INFINITY, |m, &t| m.max(t));
                if hi - lo < 1f64.to_radians() || depth >= 24 {
                    let piece = 0.5 * (b - a).cross(&(c - a)).norm();
                    let bin = |t: f64| t / std::f64::consts::PI * BINS as f64;
                    let (x0, x1) = (bin(lo), bin(hi));
                    let (k0, k1) = ((x0 as usize).min(BINS - 1), (x1 as usize).min(BINS - 1));
                    if k0 == k1 {
                        bins[k0] += piece;
                    } else {
                        for (k, slot) in bins.iter_mut().enumerate().take(k1 + 1).skip(k0) {
                            let overlap = (x1.min(k as f64 + 1.0) - x0.max(k as f64)).max(0.0);
                            *slot += piece * overlap / (x1 - x0);
                        }
                    }
                    continue;
                }
                let (ab, bc, ca) = ((b - a).norm(), (c - b).norm(), (a - c).norm());
                let (a, b, c) = if ab >= bc && ab >= ca {
                    (a, b, c)
                } else if bc >= ca {
                    (b, c, a)
                } else {
                    (c, a, b)
                };
                let m = 0.5 * (a + b);
                stack.push((a, m, c, depth + 1));
                stack.push((m, b, c, depth + 1));
            }
        }
        let mut cumulative = vec![0.0; BINS + 1];
        for k in 0..BINS {
            cumulative[k + 1] = cumulative[k] + bins[k];
        }
        let world = vtx.iter().map(|&v| nv(pose.transform_point(v))).collect();
        Self {
            mesh: (world, idx),
            shape,
            pose,
            reference,
            length,
            volume,
            aabb,
            cumulative,
        }
    }

    fn area_below(&self, th: f64) -> f64 {
        let x = (th / std::f64::consts::PI).clamp(0.0, 1.0) * BINS as f64;
        let k = (x as usize).min(BINS - 1);
        let f = x - k as f64;
        self.cumulative[k] + f * (self.cumulative[k + 1] - self.cumulative[k])
    }

    /// The straight cast of a ball of radius `a` from `r0` at velocity `v`, up to `s_max`.
    fn cast(&self, r0: &Vec3, v: &Vec3, a: f64, s_max: f64) -> Option<f64> {
        let ball = Ball::new(a);
        let options = ShapeCastOptions {
            max_time_of_impact: s_max,
            target_distance: 0.0,
            stop_at_penetration: false,
            compute_impact_geometry_on_penetration: true,
        };
        cast_shapes(
            &Pose::from_translation(dv(r0)),
            dv(v),
            &ball,
            &self.pose,
            Vector::ZERO,
            self.shape.as_ref(),
            options,
        )
        .ok()
        .flatten()
        .map(|h| h.time_of_impact)
    }

    fn distance(&self, p: &Vec3) -> f64 {
        self.shape.distance_to_point(&self.pose, dv(p), true)
    }

    /// The first time in `[start, s_max]` at which a cast (straight, or along chords of a
    /// curved path) says the ball of radius `a` touches the shape: a candidate to refine.
    fn candidate(&self, seg: &Segment, a: f64, start: f64, s_max: f64) -> Option<f64> {
        let span = s_max - start;
        if span <= 0.0 {
            return None;
        }
        if seg.r2 == Vec3::zeros() {
            return self
                .cast(&seg.position(start), &seg.r1, a, span)
                .map(|t| start + t);
        }
        // chords with a sag r2 h^2 / 4 below 1e-6 a
        let sag = seg.r2.norm() * span * span / 4.0;
        let pieces = ((sag / (1e-6 * a)).sqrt().ceil() as usize).clamp(1, 256);
        let h = span / pieces as f64;
        (0..pieces).find_map(|k| {
            let s0 = start + k as f64 * h;
            let (p0, p1) = (seg.position(s0), seg.position(s0 + h));
            self.cast(&p0, &((p1 - p0) / h), a, h).map(|t| s0 + t)
        })
    }

    /// The contact near a candidate time `s`: a bracket in `[s_lo, s_hi]` where the
    /// clearance (distance - a) goes from positive to not, then bisection to the last bits
    /// (the returned time is the bracket's outer end: clearance > 0 by a rounding error at
    /// most). `None` when the clearance does not change sign near `s` (a cast's tolerance
    /// touching a path that passes by or recedes).
    fn refine(&self, seg: &Segment, a: f64, s: f64, s_lo: f64, s_hi: f64) -> Option<f64> {
        let f = |t: f64| self.distance(&seg.position(t)) - a;
        let speed = seg.velocity(s).norm().max(f64::MIN_POSITIVE);
        let mut step = (1e-6 * a.max(self.length * 1e-9)) / speed;
        let (mut lo, mut hi) = ((s - step).max(s_lo), (s + step).min(s_hi));
        loop {
            let (flo, fhi) = (f(lo), f(hi));
            if flo > 0.0 && fhi <= 0.0 {
                break;
            }
            if (flo <= 0.0 && lo == s_lo) || (fhi > 0.0 && hi == s_hi) || step > s_hi - s_lo {
                return None;
            }
            step *= 4.0;
            if flo <= 0.0 {
                lo = (s - step).max(s_lo);
            }
            if fhi > 0.0 {
                hi = (s + step).min(s_hi);
            }
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if f(mid) > 0.0 { lo = mid } else { hi = mid }
        }
        Some(lo)
    }

    /// Whether the path at time `s` touches the surface (clearance not above 1e-9 a) while
    /// moving into it faster than 1e-10 of its speed: a contact at that very time.
    fn pressing(&self, seg: &Segment, a: f64, s: f64) -> bool {
        let x = seg.position(s);
        let v = seg.velocity(s);
        self.distance(&x) - a <= 1e-9 * a && v.dot(&self.normal_at(&x)) < -1e-10 * v.norm()
    }
}

/// Polar angle of `p` about `c` from the direction -x.
fn polar(c: &Vec3, p: &Vec3) -> f64 {
    let d = p - c;
    let n = d.norm();
    if n == 0.0 {
        0.0
    } else {
        (-d.x / n).clamp(-1.0, 1.0).acos()
    }
}

impl Obstacle for ParryBody {
    fn first_hit(&self, seg: &Segment, radius: f64, s_max: f64) -> Option<WallHit> {
        let s = if self.pressing(seg, radius, 0.0) {
            0.0
        } else {
            // Casts report touching within their tolerance; a candidate whose clearance
            // does not change sign (a pass-by, or a path leaving the surface it just hit)
            // moves the search on, by a lag that doubles from the time to cross 1e-6 a.
            let speed = seg.r1.norm().max(f64::MIN_POSITIVE);
            let mut lag = 1e-6 * radius / speed;
            let mut start = 0.0;
            loop {
                let c = self.candidate(seg, radius, start, s_max)?;
                if let Some(s) = self.refine(seg, radius, c, start, s_max) {
                    break s;
                }
                start = c.max(start) + lag;
                lag *= 2.0;
                if start >= s_max {
                    return None;
                }
            }
        };
        let center = seg.position(s);
        let point = self.closest_point(&center);
        let normal = self.normal_at(&center);
        Some(WallHit {
            s,
            center,
            point,
            normal,
        })
    }

    fn signed_distance(&self, point: &Vec3) -> f64 {
        let proj = self.shape.project_point(&self.pose, dv(point), false);
        let d = (nv(proj.point) - point).norm();
        if proj.is_inside { -d } else { d }
    }

    fn closest_point(&self, point: &Vec3) -> Vec3 {
        nv(self.shape.project_point(&self.pose, dv(point), false).point)
    }

    fn normal_at(&self, point: &Vec3) -> Vec3 {
        let proj = self.shape.project_point(&self.pose, dv(point), false);
        let d = point - nv(proj.point);
        let n = d.norm();
        if n == 0.0 {
            -Vec3::x()
        } else if proj.is_inside {
            -d / n
        } else {
            d / n
        }
    }

    fn aabb(&self) -> Aabb {
        self.aabb
    }

    fn volume(&self) -> f64 {
        self.volume
    }

    fn reference_length(&self) -> f64 {
        self.length
    }

    fn polar_angle(&self, point: &Vec3) -> f64 {
        polar(&self.reference, point)
    }

    fn band_area(&self, lo: f64, hi: f64) -> f64 {
        self.area_below(hi) - self.area_below(lo)
    }

    fn surface_mesh(&self) -> Option<(Vec<Vec3>, Vec<[u32; 3]>)> {
        Some(self.mesh.clone())
    }
}
