//! Property tests for every registered collision model and restitution law: linear
//! momentum is conserved exactly (to 1e-12 relative), kinetic energy is conserved for
//! e = 1, f = 0 and otherwise lost by exactly docs/theory.md's formula (and the model reports
//! that loss), angular momentum (orbital about the origin plus spin) is conserved with
//! friction, and the normal relative velocity is reversed and scaled by the law's e.

mod common;
use dusty::Vec3;
use dusty::build::{BuildCtx, SceneInfo};
use dusty::plugin::{
    CollisionModel, CollisionModelConfig, Impact, RestitutionLaw, RestitutionLawConfig,
};
use dusty::registry::{Kind, Plugin, names};
use proptest::prelude::*;
use std::path::Path;

fn info() -> SceneInfo {
    SceneInfo::new(1e-6, 1)
}

fn model(table: &str) -> Box<dyn CollisionModel> {
    dusty::init();
    let v: toml::Value = toml::from_str::<toml::Table>(table).unwrap().into();
    let cfg = Plugin::<dyn CollisionModelConfig>::from_value(v).unwrap();
    let info = info();
    cfg.build(&BuildCtx::new("model", Path::new("."), &info, false))
        .unwrap()
}

fn law(table: &str) -> Box<dyn RestitutionLaw> {
    dusty::init();
    let v: toml::Value = toml::from_str::<toml::Table>(table).unwrap().into();
    let cfg = Plugin::<dyn RestitutionLawConfig>::from_value(v).unwrap();
    let info = info();
    cfg.build(&BuildCtx::new("restitution", Path::new("."), &info, false))
        .unwrap()
}

/// The restitution laws under test, with parameters; must cover every registered law.
fn laws() -> Vec<(&'static str, String)> {
    vec![
        ("constant", "type = \"constant\"\ne = 0.3".into()),
        (
            "thornton",
            "type = \"thornton\"\nyield_velocity = 0.5".into(),
        ),
    ]
}

#[test]
fn every_registered_model_and_law_is_covered() {
    dusty::init();
    assert_eq!(names(Kind::CollisionModel), vec!["hard_sphere"]);
    let mut tested: Vec<&str> = laws().iter().map(|l| l.0).collect();
    tested.sort();
    assert_eq!(names(Kind::RestitutionLaw), tested);
}

fn unit(a: f64, b: f64) -> Vec3 {
    dusty::math::unit_from_uniform(a, b)
}

prop_compose! {
    /// A random approaching impact of two spheres touching at the origin's neighbourhood.
    fn impact()(
        m1 in 1e-13f64..1e-10, m2 in 1e-13f64..1e-10,
        a1 in 1e-6f64..1e-4, a2 in 1e-6f64..1e-4,
        n in (0.0f64..1.0, 0.0f64..1.0),
        v1 in prop::array::uniform3(-100.0f64..100.0),
        v2 in prop::array::uniform3(-100.0f64..100.0),
        w1 in prop::array::uniform3(-1e6f64..1e6),
        w2 in prop::array::uniform3(-1e6f64..1e6),
        r1 in prop::array::uniform3(-1e-3f64..1e-3),
    ) -> (Impact, Vec3) {
        let mut n = unit(n.0, n.1);
        let (v1, v2) = (Vec3::from(v1), Vec3::from(v2));
        if n.dot(&(v1 - v2)) < 0.0 { n = -n; }
        (Impact { n, v1, v2, w1: Vec3::from(w1), w2: Vec3::from(w2), m1, m2, a1, a2, ..Default::default() }, Vec3::from(r1))
    }
}

fn energy(im: &Impact) -> f64 {
    let (i1, i2) = (0.4 * im.m1 * im.a1 * im.a1, 0.4 * im.m2 * im.a2 * im.a2);
    0.5 * (im.m1 * im.v1.norm_squared() + im.m2 * im.v2.norm_squared())
        + 0.5 * (i1 * im.w1.norm_squared() + i2 * im.w2.norm_squared())
}

