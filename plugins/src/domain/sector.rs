//! `sector`: a wedge about the x axis with rotational periodicity, for quasi-3-D runs of
//! a scene symmetric about that axis (the sphere in a stream along x).
//!
//! The wedge is x in [x_min, x_max), r = sqrt(y^2 + z^2) < R and azimuth
//! phi = atan2(z, y) in [-Phi/2, Phi/2]. A particle that leaves through a side plane
//! re-enters through the other one rotated by -+Phi about x (position, velocity and
//! angular velocity), which is exact for an axisymmetric scene: the wedge then stands for
//! the whole turn, and every quantity that is a rate or a count over the body is its
//! `angular_fraction` Phi / (2 pi) of the full one. Diagnostics scale by it, so the
//! surface statistics of a sector run are those of the whole body.

use dusty_core::Vec3;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::math::{Aabb, CHUNK};
use dusty_core::particles::Particles;
use dusty_core::plugin::{Boundary, BoundaryReport, Domain, DomainConfig};
use dusty_core::units::{Angle, Length};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Boundaries of a sector. The side planes are always rotationally periodic.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SectorFaces {
    /// The upstream face x = x_min: `inflow`, `outflow`, `reflect` or `periodic`.
    pub x_min: Boundary,
    /// The downstream face x = x_max: as `x_min` (`periodic` needs both).
    pub x_max: Boundary,
    /// The cylinder r = R: `outflow` or `reflect`.
    pub outer: Boundary,
}

/// Config of `sector`.
///
/// ```toml
/// [domain]
/// type = "sector"
/// angle = "30 deg"
/// x = ["-4 cm", "2 cm"]
/// radius = "4 cm"
/// faces = { x_min = "inflow", x_max = "outflow", outer = "outflow" }
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SectorConfig {
    /// Opening angle Phi (rad), in (0, pi].
    pub angle: Angle,
    /// The extent in x: [x_min, x_max] (m).
    pub x: [Length; 2],
    /// Radius R of the outer cylinder (m).
    pub radius: Length,
    /// Boundaries.
    pub faces: SectorFaces,
}

#[typetag::serde(name = "sector")]
impl DomainConfig for SectorConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn Domain>, ParamError> {
        let angle = self.angle.si();
        if !(angle > 0.0 && angle <= PI) {
            return Err(ctx.error(
                "angle",
                format!("must be in (0, 180 deg], got {} deg", angle.to_degrees()),
            ));
        }
        let (x0, x1) = (self.x[0].si(), self.x[1].si());
        if x1.partial_cmp(&x0) != Some(std::cmp::Ordering::Greater) {
            return Err(ctx.error("x", format!("x[1] must exceed x[0] = {x0}, got {x1}")));
        }
        let radius = self.radius.si();
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(ctx.error(
                "radius",
                format!("must be positive, got {}", dusty_core::units::shown(radius)),
            ));
        }
        let fc = ctx.child("faces");
        let f = &self.faces;
        if (f.x_min == Boundary::Periodic) != (f.x_max == Boundary::Periodic) {
            return Err(fc.error(
                "x_min",
                format!(
                    "a periodic face needs a periodic opposite face: x_min is {}, x_max is {}",
                    f.x_min.name(),
                    f.x_max.name()
                ),
            ));
        }
        if !matches!(f.outer, Boundary::Outflow | Boundary::Reflect) {
            return Err(fc.error(
                "outer",
                format!("must be `outflow` or `reflect`, got `{}`", f.outer.name()),
            ));
        }
        Ok(Box::new(Sector::new(
            angle,
            [x0, x1],
            radius,
            [f.x_min, f.x_max],
            f.outer,
        )))
    }
}
dusty_core::register_plugin!(
    Domain,
    "sector",
    "wedge about the x axis, rotationally periodic sides (quasi-3-D, axisymmetric scenes)"
);

