//! Property tests for every registered normal sampler: n is a unit vector, oriented
//! samplers make the pair approach; `bird` samples the impact parameter as Bird describes
//! (b^2 uniform on [0, D^2], azimuth uniform); `isotropic` is uniform on the sphere.
//! Statistical tests use fixed seeds and state their tolerance.

mod common;
use dusty::Vec3;
use dusty::build::{BuildCtx, SceneInfo};
use dusty::plugin::{NormalSampler, NormalSamplerConfig, PairGeometry};
use dusty::registry::{Kind, Plugin, names};
use dusty::rng::{Purpose, stream};
use proptest::prelude::*;
use std::path::Path;

fn sampler(table: &str) -> Box<dyn NormalSampler> {
    dusty::init();
    let v: toml::Value = toml::from_str::<toml::Table>(table).unwrap().into();
    let cfg = Plugin::<dyn NormalSamplerConfig>::from_value(v).unwrap();
    let info = SceneInfo::new(1.0, 1);
    cfg.build(&BuildCtx::new(
        "collisions.sampler",
        Path::new("."),
        &info,
        false,
    ))
    .unwrap()
}

/// The samplers under test; must cover every registered one.
const SAMPLERS: [(&str, &str); 5] = [
    ("centers", "type = \"centers\""),
    ("centers", "type = \"centers\"\norient = false"),
    ("isotropic", "type = \"isotropic\""),
    ("isotropic", "type = \"isotropic\"\norient = false"),
    ("bird", "type = \"bird\""),
];

#[test]
fn every_registered_sampler_is_covered() {
    dusty::init();
    let mut tested: Vec<&str> = SAMPLERS.iter().map(|s| s.0).collect();
    tested.sort();
    tested.dedup();
    let mut registered = names(Kind::NormalSampler);
    registered.sort();
    assert_eq!(registered, tested);
}

fn draw(s: &dyn NormalSampler, pairs: &[PairGeometry], seed: u64) -> Vec<Vec3> {
    let mut rng = stream(seed, 0, Purpose::Normals, 0);
    let mut out = vec![Vec3::zeros(); pairs.len()];
    s.sample(pairs, &mut rng, &mut out);
    out
}

proptest! {
    #![proptest_config(common::prop_config(500))]

    /// Also: a sampler that says it ignores the separation (the engine then gives it
    /// dr = 0 and loads no positions) draws the same normal whatever dr is.
    #[test]
    fn normals_are_unit_and_oriented_ones_approach(
        k in 0usize..5,
        dr in prop::array::uniform3(-1e-3f64..1e-3),
        g in prop::array::uniform3(-100.0f64..100.0),
        seed in any::<u64>(),
    ) {
        let (name, table) = SAMPLERS[k];
        let s = sampler(table);
        let pair = PairGeometry { dr: Vec3::from(dr), g: Vec3::from(g) };
        let n = draw(s.as_ref(), &[pair], seed)[0];
        prop_assert!((n.norm() - 1.0).abs() < 1e-14, "{}: |n| = {}", name, n.norm());
        if !table.contains("orient = false") {
            prop_assert!(n.dot(&pair.g) <= 0.0, "{}: n.g = {}", name, n.dot(&pair.g));
        }
        if name == "centers" && !table.contains("orient = false") {
            // along the line of centres, either way
            prop_assert!((n.dot(&pair.dr).abs() - pair.dr.norm()).abs() < 1e-12 * pair.dr.norm());
        }
        let without = PairGeometry { dr: Vec3::zeros(), g: pair.g };
        if !s.uses_separation() {
            prop_assert!(
                draw(s.as_ref(), &[without], seed)[0] == n,
                "{} says it ignores dr but its normal changes with it", name
            );
        }
        // the sampler built on the line of centres must say it uses it
        if name == "centers" {
            prop_assert!(s.uses_separation());
        }
    }
}

/// Pearson chi-square of counts against equal expectations.
fn chi2(counts: &[f64]) -> f64 {
    let n: f64 = counts.iter().sum();
    let e = n / counts.len() as f64;
    counts.iter().map(|c| (c - e) * (c - e) / e).sum()
}

#[test]
fn bird_samples_b_squared_uniform_and_the_azimuth_uniform() {
    // g along an oblique axis; b = sin chi (D = 1), b^2 = 1 - cos^2 chi uniform on [0, 1].
    let s = sampler("type = \"bird\"");
    let g = Vec3::new(1.0, -2.0, 0.5);
    let a = -g.normalize();
    let pairs = vec![PairGeometry { dr: Vec3::x(), g }; 200_000];
    let ns = draw(s.as_ref(), &pairs, 7);
    let mut b2 = [0.0; 20];
    let mut az = [0.0; 20];
    let (j, k) = dusty::plugins::samplers::normal_pair(&a);
    for n in &ns {
        let c = n.dot(&a);
        assert!(c >= 0.0, "n points along the approach");
        let b = (1.0 - c * c).max(0.0);
        b2[((b * 20.0) as usize).min(19)] += 1.0;
        let e = n.dot(&k).atan2(n.dot(&j)) + std::f64::consts::PI;
        az[((e / std::f64::consts::TAU * 20.0) as usize).min(19)] += 1.0;
    }
    // 19 degrees of freedom: chi-square below 43.8 with probability 0.999
    assert!(chi2(&b2) < 43.8, "b^2 bins {b2:?}");
    assert!(chi2(&az) < 43.8, "azimuth bins {az:?}");
}

#[test]
fn isotropic_is_uniform_on_the_sphere() {
    // Unoriented: cos theta about z and the azimuth are uniform; 20 x 20 equal-area cells.
    let s = sampler("type = \"isotropic\"\norient = false");
    let pairs = vec![
        PairGeometry {
            dr: Vec3::x(),
            g: Vec3::y()
        };
        400_000
    ];
    let ns = draw(s.as_ref(), &pairs, 11);
    let mut cells = vec![0.0; 400];
    for n in &ns {
        let c = ((n.z + 1.0) * 10.0) as usize;
        let e = n.y.atan2(n.x) + std::f64::consts::PI;
        let a = (e / std::f64::consts::TAU * 20.0) as usize;
        cells[c.min(19) * 20 + a.min(19)] += 1.0;
    }
    // 399 degrees of freedom: chi-square below 496 with probability 0.999
    let x = chi2(&cells);
    assert!(x < 496.0, "chi2 = {x}");
    // mean direction zero within 4 standard errors (1/sqrt(3N) per component)
    let m: Vec3 = ns.iter().sum::<Vec3>() / ns.len() as f64;
    assert!(m.norm() < 4.0 * (3.0f64 * ns.len() as f64).sqrt().recip() * 3f64.sqrt());
}

#[test]
fn oriented_isotropic_gives_the_angle_density_sin_chi() {
    // Folded onto the approach hemisphere, cos chi = -n.g/|g| is uniform on [0, 1].
    let s = sampler("type = \"isotropic\"");
    let g = Vec3::new(0.3, 0.4, -1.0);
    let pairs = vec![PairGeometry { dr: Vec3::x(), g }; 200_000];
    let ns = draw(s.as_ref(), &pairs, 3);
    let mut bins = [0.0; 20];
    for n in &ns {
        let c = -n.dot(&g) / g.norm();
        bins[((c * 20.0) as usize).min(19)] += 1.0;
    }
    assert!(chi2(&bins) < 43.8, "{bins:?}");
}
