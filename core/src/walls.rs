//! Particle hits on the obstacle, shared by every collision method: the state of a
//! particle at a point of its path, one bounce on the wall, and the handling of wall hits
//! during advection for the methods that do not queue them (collisionless runs, DSMC).
//!
//! A particle's path over (part of) a step is a [`Segment`]. At a hit at time s along it,
//! the position is the path's (consistent with the contact), and velocity, spin and
//! temperature are the integrator's exact state at s (for free flight, the path's). The
//! wall model reflects it; the integrator carries it from s to the step end on a new
//! path, which is searched for the next hit, and so on.

use crate::events::{EventLog, WallEvent};
use crate::math::{CHUNK, Vec3};
use crate::particles::{BatchMut, ParticleState, Particles};
use crate::plugin::{
    ForceEnv, Obstacle, ParticleIntegrator, Segment, StepPaths, WallHit, WallImpact, WallModel,
};
use crate::work::Work;
use rayon::prelude::*;

/// The most wall hits of one particle in one step; after them the particle stays at the
/// last contact point with its normal velocity removed (a particle chattering on the
/// surface under a pushing gas).
pub const MAX_BOUNCES: usize = 64;

#[allow(clippy::too_many_arguments)]
/// The state at time `s` along `seg` of a particle that was in state (seg.r0, seg.r1,
/// `w0`, `t0`) at the segment start.
pub fn state_on_segment(
    env: &ForceEnv<'_>,
    integrator: &dyn ParticleIntegrator,
    seg: &Segment,
    species: u16,
    w0: Vec3,
    t0: f64,
    s: f64,
    spin: bool,
    heat: bool,
) -> ParticleState {
    if env.is_free_flight() || s == 0.0 {
        return ParticleState {
            pos: seg.position(s),
            vel: seg.velocity(s),
            omega: w0,
            temp: t0,
            species,
        };
    }
    let (mut x, mut v, mut w, mut t) = ([seg.r0], [seg.r1], [w0], [t0]);
    let batch = BatchMut {
        offset: 0,
        pos: &mut x,
        vel: &mut v,
        omega: if spin { &mut w } else { &mut [] },
        temp: if heat { &mut t } else { &mut [] },
        species: std::slice::from_ref(&species),
    };
    integrator.advance(env, batch, s, None);
    ParticleState {
        pos: seg.position(s),
        vel: v[0],
        omega: w[0],
        temp: t[0],
        species,
    }
}

/// Advances a particle in state `st` by `dt`, returning its end state and path.
pub fn advance_one(
    env: &ForceEnv<'_>,
    integrator: &dyn ParticleIntegrator,
    st: &ParticleState,
    dt: f64,
    spin: bool,
    heat: bool,
) -> (ParticleState, Segment) {
    let (mut x, mut v, mut w, mut t) = ([st.pos], [st.vel], [st.omega], [st.temp]);
    let mut seg = [Segment::default()];
    {
        let batch = BatchMut {
            offset: 0,
            pos: &mut x,
            vel: &mut v,
            omega: if spin { &mut w } else { &mut [] },
            temp: if heat { &mut t } else { &mut [] },
            species: std::slice::from_ref(&st.species),
        };
        integrator.advance(env, batch, dt, Some(&mut seg));
    }
    Work::add(&env.work.particle_advances, 1);
    (
        ParticleState {
            pos: x[0],
            vel: v[0],
            omega: w[0],
            temp: t[0],
            species: st.species,
        },
        seg[0],
    )
}

/// One bounce: applies the wall model to a particle in state `st` touching the wall at
/// `hit`, and returns the new velocity and spin and the event (at absolute `time`; `who`
/// is the particle's index in the store and its id).
pub fn bounce(
    wall: &dyn WallModel,
    env: &ForceEnv<'_>,
    st: &ParticleState,
    hit: &WallHit,
    time: f64,
    who: (usize, u64),
    weight: f64,
) -> (Vec3, Vec3, WallEvent) {
    let sp = env.species.get(st.species);
    let mut im = [WallImpact {
        n: -hit.normal,
        v: st.vel,
        w: st.omega,
        m: sp.mass,
        a: sp.radius,
        dissipated: 0.0,
    }];
    wall.reflect(&mut im);
    let ev = WallEvent {
        time,
        i: who.0,
        id: who.1,
        point: hit.point,
        normal: hit.normal,
        normal_speed: (-st.vel.dot(&hit.normal)).max(0.0),
        speed: st.vel.norm(),
        mass: sp.mass,
        weight,
        dissipated: weight * im[0].dissipated,
    };
    (im[0].v, im[0].w, ev)
}

