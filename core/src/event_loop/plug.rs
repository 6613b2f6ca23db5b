//! The plug points of the event loop (in the manner of SPARTA's `Collide`: the loop is in
//! [`super::Dem`], the parts that vary are given to it as type parameters, so that the
//! calls made for every candidate pair are inlined):
//!
//! - **contact prediction** ([`ContactPrediction`]): the first contact of a pair on its
//!   relative path in the rest of the step (default [`PolynomialContact`], the exact roots
//!   of [`super::contact_time`]);
//! - **the broad phase's cell size** ([`CellSizing`]): the edge of the grid's cells from
//!   the extents of the paths' boxes (default [`FastestAsBig`]: the fastest twentieth of
//!   the particles go to the coarser grid of big particles). The grid itself, its sort and
//!   its half-cell invariant (the module doc of [`super::Dem`]) are what make the broad
//!   phase exact, and are not a plug point;
//! - **what a pair event does** ([`EventAction`]): the outcome of a contact (default
//!   [`Collide`]: the collision model named in the case file).
//!
//! Events are taken one at a time in time order, and each changes the predictions of the
//! events after it: the action is called with the one impact of an event. The first pass
//! of a step, whose predictions are independent, runs in chunks on every thread.

use super::contact_time;
use crate::Vec3;
use crate::plugin::{CollisionModel, Impact};
use std::fmt;

/// Solves the first contact of two spheres on their relative path.
pub trait ContactPrediction: Send + Sync + fmt::Debug {
    /// The first s in [0, `s_max`] (s) at which two spheres whose separation is
    /// d(s) = `a0` + `a1` s + `a2` s^2 (m, m/s, m/s^2) reach the contact distance `d` (m)
    /// while approaching at a normal speed above `v_eps` (m/s); `None` if there is none.
    fn first_contact(
        &self,
        a0: Vec3,
        a1: Vec3,
        a2: Vec3,
        d: f64,
        s_max: f64,
        v_eps: f64,
    ) -> Option<f64>;
}

/// The exact first root of |d(s)|^2 - D^2 ([`contact_time`]: a stable quadratic for
/// linear relative motion, the bracketed roots of the quartic for curved paths).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PolynomialContact;

impl ContactPrediction for PolynomialContact {
    #[inline(always)]
    fn first_contact(
        &self,
        a0: Vec3,
        a1: Vec3,
        a2: Vec3,
        d: f64,
        s_max: f64,
        v_eps: f64,
    ) -> Option<f64> {
        contact_time(a0, a1, a2, d, s_max, v_eps)
    }
}

/// Chooses the edge of the broad phase's cells.
pub trait CellSizing: Send + Sync + fmt::Debug {
    /// The cell edge h (m) for paths whose boxes have the largest edges `extents` (m, one
    /// a particle, at least one, in any order: the call may reorder them). Particles
    /// whose box is longer than h are "big" and go to the coarser grid; few should be,
    /// since a big particle is tested against every big cell its box meets.
    fn cell_size(&self, extents: &mut [f64]) -> f64;
}

/// The cell edge is the extent that the fastest n / 20 particles exceed (the 95 %
/// quantile), or the largest extent below 200 particles: the cost of a step stays O(N)
/// whatever the step, and a few fast particles do not make every cell large.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FastestAsBig;

impl CellSizing for FastestAsBig {
    fn cell_size(&self, extents: &mut [f64]) -> f64 {
        let n = extents.len();
        let n_big = if n < 200 { 0 } else { n / 20 };
        if n_big == 0 {
            extents.iter().copied().fold(0.0, f64::max)
        } else {
            *extents
                .select_nth_unstable_by(n - 1 - n_big, f64::total_cmp)
                .1
        }
    }
}

/// What a pair event does.
pub trait EventAction: Send + Sync + fmt::Debug {
    /// The outcome of the contacts `impacts` (one per event): sets their post-contact
    /// velocities `v1`, `v2` (m/s), spins `w1`, `w2` (rad/s) and the energy `dissipated`
    /// (J). The outcome must leave the pair receding along `n` (n.(v1 - v2) <= 0), or it
    /// meets again at once.
    fn pair(&self, impacts: &mut [Impact]);

    /// Whether the outcome reads or writes spins (they are tracked then).
    fn uses_spin(&self) -> bool;
}

/// The collision model named in the case file.
#[derive(Debug)]
pub struct Collide(pub Box<dyn CollisionModel>);

impl EventAction for Collide {
    #[inline]
    fn pair(&self, impacts: &mut [Impact]) {
        self.0.collide(impacts);
    }

    fn uses_spin(&self) -> bool {
        self.0.uses_spin()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cell_edge_leaves_one_twentieth_of_the_paths_longer_than_it() {
        // 1000 extents 0.001 .. 1.0 (shuffled): 50 are longer than the edge
        let mut e: Vec<f64> = (1..=1000)
            .map(|k| ((k * 379) % 1000 + 1) as f64 * 1e-3)
            .collect();
        let h = FastestAsBig.cell_size(&mut e);
        assert_eq!(e.iter().filter(|&&x| x > h).count(), 50);
        // below 200 particles none is big
        let mut few: Vec<f64> = (1..=150).map(|k| k as f64).collect();
        assert_eq!(FastestAsBig.cell_size(&mut few), 150.0);
    }
}
