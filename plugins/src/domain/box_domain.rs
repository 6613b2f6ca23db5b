//! `box`: an axis-aligned box with a boundary condition on each face.

use dusty_core::Vec3;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::math::{Aabb, CHUNK};
use dusty_core::particles::Particles;
use dusty_core::plugin::{Boundary, BoundaryReport, Domain, DomainConfig};
use dusty_core::units::Length;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The boundary of each face. `x = "periodic"` sets both x faces; `x_min` and `x_max` set
/// one each. Every face needs a boundary; periodic faces come in pairs.
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Faces {
    /// Both faces normal to x.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<Boundary>,
    /// Both faces normal to y.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<Boundary>,
    /// Both faces normal to z.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<Boundary>,
    /// Face x = min.x.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_min: Option<Boundary>,
    /// Face x = max.x.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_max: Option<Boundary>,
    /// Face y = min.y.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y_min: Option<Boundary>,
    /// Face y = max.y.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y_max: Option<Boundary>,
    /// Face z = min.z.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z_min: Option<Boundary>,
    /// Face z = max.z.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z_max: Option<Boundary>,
}

/// Config of `box`.
///
/// ```toml
/// [domain]
/// type = "box"
/// min = [-0.04, -0.04, -0.04]
/// max = [0.02, 0.04, 0.04]
/// faces = { x_min = "inflow", x_max = "outflow", y = "periodic", z = "periodic" }
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxConfig {
    /// Lower corner (m).
    pub min: [Length; 3],
    /// Upper corner (m).
    pub max: [Length; 3],
    /// Boundaries: `inflow`, `outflow`, `periodic` or `reflect`.
    pub faces: Faces,
}

#[typetag::serde(name = "box")]
impl DomainConfig for BoxConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn Domain>, ParamError> {
        let min = Vec3::from_fn(|k, _| self.min[k].si());
        let max = Vec3::from_fn(|k, _| self.max[k].si());
        for k in 0..3 {
            if max[k] <= min[k] {
                return Err(ctx.error(
                    &format!("max[{k}]"),
                    format!(
                        "must exceed min[{k}] = {}, got {}",
                        dusty_core::units::shown(min[k]),
                        dusty_core::units::shown(max[k])
                    ),
                ));
            }
        }
        let f = &self.faces;
        let axes = [
            ("x", f.x, f.x_min, f.x_max),
            ("y", f.y, f.y_min, f.y_max),
            ("z", f.z, f.z_min, f.z_max),
        ];
        let fc = ctx.child("faces");
        let mut faces = [[Boundary::Outflow; 2]; 3];
        for (k, (name, both, lo, hi)) in axes.into_iter().enumerate() {
            for (side, (end, one)) in [("min", lo), ("max", hi)].into_iter().enumerate() {
                let key = format!("{name}_{end}");
                faces[k][side] = match (both, one) {
                    (Some(_), Some(_)) => {
                        return Err(
                            fc.error(&key, format!("give either `{name}` or `{key}`, not both"))
                        );
                    }
                    (Some(b), None) | (None, Some(b)) => b,
                    (None, None) => {
                        return Err(fc.error(
                            &key,
                            format!(
                                "missing: give `{key}` or `{name}` (inflow, outflow, periodic or reflect)"
                            ),
                        ));
                    }
                };
            }
            let [lo, hi] = faces[k];
            if (lo == Boundary::Periodic) != (hi == Boundary::Periodic) {
                return Err(fc.error(
                    name,
                    format!(
                        "a periodic face needs a periodic opposite face: {name}_min is {}, {name}_max is {}",
                        lo.name(),
                        hi.name()
                    ),
                ));
            }
        }
        Ok(Box::new(BoxDomain::new(min, max, faces)))
    }
}
dusty_core::register_plugin!(
    Domain,
    "box",
    "axis-aligned box, per face: inflow, outflow, periodic or reflect"
);

/// A box `[min, max)` with a boundary per face: `faces[axis][0]` at min, `[1]` at max.
///
/// At the end of a step a particle whose centre is outside the box is wrapped (periodic),
/// mirrored with its normal velocity reversed (reflect), or removed (outflow, inflow).
/// Reflection mirrors the end position, which is exact for straight paths; the DEM reflects
/// a particle at the face itself, mid-step, and leaves none outside for this.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxDomain {
    bounds: Aabb,
    faces: [[Boundary; 2]; 3],
}

impl BoxDomain {
    /// A box with the given corners (m) and faces.
    pub fn new(min: Vec3, max: Vec3, faces: [[Boundary; 2]; 3]) -> Self {
        Self {
            bounds: Aabb::new(min, max),
            faces,
        }
    }
}

/// What happened to one particle.
#[derive(Clone, Copy, Default)]
struct Tally {
    removed: usize,
    wrapped: usize,
    reflected: usize,
}