/// Everything the wall stage needs.
pub struct WallStage<'a> {
    /// Forces, for re-integration.
    pub env: ForceEnv<'a>,
    /// The integrator.
    pub integrator: &'a dyn ParticleIntegrator,
    /// The body.
    pub obstacle: &'a dyn Obstacle,
    /// Its wall model.
    pub wall: &'a dyn WallModel,
    /// Step start (s).
    pub time: f64,
    /// Step length (s).
    pub dt: f64,
    /// Whether wall events are kept in the log (counts are always kept).
    pub keep: bool,
}

/// Wall hits during advection: every particle's path over the step is searched for hits
/// on the obstacle (with the particle's real radius); each hit is bounced and the particle
/// re-integrated to the step end. Runs in parallel over fixed chunks; the events come back
/// in particle order, so the log is the same for any thread count.
pub fn walls_in_advection(stage: &WallStage<'_>, p: &mut Particles, paths: &StepPaths) -> EventLog {
    let spin = p.tracks_rotation();
    let heat = p.tracks_temperature();
    let weight = p.weight;
    let n = p.len();
    let species = &p.species;
    let ids = &p.id;
    let segs = &paths.segments;
    let logs: Vec<(EventLog, Vec<(usize, ParticleState)>)> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut log = EventLog {
                keep_walls: stage.keep,
                ..Default::default()
            };
            let mut changed = Vec::new();
            let lo = c * CHUNK;
            let hi = (lo + CHUNK).min(n);
            Work::add(&stage.env.work.wall_queries, hi - lo);
            for i in lo..hi {
                let sp = stage.env.species.get(species[i]);
                let mut seg = segs[i];
                let mut w0 = paths.omega0.get(i).copied().unwrap_or_default();
                let mut t0 = paths.temp0.get(i).copied().unwrap_or_default();
                let mut done = 0.0; // time along the step of the segment start
                let mut end: Option<ParticleState> = None;
                for bounce_no in 0..=MAX_BOUNCES {
                    let Some(hit) = stage.obstacle.first_hit(&seg, sp.radius, stage.dt - done)
                    else {
                        break;
                    };
                    let st = state_on_segment(
                        &stage.env,
                        stage.integrator,
                        &seg,
                        species[i],
                        w0,
                        t0,
                        hit.s,
                        spin,
                        heat,
                    );
                    let t_hit = done + hit.s;
                    let (v, w, ev) = bounce(
                        stage.wall,
                        &stage.env,
                        &st,
                        &hit,
                        stage.time + t_hit,
                        (i, ids.get(i)),
                        weight,
                    );
                    log.wall(ev);
                    let mut after = ParticleState {
                        pos: hit.center,
                        vel: v,
                        omega: w,
                        ..st
                    };
                    if bounce_no == MAX_BOUNCES {
                        // chattering: rest on the surface, moving along it
                        after.vel -= after.vel.dot(&hit.normal).min(0.0) * hit.normal;
                    }
                    let (e, s2) = advance_one(
                        &stage.env,
                        stage.integrator,
                        &after,
                        stage.dt - t_hit,
                        spin,
                        heat,
                    );
                    seg = s2;
                    w0 = after.omega;
                    t0 = after.temp;
                    done = t_hit;
                    end = Some(e);
                    if bounce_no == MAX_BOUNCES {
                        break;
                    }
                }
                if let Some(e) = end {
                    changed.push((i, e));
                }
            }
            (log, changed)
        })
        .collect();
    let mut out = EventLog {
        keep_walls: stage.keep,
        ..Default::default()
    };
    for (log, changed) in logs {
        out.merge(&log);
        for (i, e) in changed {
            p.set_state(i, &e);
        }
    }
    out
}