/// A wedge of opening angle `angle` about the x axis: see the module docs.
#[derive(Clone, Debug, PartialEq)]
pub struct Sector {
    angle: f64,
    x: [f64; 2],
    radius: f64,
    ends: [Boundary; 2],
    outer: Boundary,
}

impl Sector {
    /// A wedge of opening angle `angle` (rad, in (0, pi]), x in `x` (m), radius `radius`
    /// (m), boundaries `ends` at x_min and x_max and `outer` on the cylinder.
    pub fn new(angle: f64, x: [f64; 2], radius: f64, ends: [Boundary; 2], outer: Boundary) -> Self {
        Self {
            angle,
            x,
            radius,
            ends,
            outer,
        }
    }

    /// Rotation of `v` about x by the angle whose (sin, cos) is given.
    #[inline]
    fn rotate(v: &mut Vec3, (s, c): (f64, f64)) {
        let (y, z) = (v[1], v[2]);
        v[1] = c * y - s * z;
        v[2] = s * y + c * z;
    }

    /// Whether (y, z) lies in the cross-section.
    #[inline]
    fn in_section(&self, y: f64, z: f64) -> bool {
        y * y + z * z < self.radius * self.radius && z.atan2(y).abs() <= 0.5 * self.angle
    }
}

impl Domain for Sector {
    fn bounds(&self) -> Aabb {
        let h = 0.5 * self.angle;
        let r = self.radius;
        Aabb::new(
            Vec3::new(self.x[0], (r * h.cos()).min(0.0), -r * h.sin()),
            Vec3::new(self.x[1], r, r * h.sin()),
        )
    }

    /// Phi / 2 R^2 (x_max - x_min).
    fn volume(&self) -> f64 {
        0.5 * self.angle * self.radius * self.radius * (self.x[1] - self.x[0])
    }

    /// The x faces as configured; the y and z "faces" report the outer cylinder (never
    /// periodic: the rotational wrap is not a translation, so no minimum image applies).
    fn boundary(&self, axis: usize, upper: bool) -> Boundary {
        if axis == 0 {
            self.ends[upper as usize]
        } else {
            self.outer
        }
    }

    fn contains(&self, p: &Vec3) -> bool {
        p[0] >= self.x[0] && p[0] < self.x[1] && self.in_section(p[1], p[2])
    }

    /// An x face: the circular sector Phi / 2 R^2.
    fn face_area(&self, axis: usize, upper: bool) -> f64 {
        let _ = upper;
        if axis == 0 {
            0.5 * self.angle * self.radius * self.radius
        } else {
            self.angle * self.radius * (self.x[1] - self.x[0])
        }
    }

    /// An x face: r = R sqrt(u0), phi = Phi (u1 - 1/2), uniform in area.
    fn face_point(&self, axis: usize, upper: bool, u: [f64; 2]) -> Vec3 {
        let r = self.radius * u[0].sqrt();
        let phi = self.angle * (u[1] - 0.5);
        if axis == 0 {
            Vec3::new(self.x[upper as usize], r * phi.cos(), r * phi.sin())
        } else {
            // the outer cylinder, uniform in area
            let x = self.x[0] + (self.x[1] - self.x[0]) * u[0];
            Vec3::new(x, self.radius * phi.cos(), self.radius * phi.sin())
        }
    }

    fn rotational_period(&self) -> Option<f64> {
        Some(self.angle)
    }

    /// Phi / (2 pi).
    fn angular_fraction(&self) -> f64 {
        self.angle / (2.0 * PI)
    }

