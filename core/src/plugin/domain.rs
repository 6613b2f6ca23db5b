//! The simulation domain: its box and the boundary condition on each face.

use crate::build::{BuildCtx, ParamError};
use crate::math::{Aabb, Vec3};
use crate::particles::Particles;
use serde::{Deserialize, Serialize};
use std::fmt;

/// What happens to a particle at a face of the domain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Boundary {
    /// It re-enters through the opposite face (both faces of the axis must be periodic).
    Periodic,
    /// It leaves the run.
    Outflow,
    /// It is reflected specularly (the velocity component normal to the face flips).
    Reflect,
    /// Particles of a species with `inflow` enter here; one that reaches it from inside
    /// leaves the run, as at an outflow face.
    Inflow,
}

impl Boundary {
    /// The name a case file uses.
    pub fn name(self) -> &'static str {
        match self {
            Boundary::Periodic => "periodic",
            Boundary::Outflow => "outflow",
            Boundary::Reflect => "reflect",
            Boundary::Inflow => "inflow",
        }
    }
}

/// What [`Domain::apply`] did in one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BoundaryReport {
    /// Particles that left through outflow or inflow faces.
    pub removed: usize,
    /// Particles wrapped through periodic faces.
    pub wrapped: usize,
    /// Particles reflected at reflecting faces.
    pub reflected: usize,
}

/// The domain: a region of space and its boundary conditions.
pub trait Domain: Send + Sync + fmt::Debug {
    /// Bounding box (m).
    fn bounds(&self) -> Aabb;

    /// Volume open to particles (m^3), before an obstacle is taken out.
    fn volume(&self) -> f64 {
        self.bounds().volume()
    }

    /// The boundary on the face of `axis` (0 = x, 1 = y, 2 = z) at its upper end (`upper`)
    /// or lower end.
    fn boundary(&self, axis: usize, upper: bool) -> Boundary;

    /// The period along each axis (m): `Some(L)` where both faces are periodic.
    fn periods(&self) -> [Option<f64>; 3] {
        let s = self.bounds().size();
        std::array::from_fn(|k| (self.boundary(k, false) == Boundary::Periodic).then_some(s[k]))
    }

    /// The separation equal to `d` modulo the periods with the smallest components
    /// (minimum image), for pair separations.
    fn minimum_image(&self, mut d: Vec3) -> Vec3 {
        for (k, p) in self.periods().iter().enumerate() {
            if let Some(l) = p {
                let h = 0.5 * l;
                if d[k] > h || d[k] < -h {
                    d[k] -= l * (d[k] / l).round();
                }
            }
        }
        d
    }

    /// Whether a particle centre at `p` (m) lies in the domain; default: in the bounding
    /// box.
    fn contains(&self, p: &Vec3) -> bool {
        self.bounds().contains(p)
    }

    /// Area of the face of `axis` at its upper or lower end (m^2); default: the bounding
    /// box's face.
    fn face_area(&self, axis: usize, upper: bool) -> f64 {
        let _ = upper;
        let s = self.bounds().size();
        s[(axis + 1) % 3] * s[(axis + 2) % 3]
    }

    /// The point of that face at coordinates `u` in [0, 1)^2, uniform in area when `u` is
    /// uniform (inflow positions); default: the bounding box's face, `u[0]` along axis
    /// (axis + 1) mod 3 and `u[1]` along (axis + 2) mod 3.
    fn face_point(&self, axis: usize, upper: bool, u: [f64; 2]) -> Vec3 {
        let b = self.bounds();
        let (a1, a2) = ((axis + 1) % 3, (axis + 2) % 3);
        let mut p = Vec3::zeros();
        p[axis] = if upper { b.max[axis] } else { b.min[axis] };
        p[a1] = b.min[a1] + (b.max[a1] - b.min[a1]) * u[0];
        p[a2] = b.min[a2] + (b.max[a2] - b.min[a2]) * u[1];
        p
    }

    /// The part of a full turn about the x axis that the domain spans: 1 for a box, the
    /// opening angle over 2 pi for a `sector`. Diagnostics of a body symmetric about that
    /// axis scale its areas and volumes by it.
    fn angular_fraction(&self) -> f64 {
        1.0
    }

    /// The opening angle Phi (rad) of a domain that is periodic under rotation about the
    /// x axis, its side planes at azimuth -Phi/2 and +Phi/2 (a `sector`): a particle that
    /// leaves through one re-enters through the other rotated by -+Phi, and the DEM finds
    /// pairs across the side planes through rotated images. None for every other domain.
    fn rotational_period(&self) -> Option<f64> {
        None
    }

    /// The part of the box `cell` (m), one of a grid over the bounding box, that lies in
    /// the domain (collision cells). Default 1: a box domain's cells tile it.
    fn cell_fraction(&self, cell: &Aabb) -> f64 {
        let _ = cell;
        1.0
    }

    /// Applies the boundary conditions at the end of a step: wraps and reflects, and
    /// appends to `left` (empty on entry) the index of each particle that left, in
    /// increasing order. The caller removes those particles.
    fn apply(&self, particles: &mut Particles, left: &mut Vec<u32>) -> BoundaryReport;
}

/// Config of a [`Domain`] (`[domain]` of a case file).
#[typetag::serde(tag = "type")]
pub trait DomainConfig: fmt::Debug + Send + Sync {
    /// Builds the domain.
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn Domain>, ParamError>;
}
super::plugin_kind!(DomainConfig, Domain);
