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
    assert_eq!(names(Kind::CrossSection), ["hard_sphere", "power_law"]);
    dusty::registry::check().unwrap();
}

#[test]
fn a_case_file_runs_with_both_plugins_by_name() {
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/box_custom.toml");
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("box_custom");
    // the folder of an earlier build's run (whose resolved case may differ) goes first
    let _ = std::fs::remove_dir_all(&out);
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

/// The case of this crate, elastic, with the `bird` sampler and the given cross-section,
/// `steps` steps of 0.1 us; its summary.
fn with_cross_section(name: &str, cross_section: &str, steps: u32) -> serde_json::Value {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/box_custom.toml"),
    )
    .unwrap()
    .replace("steps = 200", &format!("steps = {steps}"))
    .replace(
        r#"sampler = { type = "cosine_power", power = 0.5 }"#,
        &format!("sampler = {{ type = \"bird\" }}\n{cross_section}"),
    )
    .replace(
        r#"restitution = { type = "exponential_decay", e0 = 0.9, e_min = 0.3, v0 = "50 m/s" }"#,
        "restitution = 1.0",
    );
    let case = dir.join("case.toml");
    std::fs::write(&case, text).unwrap();
    let opts = dusty::runner::RunOptions {
        out: Some(dir.join("out")),
        seed: None,
    };
    dusty::run(&case, &opts).unwrap().summary
}

/// nu = 0 is the hard sphere: the same collisions, bit for bit.
#[test]
fn power_law_with_nu_zero_is_the_hard_sphere_bit_for_bit() {
    let hs = with_cross_section("cs_hard", "", 40);
    let pl = with_cross_section(
        "cs_nu0",
        r#"cross_section = { type = "power_law", nu = 0.0, speed = "100 m/s" }"#,
        40,
    );
    assert!(hs["pair_collisions"].as_u64().unwrap() > 1000);
    for key in ["pair_collisions", "kinetic_energy_final", "momentum_final"] {
        assert_eq!(hs[key], pl[key], "{key}");
    }
}

/// nu = 1/2 makes sigma g = pi d^2 g_ref for every pair: with g_ref = 200 m/s, twice the
/// particles' 100 m/s, against the hard sphere's pi d^2 <g> with <g> = 4 v / 3 for equal
/// speeds in isotropic directions, 3/2 times the collisions while the gas has not yet
/// relaxed (30 steps: about 0.4 collisions a particle, 2000 a run; the ratio's noise is
/// about 3 %).
#[test]
fn power_law_with_nu_one_half_collides_at_its_constant_rate() {
    let count = |s: &serde_json::Value| s["pair_collisions"].as_u64().unwrap() as f64;
    let hs = count(&with_cross_section("cs_hard30", "", 30));
    let pl = count(&with_cross_section(
        "cs_nu_half",
        r#"cross_section = { type = "power_law", nu = 0.5, speed = "200 m/s" }"#,
        30,
    ));
    assert!(hs > 1000.0, "{hs}");
    let ratio = pl / hs;
    assert!((ratio - 1.5).abs() < 0.12, "ratio {ratio} ({pl} / {hs})");
}

#[test]
fn a_cross_section_outside_its_range_is_a_located_error() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/box_custom.toml"),
    )
    .unwrap()
    .replace(
        "cell_size",
        "cross_section = { type = \"power_law\", nu = 0.7, speed = \"1 m/s\" }\ncell_size",
    );
    let path = dir.join("bad_cross_section.toml");
    std::fs::write(&path, text).unwrap();
    let e = dusty::check(&path).unwrap_err().to_string();
    assert!(e.contains("must lie in [0, 0.5], got 0.7"), "{e}");
    assert!(e.contains("collisions.cross_section.nu"), "{e}");
}