    /// The part of the cell's (y, z) rectangle inside the circular sector, by 32 x 32
    /// midpoint samples (exact 1 or 0 for a cell wholly in or out); the x extent is
    /// clipped to [x_min, x_max].
    fn cell_fraction(&self, cell: &Aabb) -> f64 {
        let lx = (cell.max[0].min(self.x[1]) - cell.min[0].max(self.x[0])).max(0.0);
        let fx = lx / (cell.max[0] - cell.min[0]);
        if fx == 0.0 {
            return 0.0;
        }
        let corners = [
            (cell.min[1], cell.min[2]),
            (cell.min[1], cell.max[2]),
            (cell.max[1], cell.min[2]),
            (cell.max[1], cell.max[2]),
        ];
        let inside = corners
            .iter()
            .filter(|&&(y, z)| self.in_section(y, z))
            .count();
        // a convex section: a rectangle with all corners in is wholly in
        if inside == 4 {
            return fx;
        }
        const M: usize = 32;
        let (wy, wz) = (cell.max[1] - cell.min[1], cell.max[2] - cell.min[2]);
        let mut hits = 0;
        for i in 0..M {
            let y = cell.min[1] + wy * (i as f64 + 0.5) / M as f64;
            for j in 0..M {
                let z = cell.min[2] + wz * (j as f64 + 0.5) / M as f64;
                hits += self.in_section(y, z) as usize;
            }
        }
        fx * hits as f64 / (M * M) as f64
    }

    fn apply(&self, particles: &mut Particles, left: &mut Vec<u32>) -> BoundaryReport {
        let chunk = |c: usize, pos: &mut [Vec3], vel: &mut [Vec3], mut om: Option<&mut [Vec3]>| {
            let mut t = BoundaryReport::default();
            let mut gone = Vec::new();
            for (k, (p, v)) in pos.iter_mut().zip(vel.iter_mut()).enumerate() {
                let om = om.as_deref_mut().map(|o| &mut o[k]);
                if !self.one(p, v, om, &mut t) {
                    t.removed += 1;
                    gone.push((c * CHUNK + k) as u32);
                }
            }
            (t, gone)
        };
        let parts: Vec<(BoundaryReport, Vec<u32>)> = if particles.omega.is_empty() {
            particles
                .pos
                .par_chunks_mut(CHUNK)
                .zip(particles.vel.par_chunks_mut(CHUNK))
                .enumerate()
                .map(|(c, (pos, vel))| chunk(c, pos, vel, None))
                .collect()
        } else {
            particles
                .pos
                .par_chunks_mut(CHUNK)
                .zip(particles.vel.par_chunks_mut(CHUNK))
                .zip(particles.omega.par_chunks_mut(CHUNK))
                .enumerate()
                .map(|(c, ((pos, vel), om))| chunk(c, pos, vel, Some(om)))
                .collect()
        };
        let mut report = BoundaryReport::default();
        for (t, gone) in parts {
            report.removed += t.removed;
            report.wrapped += t.wrapped;
            report.reflected += t.reflected;
            left.extend(gone);
        }
        report
    }
}

impl Sector {
    /// Specular reflection on the cylinder r = `r` of a particle found outside it at
    /// (`p`, `v`): the straight path back to the cylinder, p_c = p - v s (the smaller
    /// s > 0 with |p_c| = r in y-z), the velocity mirrored in the tangent plane there,
    /// v' = v - 2 (v . n) n with n = p_c / r, and the particle carried on by the same s,
    /// p' = p_c + v' s. Energy and the angular momentum about the axis are kept exactly
    /// (the normal is radial); where no crossing is found (a particle moving inwards, or
    /// one that started outside) the radius is mirrored about r and the outward radial
    /// velocity reversed.
    fn reflect_outer(r: f64, p: &mut Vec3, v: &mut Vec3) {
        let (py, pz, vy, vz) = (p[1], p[2], v[1], v[2]);
        let pv = py * vy + pz * vz;
        let a = vy * vy + vz * vz;
        let c = py * py + pz * pz - r * r;
        let disc = pv * pv - a * c;
        if pv > 0.0 && a > 0.0 && disc >= 0.0 {
            let s = c / (pv + disc.sqrt());
            let (cy, cz) = (py - vy * s, pz - vz * s);
            let (ny, nz) = (cy / r, cz / r);
            let vn = vy * ny + vz * nz;
            let (wy, wz) = (vy - 2.0 * vn * ny, vz - 2.0 * vn * nz);
            let (qy, qz) = (cy + wy * s, cz + wz * s);
            if qy * qy + qz * qz < r * r {
                p[1] = qy;
                p[2] = qz;
                v[1] = wy;
                v[2] = wz;
                return;
            }
        }
        let rr = py.hypot(pz);
        let (ey, ez) = (py / rr, pz / rr);
        let scale = ((2.0 * r - rr) / rr).clamp(0.0, 1.0 - f64::EPSILON);
        p[1] *= scale;
        p[2] *= scale;
        let vr = vy * ey + vz * ez;
        if vr > 0.0 {
            v[1] -= 2.0 * vr * ey;
            v[2] -= 2.0 * vr * ez;
        }
    }