fn momentum(im: &Impact) -> Vec3 {
    im.m1 * im.v1 + im.m2 * im.v2
}

/// Orbital (about the origin, sphere 1 at r1 and 2 at r1 + (a1 + a2) n) plus spin.
fn angular_momentum(im: &Impact, r1: Vec3) -> Vec3 {
    let r2 = r1 + (im.a1 + im.a2) * im.n;
    let (i1, i2) = (0.4 * im.m1 * im.a1 * im.a1, 0.4 * im.m2 * im.a2 * im.a2);
    im.m1 * r1.cross(&im.v1) + im.m2 * r2.cross(&im.v2) + i1 * im.w1 + i2 * im.w2
}

fn collide(m: &dyn CollisionModel, im: &Impact) -> Impact {
    let mut a = [*im];
    m.collide(&mut a);
    a[0]
}

proptest! {
    #![proptest_config(common::prop_config(2000))]

    #[test]
    fn momentum_is_conserved((im, _) in impact(), e in 0.0f64..=1.0, f in 0.0f64..1.0) {
        let m = model(&format!("type = \"hard_sphere\"\nrestitution = {e}\nfriction = {f}"));
        let out = collide(m.as_ref(), &im);
        let scale = im.m1 * im.v1.norm() + im.m2 * im.v2.norm();
        prop_assert!((momentum(&out) - momentum(&im)).norm() <= 1e-12 * scale);
    }

    #[test]
    fn elastic_smooth_collisions_conserve_energy((im, _) in impact()) {
        let m = model("type = \"hard_sphere\"\nrestitution = 1.0\nfriction = 0.0");
        let out = collide(m.as_ref(), &im);
        prop_assert!((energy(&out) - energy(&im)).abs() <= 1e-12 * energy(&im));
        prop_assert!(out.dissipated.abs() <= 1e-12 * energy(&im));
        // the normal relative velocity is reversed
        let gn = im.n.dot(&(im.v1 - im.v2));
        let gn2 = out.n.dot(&(out.v1 - out.v2));
        prop_assert!((gn2 + gn).abs() <= 1e-12 * (im.v1 - im.v2).norm());
    }

    #[test]
    fn smooth_collisions_lose_half_mu_one_minus_e2_gn2((im, _) in impact(), e in 0.0f64..=1.0) {
        let m = model(&format!("type = \"hard_sphere\"\nrestitution = {e}"));
        let out = collide(m.as_ref(), &im);
        let mu = im.m1 * im.m2 / (im.m1 + im.m2);
        let gn = im.n.dot(&(im.v1 - im.v2));
        let loss = 0.5 * mu * (1.0 - e * e) * gn * gn;
        let tol = 1e-12 * energy(&im);
        prop_assert!((energy(&im) - energy(&out) - loss).abs() <= tol);
        prop_assert!((out.dissipated - loss).abs() <= tol);
        // spins untouched without friction
        prop_assert_eq!(out.w1, im.w1);
        prop_assert_eq!(out.w2, im.w2);
    }

    #[test]
    fn friction_conserves_angular_momentum_and_loses_the_derived_energy(
        (im, r1) in impact(), e in 0.0f64..=1.0, f in 0.01f64..1.0,
    ) {
        let m = model(&format!("type = \"hard_sphere\"\nrestitution = {e}\nfriction = {f}"));
        let out = collide(m.as_ref(), &im);
        let l0 = angular_momentum(&im, r1);
        let l1 = angular_momentum(&out, r1);
        let (i1, i2) = (0.4 * im.m1 * im.a1 * im.a1, 0.4 * im.m2 * im.a2 * im.a2);
        let scale = (im.m1 * r1.cross(&im.v1)).norm()
            + (im.m2 * (r1 + (im.a1 + im.a2) * im.n).cross(&im.v2)).norm()
            + (i1 * im.w1).norm() + (i2 * im.w2).norm();
        prop_assert!((l1 - l0).norm() <= 1e-12 * scale, "{:?} vs {:?}", l0, l1);
        // the loss docs/theory.md gives for sticking, and the derived one for sliding
        let mu = im.m1 * im.m2 / (im.m1 + im.m2);
        let g = im.v1 - im.v2;
        let gn = im.n.dot(&g);
        let gc = g + im.a1 * im.w1.cross(&im.n) + im.a2 * im.w2.cross(&im.n);
        let gct = (gc - gc.dot(&im.n) * im.n).norm();
        let sliding = gn / gct < 2.0 / (7.0 * f * (1.0 + e));
        let loss = if sliding {
            mu * (0.5 * (1.0 - e * e) * gn * gn + (1.0 + e) * f * gn * gct
                - 1.75 * (1.0 + e) * (1.0 + e) * f * f * gn * gn)
        } else {
            mu * (0.5 * (1.0 - e * e) * gn * gn + gct * gct / 7.0)
        };
        let tol = 1e-11 * energy(&im);
        prop_assert!(loss >= -tol, "a collision never creates energy: {}", loss);
        prop_assert!((energy(&im) - energy(&out) - loss).abs() <= tol);
        prop_assert!((out.dissipated - loss).abs() <= tol);
    }

    #[test]
    fn every_law_scales_the_normal_velocity_by_its_e((im, _) in impact(), k in 0usize..2) {
        let (name, table) = &laws()[k];
        let m = model(&format!("type = \"hard_sphere\"\nrestitution = {{ {} }}", table.replace('\n', ", ")));
        let l = law(table);
        let gn = im.n.dot(&(im.v1 - im.v2));
        let mut e = [0.0];
        l.restitution(&[gn], &mut e);
        prop_assert!((0.0..=1.0).contains(&e[0]), "{}: e = {}", name, e[0]);
        let out = collide(m.as_ref(), &im);
        let gn2 = out.n.dot(&(out.v1 - out.v2));
        prop_assert!((gn2 + e[0] * gn).abs() <= 1e-12 * (im.v1 - im.v2).norm(), "{}", name);
        let scale = im.m1 * im.v1.norm() + im.m2 * im.v2.norm();
        prop_assert!((momentum(&out) - momentum(&im)).norm() <= 1e-12 * scale);
    }

    #[test]
    fn laws_stay_in_zero_one_and_thornton_falls_with_speed(v in 0.0f64..1e4, vy in 1e-3f64..10.0) {
        let t = dusty::plugins::restitution::Thornton { yield_velocity: vy };
        let mut e = [0.0; 2];
        t.restitution(&[v, 2.0 * v + 1e-9], &mut e);
        prop_assert!((0.0..=1.0).contains(&e[0]));
        prop_assert!(e[1] <= e[0] + 1e-15);
    }
}

