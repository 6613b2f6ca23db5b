//! The events of the step's bounds: hits on the obstacle and crossings of the domain's
//! reflecting faces, found and queued as the pair contacts are, and what they do.

use super::*;
use crate::events::WallEvent;

impl<C: ContactPrediction, B: CellSizing, E: EventAction> Dem<C, B, E> {
    /// Queues the first hits of particle `i` after step time `t` on the obstacle and on
    /// the reflecting faces of the domain.
    pub(super) fn predict_bounds(
        &mut self,
        ctx: &StepCtx<'_>,
        p: &Particles,
        paths: &StepPaths,
        i: usize,
        t: f64,
    ) {
        let mut found = std::mem::take(&mut self.scratch.found);
        found.clear();
        let queries = self.find_bounds(ctx, p, paths, i, t, &mut found);
        Work::add(&ctx.env.work.wall_queries, queries);
        self.queue_found(&found);
        self.scratch.found = found;
    }

    /// The first hits of particle `i` after step time `t` on the obstacle and on the
    /// reflecting faces of the domain, added to `found`; returns the number of wall
    /// queries made (nothing else is written: the first pass finds them on several
    /// threads).
    pub(super) fn find_bounds(
        &self,
        ctx: &StepCtx<'_>,
        p: &Particles,
        paths: &StepPaths,
        i: usize,
        t: f64,
        found: &mut Vec<Event>,
    ) -> usize {
        // an image meets the body and the faces through its original
        if self.meta[i].ghost {
            return 0;
        }
        self.find_wall(ctx, p, paths, i, t, found) + self.find_faces(ctx, paths, i, t, found)
    }

    /// The first crossing, after step time `t`, of a reflecting face by the centre of
    /// particle `i` moving outwards (where the domain reflects a particle: its centre
    /// mirrored in the face at the step end, its normal velocity reversed), added to
    /// `found`; returns the number of faces queried. Solved on the path's component
    /// normal to the face, x(s) = r0 + r1 s + r2 s^2, by the stable quadratic roots; a
    /// centre on or past the face moving outwards hits it at once.
    pub(super) fn find_faces(
        &self,
        ctx: &StepCtx<'_>,
        paths: &StepPaths,
        i: usize,
        t: f64,
        found: &mut Vec<Event>,
    ) -> usize {
        let mut queries = 0;
        let b = self.bx[i];
        let seg = &paths.segments[i];
        let u = t - self.meta[i].t0;
        let end = ctx.dt - self.meta[i].t0;
        for k in 0..3 {
            // (box coordinates are from the domain's lower corner)
            for (upper, face, reaches) in [
                (false, self.origin[k], b.lo[k] <= 0.0),
                (
                    true,
                    self.top[k],
                    b.hi[k] as f64 >= self.top[k] - self.origin[k],
                ),
            ] {
                if !self.reflect[k][upper as usize] || !reaches {
                    continue;
                }
                queries += 1;
                // g(s) > 0 inside: the distance of the centre from the face
                let sg = if upper { -1.0 } else { 1.0 };
                let (c, b1, a) = (sg * (seg.r0[k] - face), sg * seg.r1[k], sg * seg.r2[k]);
                if let Some(s) = first_exit(a, b1, c, u, end) {
                    found.push(Event {
                        t: self.meta[i].t0 + s,
                        i: i as u32,
                        j: FACE + 2 * k as u32 + upper as u32,
                        ci: self.meta[i].count,
                        cj: 0,
                    });
                }
            }
        }
        queries
    }

