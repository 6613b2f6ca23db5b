//! The plugin registry: the exact set of names per kind, typetag twins of every record,
//! and the unknown-name message.

use dusty::plugin::*;
use dusty::registry::{Kind, Plugin, check, names, plugins, unknown_message};

#[test]
fn exact_plugin_names_per_kind() {
    dusty::init();
    let expected: &[(Kind, &[&str])] = &[
        (Kind::Domain, &["box", "periodic_box", "sector"]),
        (
            Kind::GasField,
            &["none", "euler_hll", "grid", "shock_layer", "uniform"],
        ),
        (Kind::DragLaw, &["henderson", "loth", "stokes"]),
        (Kind::HeatLaw, &["kavanau", "ranz_marshall"]),
        (Kind::Integrator, &["exponential"]),
        (
            Kind::CollisionDetector,
            &["none", "dem_exact", "dem_probe", "dsmc_ntc", "trajectories"],
        ),
        (Kind::NormalSampler, &["bird", "centers", "isotropic"]),
        (Kind::CrossSection, &["hard_sphere"]),
        (Kind::CollisionModel, &["hard_sphere"]),
        (Kind::RestitutionLaw, &["constant", "thornton"]),
        (
            Kind::Obstacle,
            &["compound", "cone", "cuboid", "cylinder", "mesh", "sphere"],
        ),
        (Kind::WallModel, &["hard_sphere_wall", "restitution"]),
        (
            Kind::Diagnostic,
            &[
                "collision_angles",
                "concentration",
                "energy",
                "surface",
                "vtk",
            ],
        ),
    ];
    for (kind, want) in expected {
        assert_eq!(&names(*kind), want, "{kind}");
    }
    assert_eq!(
        plugins().len(),
        expected.iter().map(|(_, n)| n.len()).sum::<usize>()
    );
}

#[test]
fn no_name_is_registered_twice() {
    dusty::init();
    check().unwrap();
}

/// Deserializes `type = name` as the config of `kind`; Err(message) if that fails.
fn by_name(kind: Kind, name: &str) -> Result<(), String> {
    fn go<T: ?Sized + dusty::registry::PluginConfig>(name: &str) -> Result<(), String>
    where
        for<'de> Box<T>: dusty::serde::Deserialize<'de>,
    {
        Plugin::<T>::default_named(name).map(|_| ())
    }
    match kind {
        Kind::Domain => go::<dyn DomainConfig>(name),
        Kind::GasField => go::<dyn GasFieldConfig>(name),
        Kind::DragLaw => go::<dyn DragLawConfig>(name),
        Kind::HeatLaw => go::<dyn HeatLawConfig>(name),
        Kind::Integrator => go::<dyn IntegratorConfig>(name),
        Kind::CollisionDetector => go::<dyn CollisionDetectorConfig>(name),
        Kind::NormalSampler => go::<dyn NormalSamplerConfig>(name),
        Kind::CrossSection => go::<dyn CrossSectionConfig>(name),
        Kind::CollisionModel => go::<dyn CollisionModelConfig>(name),
        Kind::RestitutionLaw => go::<dyn RestitutionLawConfig>(name),
        Kind::Obstacle => go::<dyn ObstacleConfig>(name),
        Kind::WallModel => go::<dyn WallModelConfig>(name),
        Kind::Diagnostic => go::<dyn DiagnosticConfig>(name),
    }
}

#[test]
fn every_record_has_its_typetag_config() {
    dusty::init();
    for p in plugins() {
        // A plugin with required parameters fails on a missing key, never on its name.
        if let Err(e) = by_name(p.kind, p.name) {
            assert!(
                e.starts_with("missing key"),
                "{} `{}` (from {}): {e}",
                p.kind,
                p.name,
                p.module
            );
        }
    }
}

#[test]
fn unknown_name_names_the_kind_the_nearest_and_the_known() {
    dusty::init();
    assert_eq!(
        unknown_message(Kind::GasField, "unifrom"),
        "unknown gas field `unifrom`; did you mean `uniform`? known: none, euler_hll, grid, shock_layer, uniform"
    );
    assert_eq!(
        unknown_message(Kind::Domain, "sphere"),
        "unknown domain `sphere`; known: box, periodic_box, sector"
    );
    let e = by_name(Kind::Integrator, "exponentail").unwrap_err();
    assert!(e.contains("did you mean `exponential`?"), "{e}");
}

#[test]
fn the_cli_lists_plugins_by_kind() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dusty"))
        .arg("plugins")
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let pos = |s: &str| {
        text.find(s)
            .unwrap_or_else(|| panic!("`{s}` missing in\n{text}"))
    };
    assert!(pos("domain:") < pos("periodic_box"));
    assert!(pos("gas field:") < pos("uniform"));
    assert!(pos("collision detector:") < pos("diagnostic:"));
    assert!(text.contains("stokes"));
}
