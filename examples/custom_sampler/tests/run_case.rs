//! The plugins of this crate are found by name from a case file.

use dusty_custom_sampler as _;
use std::path::Path;

#[test]
fn the_plugins_are_registered_beside_the_built_in_ones() {
    dusty::init();
    use dusty::registry::{Kind, names};
    assert!(names(Kind::NormalSampler).contains(&"cosine_power"));
    assert!(names(Kind::NormalSampler).contains(&"bird"));
    assert!(names(Kind::RestitutionLaw).contains(&"exponential_decay"));
    dusty::registry::check().unwrap();
}

#[test]
fn a_case_file_runs_with_both_plugins_by_name() {
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/box_custom.toml");
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("box_custom");
    let opts = dusty::runner::RunOptions {
        out: Some(out.clone()),
        seed: None,
    };
    let report = dusty::run(&case, &opts).unwrap();
    let s = &report.summary;
    let collisions = s["pair_collisions"].as_u64().unwrap();
    assert!(collisions > 10_000, "{collisions}");
    // e between 0.3 and 0.9: energy is lost, by what the model reports
    let e0 = s["kinetic_energy_initial"].as_f64().unwrap();
    let e1 = s["kinetic_energy_final"].as_f64().unwrap();
    let lost = s["dissipated_pairs"].as_f64().unwrap();
    assert!(e1 < 0.9 * e0);
    assert!((e0 - e1 - lost).abs() < 1e-9 * e0);
    // the angle histogram lies between isotropic (mean 57.3 deg) and bird (45 deg):
    // for density cos^0.5 chi of cos chi, the mean angle is int acos(u) 1.5 u^0.5 du = 50.08 deg (derived, by quadrature)
    let text = std::fs::read_to_string(out.join("collision_angles.csv")).unwrap();
    let mean: f64 = text
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            0.5 * (f[0] + f[1]) * f[3]
        })
        .sum();
    assert!((mean - 50.08).abs() < 1.0, "mean angle {mean}");
    // the resolved case names the plugins
    let resolved = std::fs::read_to_string(out.join("case.toml")).unwrap();
    assert!(resolved.contains("type = \"cosine_power\""));
    assert!(resolved.contains("type = \"exponential_decay\""));
}

#[test]
fn a_bad_parameter_of_a_custom_plugin_is_a_located_error() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/box_custom.toml"),
    )
    .unwrap()
    .replace("e_min = 0.3", "e_min = 0.95");
    let path = dir.join("bad_custom.toml");
    std::fs::write(&path, text).unwrap();
    let e = dusty::check(&path).unwrap_err().to_string();
    assert!(e.contains("must lie in [0, 0.9], got 0.95"), "{e}");
    assert!(e.contains("collisions.model.restitution.e_min"), "{e}");
}
