//! `hard_sphere`: the hard-sphere collision with restitution e and Coulomb friction f of
//! Crowe, Sommerfeld and Tsuji (1998), docs/theory.md section 6.
//!
//! n is the unit normal from sphere 1 to sphere 2, G = v1 - v2, g_n = n.G > 0 for an
//! approaching pair, G_c = G + a1 w1 x n + a2 w2 x n the slip velocity of the contact
//! points, G_ct its tangential part and t = G_ct / |G_ct|; mu* = m1 m2 / M.
//!
//! - Sliding, when g_n / |G_ct| < 2 / (7 f (1 + e)): the impulse on 1 is
//!   J = -(n + f t) (1 + e) mu* g_n, and w1 changes by (a1 / I1) n x J.
//! - Sticking, otherwise: J = -[(1 + e) g_n n + (2/7) |G_ct| t] mu*.
//! - f = 0: J = -(1 + e) mu* g_n n.
//!
//! Sphere 2 gets -J (at its contact point -a2 n). Linear momentum is conserved exactly,
//! and angular momentum (orbital plus spin) when the spheres touch at |r2 - r1| = a1 + a2.
//! The kinetic energy lost is (derived, see the tests)
//!
//! - sticking: (1/2) mu* (1 - e^2) g_n^2 + (1/7) mu* |G_ct|^2;
//! - sliding: (1/2) mu* (1 - e^2) g_n^2 + (1 + e) mu* f g_n |G_ct| - (7/4) (1 + e)^2 mu* f^2 g_n^2.
//!
//! The restitution is a number in [0, 1] or a restitution law (`{ type = "thornton", ... }`)
//! that gives e from the normal impact speed g_n.

use crate::restitution::Constant;
use dusty_core::Vec3;
use dusty_core::build::{BuildCtx, ParamError};
use dusty_core::plugin::{
    CollisionModel, CollisionModelConfig, Impact, RestitutionLaw, RestitutionLawConfig,
};
use dusty_core::registry::Plugin;
use dusty_core::units::Ratio;
use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// A restitution coefficient: a constant, or a law of the impact speed.
#[derive(Debug)]
pub enum Restitution {
    /// e, constant.
    Constant(Ratio),
    /// e from a restitution law.
    Law(Plugin<dyn RestitutionLawConfig>),
}

impl Serialize for Restitution {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Restitution::Constant(e) => e.serialize(s),
            Restitution::Law(l) => l.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for Restitution {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Restitution;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a restitution coefficient in [0, 1] or a restitution law table")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Restitution, E> {
                Ratio::deserialize(de::value::F64Deserializer::new(v)).map(Restitution::Constant)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Restitution, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Restitution, E> {
                self.visit_f64(v as f64)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Restitution, E> {
                Plugin::deserialize(de::value::StrDeserializer::new(v)).map(Restitution::Law)
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Restitution, A::Error> {
                Plugin::deserialize(de::value::MapAccessDeserializer::new(map))
                    .map(Restitution::Law)
            }
        }
        d.deserialize_any(V)
    }
}

fn default_friction() -> Ratio {
    Ratio::new(0.0)
}

/// Config of `hard_sphere`.
///
/// ```toml
/// model = { type = "hard_sphere", restitution = 0.5, friction = 0.0 }
/// model = { type = "hard_sphere", restitution = { type = "thornton", yield_velocity = 1.0 } }
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HardSphereConfig {
    /// Restitution e in [0, 1], or a law.
    pub restitution: Restitution,
    /// Coulomb friction coefficient f >= 0.
    #[serde(default = "default_friction")]
    pub friction: Ratio,
}

#[typetag::serde(name = "hard_sphere")]
impl CollisionModelConfig for HardSphereConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn CollisionModel>, ParamError> {
        let friction = ctx.non_negative("friction", self.friction.si())?;
        let law: Box<dyn RestitutionLaw> = match &self.restitution {
            Restitution::Constant(e) => {
                Box::new(Constant(ctx.within("restitution", e.si(), 0.0, 1.0)?))
            }
            Restitution::Law(l) => l.build(&ctx.child("restitution"))?,
        };
        Ok(Box::new(HardSphere { law, friction }))
    }
}
dusty_core::register_plugin!(
    CollisionModel,
    "hard_sphere",
    "hard spheres with restitution (constant or a law) and Coulomb friction"
);

