//! Particle hits on the obstacle, shared by every collision method: the state of a
//! particle at a point of its path, one bounce on the wall, and the handling of wall hits
//! during advection for the methods that do not queue them (collisionless runs, DSMC).
//!
//! A particle's path over (part of) a step is a [`Segment`]. At a hit at time s along it,
//! the position is the path's (consistent with the contact), and velocity, spin and
//! temperature are the integrator's exact state at s (for free flight, the path's). The
//! wall model reflects it; the integrator carries it from s to the step end on a new
//! path, which is searched for the next hit, and so on.

use crate::events::{EventLog, Kick, WallEvent};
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
    let mut im = [wall_impact(env, st, hit)];
    wall.reflect(&mut im);
    let ev = wall_event(env, st, hit, &im[0], (time, who.0, who.1), weight);
    (im[0].v, im[0].w, ev)
}

/// The impact of a particle in state `st` touching the wall at `hit`, for the wall model.
fn wall_impact(env: &ForceEnv<'_>, st: &ParticleState, hit: &WallHit) -> WallImpact {
    let sp = env.species.get(st.species);
    WallImpact {
        n: -hit.normal,
        v: st.vel,
        w: st.omega,
        m: sp.mass,
        a: sp.radius,
        dissipated: 0.0,
    }
}

/// The event of that impact once reflected (`im`), at absolute time `time` of particle
/// `i` (store index) with id `id`, for `weight` real particles.
fn wall_event(
    env: &ForceEnv<'_>,
    st: &ParticleState,
    hit: &WallHit,
    im: &WallImpact,
    (time, i, id): (f64, usize, u64),
    weight: f64,
) -> WallEvent {
    WallEvent {
        time,
        i,
        id,
        point: hit.point,
        normal: hit.normal,
        normal_speed: (-st.vel.dot(&hit.normal)).max(0.0),
        speed: st.vel.norm(),
        mass: env.species.get(st.species).mass,
        weight,
        dissipated: weight * im.dissipated,
    }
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
    /// Whether the particles' kicks at their hits are kept ([`EventLog::keep_kicks`]).
    pub kicks: bool,
}

