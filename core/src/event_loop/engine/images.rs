//! The rotated images of a `sector`'s particles for the step (see [`Dem::add_images`]).

use super::*;

/// `v` rotated about the x axis by the angle whose (sin, cos) is `r`.
#[inline]
pub(super) fn rotate_x(v: Vec3, (s, c): (f64, f64)) -> Vec3 {
    Vec3::new(v[0], c * v[1] - s * v[2], s * v[1] + c * v[2])
}

/// A path rotated about the x axis (each coefficient: rotation is linear).
#[inline]
fn rotate_segment(seg: &Segment, r: (f64, f64)) -> Segment {
    Segment {
        r0: rotate_x(seg.r0, r),
        r1: rotate_x(seg.r1, r),
        r2: rotate_x(seg.r2, r),
    }
}

/// Rotated images in a domain periodic under rotation about x (a `sector` of opening
/// angle Phi, side planes at azimuth -Phi/2 and +Phi/2).
///
/// A particle whose path may come within reach of the lower side plane gets an image,
/// rotated by +Phi (position, velocity, spin, path), appended to the store with the
/// same id. The images lie beyond the upper side plane, where the pair search meets them
/// as it meets any particle: a pair (i, image of m) is the pair (i, m) across the side
/// planes. So every pair relation of the periodic wedge within one turn of Phi is found
/// exactly once: (a, b) directly, (a, R b) as a with b's image, and (a, R^-1 b) =
/// R^-1 (R a, b) as b with a's image. Not paired: two images (their originals are a
/// direct pair) and a particle with its own image. An event of one of the two (a
/// collision, a hit on the body or a face) re-integrates it, and its twin takes its
/// rotated state and path ([`Dem::sync_image`]) and its predictions anew; images never
/// meet the body or the faces themselves (their originals do, and the body is
/// symmetric about the axis). The images are removed at the step's end, where the
/// domain wraps the particles that crossed a side plane; the crossing itself needs no
/// event, since a particle's interactions beyond a side plane are its image's inside.
///
/// Reach: a pair can touch only where the boxes of the paths (grown by the contact
/// radii) overlap; every box lies within sqrt(3) E_max of its path's start, inside the
/// wedge, so the image of m can meet a box only if m's box comes within
/// sqrt(3) (E_max + E_m) of the lower plane (E: the longest edge of a box).
///
/// Near the axis the wedge is narrower than a contact: within
/// r < (r_i + r_j) / (2 sin(Phi / 2)) a particle could touch its own image and the
/// images two turns of Phi away. Those are left out: in an axisymmetric flow the
/// particles of the next wedges are other particles, not copies that move in step with
/// this one (a particle would collide with its own image head-on at each approach to
/// the axis), and the cylinder holds a fraction of order (d / r)^2 of the particles
/// (about 1e-6 of those in the sphere scene's wedge). The DEM in a sector needs
/// Phi <= 90 degrees, so that one image of each particle covers the turns of +-Phi.
impl<C: ContactPrediction, B: CellSizing, E: EventAction> Dem<C, B, E> {
    /// Appends the images of the step (see above); clears the links outside a sector.
    pub(super) fn add_images(
        &mut self,
        ctx: &StepCtx<'_>,
        p: &mut Particles,
        paths: &mut StepPaths,
    ) {
        self.link.clear();
        self.images_sorted = false;
        let n = p.len();
        self.n_real = n;
        let Some(angle) = ctx.domain.rotational_period() else {
            return;
        };
        if n == 0 {
            return;
        }
        let scale = self.params.factor.sqrt();
        let rc: Vec<f64> = ctx.env.species.iter().map(|s| s.radius * scale).collect();
        let (sh, ch) = (0.5 * angle).sin_cos();
        // each box's lowest distance to the lower plane, s = y sin(Phi/2) + z cos(Phi/2)
        // (both factors >= 0: the box corner of least y and z), and its longest edge
        let mut low = Vec::with_capacity(n);
        let mut e_max = 0.0f64;
        for (i, seg) in paths.segments.iter().enumerate() {
            let (lo, hi) = path_box(seg, ctx.dt, rc[p.species[i] as usize]);
            let e = (hi - lo).max();
            e_max = e_max.max(e);
            low.push((sh * lo[1] + ch * lo[2], e));
        }
        let root3 = 3f64.sqrt() * (1.0 + 1e-9);
        self.rot = angle.sin_cos();
        self.image_margin = self.image_margin.max(4.0 * e_max);
        self.link.resize(n, NONE);
        for (i, &(s, e)) in low.iter().enumerate() {
            if s > root3 * (e_max + e) {
                continue;
            }
            let r = self.rot;
            let st = p.state(i);
            let id = p.id.get(i);
            let k = p.push_with_id(
                ParticleState {
                    pos: rotate_x(st.pos, r),
                    vel: rotate_x(st.vel, r),
                    omega: rotate_x(st.omega, r),
                    temp: st.temp,
                    species: st.species,
                },
                id,
            );
            let seg = rotate_segment(&paths.segments[i], r);
            paths.segments.push(seg);
            if !paths.omega0.is_empty() {
                let w = rotate_x(paths.omega0[i], r);
                paths.omega0.push(w);
            }
            if !paths.temp0.is_empty() {
                let t = paths.temp0[i];
                paths.temp0.push(t);
            }
            self.link[i] = k as u32;
            self.link.push(i as u32);
        }
        if self.link.len() == n {
            // no particle near the plane: nothing to pair
            self.link.clear();
        }
    }