/// The hard-sphere model.
#[derive(Debug)]
pub struct HardSphere {
    /// Restitution law.
    pub law: Box<dyn RestitutionLaw>,
    /// Friction coefficient f.
    pub friction: f64,
}

impl HardSphere {
    /// A model with constant restitution `e` and friction `f`.
    pub fn new(e: f64, f: f64) -> Self {
        Self {
            law: Box::new(Constant(e)),
            friction: f,
        }
    }
}

impl CollisionModel for HardSphere {
    fn collide(&self, impacts: &mut [Impact]) {
        let mut speeds = [0.0; 32];
        let mut es = [0.0; 32];
        for chunk in impacts.chunks_mut(32) {
            let k = chunk.len();
            for (s, im) in speeds.iter_mut().zip(chunk.iter()) {
                *s = im.n.dot(&(im.v1 - im.v2)).max(0.0);
            }
            self.law.restitution(&speeds[..k], &mut es[..k]);
            for (im, &e) in chunk.iter_mut().zip(es.iter()) {
                let e = if im.force_elastic { 1.0 } else { e };
                apply(im, e, self.friction);
            }
        }
    }

    fn uses_spin(&self) -> bool {
        self.friction > 0.0
    }
}

/// One impact with restitution `e` and friction `f` (docs/theory.md section 6).
#[inline]
pub fn apply(im: &mut Impact, e: f64, f: f64) {
    let n = im.n;
    let g = im.v1 - im.v2;
    let gn = n.dot(&g);
    im.dissipated = 0.0;
    if gn <= 0.0 {
        return;
    }
    let (q2, q1) = im.mass_fractions(); // m2/M, m1/M
    let mu = im.reduced_mass();
    let e1 = 1.0 + e;
    // Tangential slip of the contact points.
    let (gct, t) = if f > 0.0 {
        let gc = g + im.a1 * im.w1.cross(&n) + im.a2 * im.w2.cross(&n);
        let gct = gc - gc.dot(&n) * n;
        let m = gct.norm();
        if m > 1e-14 * gn {
            (m, gct / m)
        } else {
            (0.0, Vec3::zeros())
        }
    } else {
        (0.0, Vec3::zeros())
    };
    if gct == 0.0 {
        let dv = e1 * gn * n;
        im.v1 -= q2 * dv;
        im.v2 += q1 * dv;
        im.dissipated = 0.5 * mu * (1.0 - e * e) * gn * gn;
        return;
    }
    let nxt = n.cross(&t);
    let wall = im.m2.is_infinite();
    if gn / gct < 2.0 / (7.0 * f * e1) {
        // Sliding.
        let p = gn * e1;
        im.v1 -= q2 * p * (n + f * t);
        im.v2 += q1 * p * (n + f * t);
        im.w1 -= (2.5 / im.a1) * p * f * q2 * nxt;
        if !wall {
            im.w2 -= (2.5 / im.a2) * p * f * q1 * nxt;
        }
        im.dissipated = mu
            * (0.5 * (1.0 - e * e) * gn * gn + e1 * f * gn * gct
                - 1.75 * e1 * e1 * f * f * gn * gn);
    } else {
        // Sticking.
        let dv = e1 * gn * n + (2.0 / 7.0) * gct * t;
        im.v1 -= q2 * dv;
        im.v2 += q1 * dv;
        im.w1 -= (5.0 / (7.0 * im.a1)) * gct * q2 * nxt;
        if !wall {
            im.w2 -= (5.0 / (7.0 * im.a2)) * gct * q1 * nxt;
        }
        im.dissipated = mu * (0.5 * (1.0 - e * e) * gn * gn + gct * gct / 7.0);
    }
}