/// Wall hits during advection: every particle's path over the step is searched for hits
/// on the obstacle (with the particle's real radius); each hit is bounced and the particle
/// re-integrated to the step end. Runs in parallel over fixed chunks; the events come back
/// in particle order, so the log is the same for any thread count.
///
/// Within a chunk the work goes in rounds, each a batch: the first hits of every path
/// still searched ([`Obstacle::first_hits`]), the states at those hits (one integrator
/// call, [`states_on_segments`]), the bounces (one wall-model call, [`bounces`]) and the
/// re-integrations to the step end (one call, [`ParticleIntegrator::advance_each`]); the
/// particles that bounced are searched again on their new paths in the next round, up to
/// [`MAX_BOUNCES`]. Each particle's arithmetic is the same as bounce by bounce, and its
/// events are put back in particle order, so the bits are those of one particle at a time.
pub fn walls_in_advection(stage: &WallStage<'_>, p: &mut Particles, paths: &StepPaths) -> EventLog {
    let spin = p.tracks_rotation();
    let heat = p.tracks_temperature();
    let n = p.len();
    let logs: Vec<(EventLog, Vec<(usize, ParticleState)>)> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let lo = c * CHUNK;
            let hi = (lo + CHUNK).min(n);
            Work::add(&stage.env.work.wall_queries, hi - lo);
            chunk_walls(stage, p, paths, lo..hi, (spin, heat))
        })
        .collect();
    let mut out = EventLog {
        keep_walls: stage.keep,
        keep_kicks: stage.kicks,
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

/// A particle's progress through the wall stage once it has hit the wall: its index,
/// its current path (from the last bounce, `done` s into the step), the spin and
/// temperature at the path's start, and its end state.
struct Track {
    i: usize,
    seg: Segment,
    w0: Vec3,
    t0: f64,
    done: f64,
    end: Option<ParticleState>,
}

/// The wall stage of the particles `range`: their events (in particle order) and their
/// changed end states.
fn chunk_walls(
    stage: &WallStage<'_>,
    p: &Particles,
    paths: &StepPaths,
    range: std::ops::Range<usize>,
    (spin, heat): (bool, bool),
) -> (EventLog, Vec<(usize, ParticleState)>) {
    let env = &stage.env;
    let lo = range.start;
    let radius = |i: usize| env.species.get(p.species[i]).radius;
    // round 0: every path of the range, in place; one radius for one species
    let mut radii = Vec::new();
    if env.species.len() == 1 {
        radii.push(env.species.get(0).radius);
    } else {
        radii.extend(range.clone().map(radius));
    }
    let mut hits = Vec::new();
    let segs0 = &paths.segments[range.clone()];
    stage
        .obstacle
        .first_hits(segs0, &radii, &[stage.dt], &mut hits);
    // the particles that hit, from their first hit on; `found` holds (track, hit)
    let mut tracks: Vec<Track> = hits
        .iter()
        .map(|&(q, _)| {
            let i = lo + q;
            Track {
                i,
                seg: paths.segments[i],
                w0: paths.omega0.get(i).copied().unwrap_or_default(),
                t0: paths.temp0.get(i).copied().unwrap_or_default(),
                done: 0.0,
                end: None,
            }
        })
        .collect();
    let mut found: Vec<(usize, WallHit)> = hits.iter().enumerate().map(|(k, h)| (k, h.1)).collect();
    let mut events: Vec<(usize, WallEvent)> = Vec::new();
    let mut kicks: Vec<(usize, Kick)> = Vec::new();
    let mut segs = Vec::new();
    let mut s_max = Vec::new();
    for bounce_no in 0..=MAX_BOUNCES {
        if found.is_empty() {
            break;
        }
        // the states at the hits, the bounces, the re-integrations to the step end
        let starts: Vec<PathStart> = found
            .iter()
            .map(|&(k, ref h)| {
                let t = &tracks[k];
                (t.seg, p.species[t.i], t.w0, t.t0, h.s)
            })
            .collect();
        let at = states_on_segments(env, stage.integrator, &starts, spin, heat);
        let whos: Vec<(f64, usize, u64)> = found
            .iter()
            .map(|&(k, ref h)| {
                let t = &tracks[k];
                (stage.time + (t.done + h.s), t.i, p.id.get(t.i))
            })
            .collect();
        let wall_hits: Vec<WallHit> = found.iter().map(|h| h.1).collect();
        let bounced = bounces(stage.wall, env, &at, &wall_hits, &whos, p.weight);
        let mut after = Vec::with_capacity(found.len());
        let mut rest = Vec::with_capacity(found.len());
        for ((&(k, ref h), st), (v, w, ev)) in found.iter().zip(&at).zip(bounced) {
            events.push((tracks[k].i, ev));
            let mut a = ParticleState {
                pos: h.center,
                vel: v,
                omega: w,
                ..*st
            };
            if bounce_no == MAX_BOUNCES {
                // chattering: rest on the surface, moving along it
                a.vel -= a.vel.dot(&h.normal).min(0.0) * h.normal;
            }
            if stage.kicks {
                let i = tracks[k].i;
                let sp = env.species.get(st.species);
                let (before, after) = ((st.vel, st.omega), (a.vel, a.omega));
                let kick = Kick::new(p.id.get(i), before, after, sp.inertia / sp.mass);
                kicks.push((i, kick));
            }
            after.push(a);
            rest.push(stage.dt - (tracks[k].done + h.s));
        }
        let ends = advance_states(env, stage.integrator, &after, &rest, spin, heat);
        for ((&(k, ref h), a), (e, seg)) in found.iter().zip(&after).zip(ends) {
            let t = &mut tracks[k];
            t.seg = seg;
            t.w0 = a.omega;
            t.t0 = a.temp;
            t.done += h.s;
            t.end = Some(e);
        }
        if bounce_no == MAX_BOUNCES {
            break;
        }
        // the next hits of the particles that bounced, on their new paths
        let bounced_tracks: Vec<usize> = found.iter().map(|f| f.0).collect();
        segs.clear();
        s_max.clear();
        radii.clear();
        for &k in &bounced_tracks {
            let t = &tracks[k];
            segs.push(t.seg);
            s_max.push(stage.dt - t.done);
            radii.push(radius(t.i));
        }
        hits.clear();
        stage.obstacle.first_hits(&segs, &radii, &s_max, &mut hits);
        found = hits.iter().map(|&(q, h)| (bounced_tracks[q], h)).collect();
    }
    // the events in particle order, each particle's in bounce order
    events.sort_by_key(|e| e.0);
    kicks.sort_by_key(|e| e.0);
    let mut log = EventLog {
        keep_walls: stage.keep,
        keep_kicks: stage.kicks,
        ..Default::default()
    };
    for (_, ev) in events {
        log.wall(ev);
    }
    log.kicks.extend(kicks.into_iter().map(|k| k.1));
    let changed = tracks
        .into_iter()
        .filter_map(|t| t.end.map(|e| (t.i, e)))
        .collect();
    (log, changed)
}

/// The start of a path and a time along it: (path, species, spin and temperature at its
/// start, s).
pub type PathStart = (Segment, u16, Vec3, f64, f64);

/// [`state_on_segment`] of a batch: the state at time s along each path (the position
/// the path's), those off a free path integrated in one call.
pub fn states_on_segments(
    env: &ForceEnv<'_>,
    integrator: &dyn ParticleIntegrator,
    starts: &[PathStart],
    spin: bool,
    heat: bool,
) -> Vec<ParticleState> {
    let mut out: Vec<ParticleState> = starts
        .iter()
        .map(|&(seg, species, w0, t0, s)| ParticleState {
            pos: seg.position(s),
            vel: seg.velocity(s),
            omega: w0,
            temp: t0,
            species,
        })
        .collect();
    if env.is_free_flight() {
        return out;
    }
    let which: Vec<usize> = (0..starts.len()).filter(|&k| starts[k].4 != 0.0).collect();
    if which.is_empty() {
        return out;
    }
    let mut col = StateColumns::gather(which.iter().map(|&k| {
        let (seg, species, w0, t0, _) = starts[k];
        ParticleState {
            pos: seg.r0,
            vel: seg.r1,
            omega: w0,
            temp: t0,
            species,
        }
    }));
    let dts: Vec<f64> = which.iter().map(|&k| starts[k].4).collect();
    col.advance(env, integrator, &dts, (spin, heat), None);
    // the position is the path's (consistent with the contact), the rest the integrator's
    for (q, &k) in which.iter().enumerate() {
        let st = col.state(q);
        out[k] = ParticleState {
            pos: out[k].pos,
            ..st
        };
    }
    out
}

/// [`advance_one`] of a batch: each state advanced by its own `dts[k]` (s), in one
/// integrator call; the end states and paths.
pub fn advance_states(
    env: &ForceEnv<'_>,
    integrator: &dyn ParticleIntegrator,
    states: &[ParticleState],
    dts: &[f64],
    spin: bool,
    heat: bool,
) -> Vec<(ParticleState, Segment)> {
    let mut col = StateColumns::gather(states.iter().copied());
    let mut segs = vec![Segment::default(); states.len()];
    col.advance(env, integrator, dts, (spin, heat), Some(&mut segs));
    Work::add(&env.work.particle_advances, states.len());
    (0..states.len()).map(|k| (col.state(k), segs[k])).collect()
}

/// Particle states in columns, for one integrator call.
struct StateColumns {
    pos: Vec<Vec3>,
    vel: Vec<Vec3>,
    omega: Vec<Vec3>,
    temp: Vec<f64>,
    species: Vec<u16>,
}

impl StateColumns {
    fn gather(states: impl Iterator<Item = ParticleState>) -> Self {
        let mut c = StateColumns {
            pos: Vec::new(),
            vel: Vec::new(),
            omega: Vec::new(),
            temp: Vec::new(),
            species: Vec::new(),
        };
        for st in states {
            c.pos.push(st.pos);
            c.vel.push(st.vel);
            c.omega.push(st.omega);
            c.temp.push(st.temp);
            c.species.push(st.species);
        }
        c
    }

    /// Advances state k by `dts[k]` (s), spins and temperatures where tracked.
    fn advance(
        &mut self,
        env: &ForceEnv<'_>,
        integrator: &dyn ParticleIntegrator,
        dts: &[f64],
        (spin, heat): (bool, bool),
        segments: Option<&mut [Segment]>,
    ) {
        let batch = BatchMut {
            offset: 0,
            pos: &mut self.pos,
            vel: &mut self.vel,
            omega: if spin { &mut self.omega } else { &mut [] },
            temp: if heat { &mut self.temp } else { &mut [] },
            species: &self.species,
        };
        integrator.advance_each(env, batch, dts, segments);
    }

    fn state(&self, k: usize) -> ParticleState {
        ParticleState {
            pos: self.pos[k],
            vel: self.vel[k],
            omega: self.omega[k],
            temp: self.temp[k],
            species: self.species[k],
        }
    }
}

/// [`bounce`] of a batch, in one call of the wall model: the new velocity and spin of
/// each particle in state `states[k]` touching the wall at `hits[k]`, and its event
/// (`whos[k]` = (absolute time, index in the store, id)).
pub fn bounces(
    wall: &dyn WallModel,
    env: &ForceEnv<'_>,
    states: &[ParticleState],
    hits: &[WallHit],
    whos: &[(f64, usize, u64)],
    weight: f64,
) -> Vec<(Vec3, Vec3, WallEvent)> {
    let mut im: Vec<WallImpact> = (states.iter().zip(hits))
        .map(|(st, hit)| wall_impact(env, st, hit))
        .collect();
    wall.reflect(&mut im);
    (states.iter().zip(hits).zip(whos).zip(&im))
        .map(|(((st, hit), &who), im)| (im.v, im.w, wall_event(env, st, hit, im, who, weight)))
        .collect()
}