#[test]
fn a_receding_pair_is_left_alone() {
    let m = model("type = \"hard_sphere\"\nrestitution = 0.5\nfriction = 0.3");
    let im = Impact {
        n: Vec3::x(),
        v1: Vec3::new(-1.0, 0.0, 0.0),
        v2: Vec3::new(1.0, 0.5, 0.0),
        m1: 1.0,
        m2: 2.0,
        a1: 0.1,
        a2: 0.2,
        ..Default::default()
    };
    let out = collide(m.as_ref(), &im);
    assert_eq!(out.v1, im.v1);
    assert_eq!(out.v2, im.v2);
    assert_eq!(out.dissipated, 0.0);
}

#[test]
fn a_wall_reflects_with_e_and_keeps_its_infinite_mass() {
    let m = model("type = \"hard_sphere\"\nrestitution = 0.5");
    let im = Impact {
        n: Vec3::x(),
        v1: Vec3::new(10.0, 3.0, 0.0),
        v2: Vec3::zeros(),
        m1: 2.0,
        m2: f64::INFINITY,
        a1: 0.1,
        ..Default::default()
    };
    let out = collide(m.as_ref(), &im);
    assert_eq!(out.v1, Vec3::new(-5.0, 3.0, 0.0));
    assert_eq!(out.v2, Vec3::zeros());
    assert_eq!(out.dissipated, 0.5 * 2.0 * (1.0 - 0.25) * 100.0);
}
