//! A name registered twice for one kind is an error at start-up, naming both modules.
//! (Its own test binary: the duplicate must not leak into the other tests.)

dusty::register_plugin!(
    GasField,
    "uniform",
    "a second `uniform`, registered on purpose"
);

#[test]
fn a_duplicate_name_is_an_error_naming_both_registrations() {
    dusty::init();
    let e = dusty::registry::check().unwrap_err();
    assert!(
        e.contains("the gas field name `uniform` is registered twice"),
        "{e}"
    );
    assert!(e.contains("registry_duplicate"), "{e}");
    assert!(e.contains("dusty_plugins::gas"), "{e}");
}