impl BoxDomain {
    /// Applies the faces a particle outside the box has crossed (wrap, reflect); false if
    /// it leaves through an outflow or inflow face. A NaN coordinate crosses nothing.
    #[cold]
    #[inline(never)]
    fn cross(&self, p: &mut Vec3, v: &mut Vec3, t: &mut Tally) -> bool {
        let (min, max) = (self.bounds.min, self.bounds.max);
        let size = self.bounds.size();
        let mut keep = true;
        for a in 0..3 {
            let side = if p[a] < min[a] {
                0
            } else if p[a] >= max[a] {
                1
            } else {
                continue;
            };
            match self.faces[a][side] {
                Boundary::Periodic => {
                    // usually one period out; rem_euclid for the rest
                    let x = if side == 0 {
                        p[a] + size[a]
                    } else {
                        p[a] - size[a]
                    };
                    p[a] = if (min[a]..max[a]).contains(&x) {
                        x
                    } else {
                        min[a] + (p[a] - min[a]).rem_euclid(size[a])
                    };
                    if p[a] >= max[a] {
                        p[a] = min[a];
                    }
                    t.wrapped += 1;
                }
                Boundary::Reflect => {
                    let wall = if side == 0 { min[a] } else { max[a] };
                    p[a] = (2.0 * wall - p[a]).clamp(min[a], max[a]);
                    v[a] = -v[a];
                    t.reflected += 1;
                }
                Boundary::Outflow | Boundary::Inflow => keep = false,
            }
        }
        keep
    }
}

impl Domain for BoxDomain {
    fn bounds(&self) -> Aabb {
        self.bounds
    }

    fn boundary(&self, axis: usize, upper: bool) -> Boundary {
        self.faces[axis][upper as usize]
    }

    fn apply(&self, particles: &mut Particles, left: &mut Vec<u32>) -> BoundaryReport {
        let (min, max) = (self.bounds.min, self.bounds.max);
        let parts: Vec<(Tally, Vec<u32>)> = particles
            .pos
            .par_chunks_mut(CHUNK)
            .zip(particles.vel.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(c, (pos, vel))| {
                let mut t = Tally::default();
                let mut gone = Vec::new();
                for (n, p) in pos.iter_mut().enumerate() {
                    // nearly every particle is inside: six comparisons, no branch between
                    // them and no load of its velocity
                    let inside = (p.x >= min.x)
                        & (p.x < max.x)
                        & (p.y >= min.y)
                        & (p.y < max.y)
                        & (p.z >= min.z)
                        & (p.z < max.z);
                    if !inside && !self.cross(p, &mut vel[n], &mut t) {
                        t.removed += 1;
                        gone.push((c * CHUNK + n) as u32);
                    }
                }
                (t, gone)
            })
            .collect();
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

#[cfg(test)]
mod tests {
    use super::*;
    use dusty_core::particles::ParticleState;

    fn one(pos: Vec3, vel: Vec3) -> Particles {
        let mut p = Particles::new(1.0, false, false);
        p.push(ParticleState {
            pos,
            vel,
            omega: Vec3::zeros(),
            temp: 0.0,
            species: 0,
        });
        p
    }

    fn unit(faces: [[Boundary; 2]; 3]) -> BoxDomain {
        BoxDomain::new(Vec3::zeros(), Vec3::repeat(1.0), faces)
    }

    #[test]
    fn periodic_wraps_by_the_period() {
        let d = unit([[Boundary::Periodic; 2]; 3]);
        let mut p = one(Vec3::new(1.25, -0.5, 3.5), Vec3::new(1.0, 2.0, 3.0));
        let mut left = Vec::new();
        let r = d.apply(&mut p, &mut left);
        assert_eq!(r.wrapped, 3);
        assert!((p.pos[0] - Vec3::new(0.25, 0.5, 0.5)).norm() < 1e-15);
        assert_eq!(p.vel[0], Vec3::new(1.0, 2.0, 3.0));
    }

    #[test]
    fn reflect_mirrors_position_and_normal_velocity() {
        let d = unit([[Boundary::Reflect; 2]; 3]);
        let mut p = one(Vec3::new(1.1, 0.5, -0.2), Vec3::new(1.0, 2.0, -3.0));
        let mut left = Vec::new();
        let r = d.apply(&mut p, &mut left);
        assert_eq!(r.reflected, 2);
        assert!((p.pos[0] - Vec3::new(0.9, 0.5, 0.2)).norm() < 1e-15);
        assert_eq!(p.vel[0], Vec3::new(-1.0, 2.0, 3.0));
    }

    #[test]
    fn outflow_marks_for_removal() {
        let mut faces = [[Boundary::Periodic; 2]; 3];
        faces[0] = [Boundary::Inflow, Boundary::Outflow];
        let d = unit(faces);
        let mut p = one(Vec3::new(1.5, 0.5, 0.5), Vec3::new(1.0, 0.0, 0.0));
        let mut left = Vec::new();
        assert_eq!(d.apply(&mut p, &mut left).removed, 1);
        assert_eq!(left, vec![0]);
    }

    #[test]
    fn minimum_image_only_on_periodic_axes() {
        let mut faces = [[Boundary::Periodic; 2]; 3];
        faces[2] = [Boundary::Reflect; 2];
        let d = unit(faces);
        let m = d.minimum_image(Vec3::new(0.9, -0.6, 0.9));
        assert!((m - Vec3::new(-0.1, 0.4, 0.9)).norm() < 1e-15);
    }
}