    /// Removes the images of the step (wherever the reordering put them).
    pub(super) fn remove_images(&mut self, p: &mut Particles, paths: &mut StepPaths) {
        if self.link.is_empty() {
            return;
        }
        let gone: Vec<u32> = if self.images_sorted {
            (0..p.len())
                .filter(|&k| self.meta[k].ghost)
                .map(|k| k as u32)
                .collect()
        } else {
            (self.n_real..p.len()).map(|k| k as u32).collect()
        };
        p.remove_sorted(&gone);
        remove_sorted(&mut paths.segments, &gone);
        remove_sorted(&mut paths.omega0, &gone);
        remove_sorted(&mut paths.temp0, &gone);
        self.link.clear();
    }

    /// Whether `i` and `j` are not a pair: two images, or a particle and its image.
    #[inline]
    pub(super) fn unpaired(&self, i: usize, j: usize) -> bool {
        (self.meta[i].ghost && self.meta[j].ghost) || self.link[i] == j as u32
    }

    /// After an event of `i` at step time `t`: its twin (image or original), if any,
    /// takes its state and path rotated, a new count, box and predictions (its hits on the
    /// body and faces too, for an original, where `bounded`). Returns the pairs tested.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn sync_image(
        &mut self,
        ctx: &StepCtx<'_>,
        p: &mut Particles,
        paths: &mut StepPaths,
        g: &StepGeom,
        i: usize,
        t: f64,
        bounded: bool,
    ) -> usize {
        let k = self.link[i];
        if k == NONE {
            return 0;
        }
        let k = k as usize;
        let r = if self.meta[i].ghost {
            (-self.rot.0, self.rot.1)
        } else {
            self.rot
        };
        p.pos[k] = rotate_x(p.pos[i], r);
        p.vel[k] = rotate_x(p.vel[i], r);
        if !p.omega.is_empty() {
            p.omega[k] = rotate_x(p.omega[i], r);
            paths.omega0[k] = rotate_x(paths.omega0[i], r);
        }
        if !p.temp.is_empty() {
            p.temp[k] = p.temp[i];
            paths.temp0[k] = paths.temp0[i];
        }
        let seg = rotate_segment(&paths.segments[i], r);
        paths.segments[k] = seg;
        self.meta[k].t0 = self.meta[i].t0;
        self.meta[k].count += 1;
        if self.params.tc > 0.0 {
            self.last[k] = self.last[i];
        }
        self.rebox(p, k, &seg, ctx.dt - self.meta[k].t0);
        let tests = self.predict(p, paths, g, k, t, Partners::AllBut(i));
        if bounded && !self.meta[k].ghost {
            self.predict_bounds(ctx, p, paths, k, t);
        }
        tests
    }
}