    /// The state of particle `i` reflected at step time `t` by the face of axis `k`
    /// (`upper`: the upper one): its centre on the face, its normal velocity reversed.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn face_bounce(
        &self,
        ctx: &StepCtx<'_>,
        p: &Particles,
        paths: &StepPaths,
        i: usize,
        t: f64,
        k: usize,
        upper: bool,
    ) -> (Vec3, Vec3, Vec3, f64) {
        let (mut x, mut v, w, temp) = self.state_at(ctx, p, paths, i, t);
        x[k] = if upper { self.top[k] } else { self.origin[k] };
        v[k] = -v[k];
        (x, v, w, temp)
    }

    /// Reflects particle `i` at step time `t` by the face of axis `k` and gives it its new
    /// path.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn hit_face(
        &mut self,
        ctx: &mut StepCtx<'_>,
        p: &mut Particles,
        paths: &mut StepPaths,
        i: usize,
        t: f64,
        k: usize,
        upper: bool,
    ) {
        let (x, v, w, temp) = self.face_bounce(ctx, p, paths, i, t, k, upper);
        if ctx.log.keep_kicks {
            // the face reverses the normal velocity: v- is v with it turned back
            let mut before = v;
            before[k] = -before[k];
            ctx.log
                .kicks
                .push(self.kick(ctx.env.species, p, i, (before, w), (v, w)));
        }
        self.restart(ctx, p, paths, i, t, x, v, w, temp);
    }

    /// The state of particle `i` after its hit on the obstacle at step time `t` (from the
    /// wall model), with the hit's record and the velocity and spin it hit with.
    pub(super) fn wall_bounce(
        &self,
        ctx: &StepCtx<'_>,
        p: &Particles,
        paths: &StepPaths,
        i: usize,
        t: f64,
    ) -> (Vec3, Vec3, Vec3, f64, WallEvent, (Vec3, Vec3)) {
        let (ob, wall) = (
            ctx.obstacle.expect("obstacle"),
            ctx.wall.expect("wall model"),
        );
        let (x, v, w, temp) = self.state_at(ctx, p, paths, i, t);
        let hit = WallHit {
            s: 0.0,
            center: x,
            point: ob.closest_point(&x),
            normal: ob.normal_at(&x),
        };
        let st = ParticleState {
            pos: x,
            vel: v,
            omega: w,
            temp,
            species: p.species[i],
        };
        let (v2, w2, ev) = walls::bounce(
            wall,
            &ctx.env,
            &st,
            &hit,
            ctx.time + t,
            (i, p.id.get(i)),
            p.weight,
        );
        (x, v2, w2, temp, ev, (v, w))
    }

    /// Bounces particle `i` off the obstacle at step time `t`, records the hit and gives
    /// the particle its new path.
    pub(super) fn hit_wall(
        &mut self,
        ctx: &mut StepCtx<'_>,
        p: &mut Particles,
        paths: &mut StepPaths,
        i: usize,
        t: f64,
    ) {
        let (x, v2, w2, temp, ev, before) = self.wall_bounce(ctx, p, paths, i, t);
        ctx.log.wall(ev);
        ctx.log
            .kick_with(|| self.kick(ctx.env.species, p, i, before, (v2, w2)));
        self.restart(ctx, p, paths, i, t, x, v2, w2, temp);
    }

    /// The first hit of particle `i` on the obstacle after step time `t` (with its real
    /// radius: probe particles hit the body as real ones do), added to `found`; returns
    /// the number of wall queries made (1 where there is an obstacle).
    pub(super) fn find_wall(
        &self,
        ctx: &StepCtx<'_>,
        p: &Particles,
        paths: &StepPaths,
        i: usize,
        t: f64,
        found: &mut Vec<Event>,
    ) -> usize {
        let Some(ob) = ctx.obstacle else { return 0 };
        let a = ctx.env.species.get(p.species[i]).radius;
        // quick rejection: the path's box against the body's
        let b = &self.bx[i];
        let ab = ob.aabb();
        let apart = (0..3).any(|k| {
            b.lo[k] as f64 + self.origin[k] > ab.max[k] + a
                || b.hi[k] as f64 + self.origin[k] < ab.min[k] - a
        });
        if !apart {
            let seg = paths.segments[i].shifted(t - self.meta[i].t0);
            if let Some(hit) = ob.first_hit(&seg, a, ctx.dt - t) {
                found.push(Event {
                    t: t + hit.s,
                    i: i as u32,
                    j: WALL,
                    ci: self.meta[i].count,
                    cj: 0,
                });
            }
        }
        1
    }
}