    /// The boundary conditions for one particle; false if it leaves.
    fn one(
        &self,
        p: &mut Vec3,
        v: &mut Vec3,
        mut om: Option<&mut Vec3>,
        t: &mut BoundaryReport,
    ) -> bool {
        let (x0, x1) = (self.x[0], self.x[1]);
        let mut keep = true;
        // the x faces
        let side = if p[0] < x0 {
            Some(0)
        } else if p[0] >= x1 {
            Some(1)
        } else {
            None
        };
        if let Some(side) = side {
            match self.ends[side] {
                Boundary::Periodic => {
                    p[0] = x0 + (p[0] - x0).rem_euclid(x1 - x0);
                    if p[0] >= x1 {
                        p[0] = x0;
                    }
                    t.wrapped += 1;
                }
                Boundary::Reflect => {
                    let wall = self.x[side];
                    p[0] = (2.0 * wall - p[0]).clamp(x0, x1);
                    v[0] = -v[0];
                    t.reflected += 1;
                }
                Boundary::Outflow | Boundary::Inflow => keep = false,
            }
        }
        // the side planes: rotate back into the wedge, by -+Phi per crossing
        let half = 0.5 * self.angle;
        let mut phi = p[2].atan2(p[1]);
        let mut turns = 0;
        while phi.abs() > half && turns < 16 {
            let rot = if phi > half { -self.angle } else { self.angle }.sin_cos();
            Self::rotate(p, rot);
            Self::rotate(v, rot);
            if let Some(om) = om.as_deref_mut() {
                Self::rotate(om, rot);
            }
            phi = p[2].atan2(p[1]);
            turns += 1;
            t.wrapped += 1;
        }
        // the outer cylinder
        let r = self.radius;
        let rr = p[1].hypot(p[2]);
        if rr >= r {
            match self.outer {
                Boundary::Reflect => {
                    Self::reflect_outer(r, p, v);
                    t.reflected += 1;
                }
                _ => keep = false,
            }
        }
        keep
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dusty_core::particles::ParticleState;

    fn wedge(outer: Boundary) -> Sector {
        Sector::new(
            PI / 6.0,
            [0.0, 1.0],
            1.0,
            [Boundary::Periodic, Boundary::Periodic],
            outer,
        )
    }

    fn one(pos: Vec3, vel: Vec3, omega: Vec3) -> Particles {
        let mut p = Particles::new(1.0, true, false);
        p.push(ParticleState {
            pos,
            vel,
            omega,
            temp: 0.0,
            species: 0,
        });
        p
    }

    #[test]
    fn a_particle_past_a_side_plane_comes_back_rotated_by_the_opening_angle() {
        let d = wedge(Boundary::Outflow);
        // azimuth 20 deg, past the upper plane at 15 deg: back to 20 - 30 = -10 deg
        let (r, a) = (0.5, 20f64.to_radians());
        let v = Vec3::new(1.0, -2.0, 3.0);
        let w = Vec3::new(0.5, 4.0, -1.0);
        let mut p = one(Vec3::new(0.3, r * a.cos(), r * a.sin()), v, w);
        let mut left = Vec::new();
        let rep = d.apply(&mut p, &mut left);
        assert_eq!((rep.wrapped, rep.removed), (1, 0));
        let q = p.pos[0];
        let b = -10f64.to_radians();
        assert!(
            (q - Vec3::new(0.3, r * b.cos(), r * b.sin())).norm() < 1e-15,
            "{q:?}"
        );
        // rotations keep |v|, |omega|, the axial components, and v . r
        assert!((p.vel[0].norm() - v.norm()).abs() < 1e-14);
        assert!((p.omega[0].norm() - w.norm()).abs() < 1e-14);
        assert_eq!((p.vel[0][0], p.omega[0][0]), (v[0], w[0]));
        let before = v[1] * a.cos() + v[2] * a.sin();
        let after = p.vel[0][1] * b.cos() + p.vel[0][2] * b.sin();
        assert!((before - after).abs() < 1e-14);
        assert!(d.contains(&q));
    }

    #[test]
    fn the_outer_cylinder_removes_or_reflects() {
        let v = Vec3::new(0.0, 2.0, 0.0);
        let mut p = one(Vec3::new(0.5, 1.1, 0.0), v, Vec3::zeros());
        let mut left = Vec::new();
        assert_eq!(wedge(Boundary::Outflow).apply(&mut p, &mut left).removed, 1);
        assert_eq!(left, vec![0]);
        let mut left = Vec::new();
        let r = wedge(Boundary::Reflect).apply(&mut p, &mut left);
        assert_eq!((r.reflected, r.removed), (1, 0));
        assert!((p.pos[0] - Vec3::new(0.5, 0.9, 0.0)).norm() < 1e-15);
        assert_eq!(p.vel[0], Vec3::new(0.0, -2.0, 0.0));
    }

    #[test]
    fn cell_fractions_add_up_to_the_wedge_volume() {
        let d = Sector::new(
            PI / 3.0,
            [0.0, 1.0],
            1.0,
            [Boundary::Inflow, Boundary::Outflow],
            Boundary::Outflow,
        );
        let b = d.bounds();
        let n = 10;
        let w = b.size() / n as f64;
        let mut sum = 0.0;
        for i in 0..n {
            for j in 0..n {
                let lo = b.min + Vec3::new(0.0, i as f64 * w[1], j as f64 * w[2]);
                let cell = Aabb::new(lo, lo + Vec3::new(1.0, w[1], w[2]));
                sum += d.cell_fraction(&cell) * w[1] * w[2];
            }
        }
        // Phi / 2 R^2 L = pi / 6
        assert!((sum / d.volume() - 1.0).abs() < 2e-3, "{sum}");
        assert!((d.volume() - PI / 6.0).abs() < 1e-15);
        assert!((d.angular_fraction() - 1.0 / 6.0).abs() < 1e-15);
        // a cell beyond x_max holds nothing; one wholly inside is whole
        let out = Aabb::new(Vec3::new(1.0, 0.1, -0.01), Vec3::new(1.2, 0.2, 0.01));
        assert_eq!(d.cell_fraction(&out), 0.0);
        let inside = Aabb::new(Vec3::new(0.2, 0.4, -0.01), Vec3::new(0.4, 0.5, 0.01));
        assert_eq!(d.cell_fraction(&inside), 1.0);
    }

    #[test]
    fn inflow_points_are_uniform_over_the_face() {
        let d = wedge(Boundary::Outflow);
        assert!((d.face_area(0, false) - PI / 12.0).abs() < 1e-15);
        // on a 200 x 200 midpoint grid of u the mean r^2 is R^2 / 2 and the mean azimuth 0
        let m = 200;
        let (mut r2, mut phi) = (0.0, 0.0);
        for i in 0..m {
            for j in 0..m {
                let u = [(i as f64 + 0.5) / m as f64, (j as f64 + 0.5) / m as f64];
                let p = d.face_point(0, false, u);
                assert!(d.contains(&p) && p[0] == 0.0, "{p:?}");
                r2 += p[1] * p[1] + p[2] * p[2];
                phi += p[2].atan2(p[1]);
            }
        }
        let k = (m * m) as f64;
        assert!((r2 / k - 0.5).abs() < 1e-12 && (phi / k).abs() < 1e-12);
    }
}
