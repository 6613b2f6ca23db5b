//! The input corpus: every good file passes `dusty check`; every bad file fails with
//! exit code 2 and the message written in it as `# expect:` lines, never a panic.

mod common;
use common::{dusty_out, root};

fn toml_files(dir: &str) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(root(dir))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .map(|n| format!("{dir}/{n}"))
        .collect();
    v.sort();
    v
}

#[test]
fn good_inputs_and_every_case_pass_check() {
    let mut files = toml_files("tests/inputs/good");
    files.extend(toml_files("cases"));
    // the stress scenes, but those whose point is to be refused (tests/stress.rs): at
    // load, or in their first step, which check tries too
    let stops = ["inside_obstacle.toml", "huge_dt.toml", "huge_probe.toml"];
    files.extend(
        toml_files("cases/stress")
            .into_iter()
            .filter(|f| !stops.iter().any(|s| f.ends_with(s))),
    );
    for (f, words) in [
        ("cases/stress/huge_dt.toml", "shorten dt below"),
        ("cases/stress/huge_probe.toml", "lower the factor below"),
    ] {
        let out = dusty_out(&["check", f]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{f}: {err}");
        assert!(
            err.contains("the run would stop in its first step") && err.contains(words),
            "{f}: {err}"
        );
    }
    let out = dusty_out(&["check", "cases/stress/inside_obstacle.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("starts inside the obstacle"));
    assert!(files.len() >= 6, "{files:?}");
    for f in files {
        let out = dusty_out(&["check", &f]);
        // a sweep whose reference is read `from` finished runs (hours of full-scale DEM)
        // checks when they are there, and says which run to make when they are not
        let text = std::fs::read_to_string(root(&f)).unwrap();
        if text.contains("\nfrom = ") && !out.status.success() {
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(
                err.contains("run the reference first (`dusty run")
                    && err.contains("reference.from["),
                "{f}: {err}"
            );
            continue;
        }
        assert!(
            out.status.success(),
            "{f}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(String::from_utf8_lossy(&out.stdout).contains("valid"));
    }
}

#[test]
fn bad_inputs_fail_with_the_expected_message_and_exit_code_2() {
    let files = toml_files("tests/inputs/bad");
    assert!(files.len() >= 12, "only {} bad inputs", files.len());
    for f in files {
        let text = std::fs::read_to_string(root(&f)).unwrap();
        let expect: Vec<&str> = text
            .lines()
            .filter_map(|l| l.strip_prefix("# expect:"))
            .map(str::trim)
            .collect();
        assert!(!expect.is_empty(), "{f} has no `# expect:` line");
        let out = dusty_out(&["check", &f]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{f}: exit code; stderr: {err}");
        assert!(!err.contains("panicked"), "{f} panicked: {err}");
        for e in expect {
            assert!(err.contains(e), "{f}:\n expected: {e}\n got:      {err}");
        }
    }
}

#[test]
fn run_of_a_bad_input_fails_the_same_way() {
    let out = dusty_out(&["run", "tests/inputs/bad/unknown_plugin.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("did you mean `uniform`?"));
}

#[test]
fn a_missing_case_file_is_a_clear_error() {
    let out = dusty_out(&["check", "cases/no_such_case.toml"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cannot read the case file"), "{err}");
    assert!(err.contains("no_such_case.toml"), "{err}");
}

/// An output folder that cannot be made (its parent is a file) stops the run before its
/// first step with exit code 1, naming the folder and what was being done.
#[test]
fn an_output_folder_that_cannot_be_made_is_a_clear_error() {
    let dir = common::scratch("unwritable_out");
    let blocker = dir.join("a_file");
    std::fs::write(&blocker, "not a folder").unwrap();
    let out_dir = blocker.join("out");
    let out = dusty_out(&[
        "run",
        "tests/inputs/good/minimal.toml",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    let want = format!("cannot create the output folder {}", out_dir.display());
    assert!(err.contains(&want), "{err}");
    assert_eq!(std::fs::read_to_string(&blocker).unwrap(), "not a folder");
}

#[test]
fn units_resolve_to_plain_si() {
    let p = dusty::check(&root("tests/inputs/good/units.toml")).unwrap();
    let t = &p.resolved_toml;
    for line in [
        "dt = 0.0000001",
        "diameter = 0.00001",
        "density = 3987.0",
        "heat_capacity = 753.0",
        "melting_point = 2345.0",
        "temperature = 298.15",
        "volume_fraction = 0.001",
        "speed = 100.0",
        "size = [0.001, 0.001, 0.001]",
        "origin = [-0.0005, -0.0005, -0.0005]",
    ] {
        assert!(t.contains(line), "missing `{line}` in\n{t}");
    }
    assert!(!t.contains(" um") && !t.contains("mm"), "{t}");
}

/// An obstacle wholly outside the domain is a warning naming both boxes and what to move.
#[test]
fn an_obstacle_outside_the_domain_is_a_warning() {
    let dir = common::scratch("obstacle_outside");
    let text = std::fs::read_to_string(root("cases/sphere_m6_collisionless.toml"))
        .unwrap()
        .replace("center = [0, 0, 0]", "center = [1, 0, 0]");
    let path = common::write_case(&dir, "case.toml", &text);
    let out = dusty_out(&["check", path.to_str().unwrap()]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("warning: the obstacle's box, from (9.7e-1, -3e-2, -3e-2) to (1.03e0, 3e-2, 3e-2) m, lies wholly outside the domain's"),
        "{err}"
    );
    assert!(err.contains("move its `center` into the domain"), "{err}");
}

/// Allowed but probably not meant: a step that crosses many DSMC cells or spans many
/// drag relaxation times is a warning with the step to take, not an error; the
/// ready-made cases give none.
#[test]
fn a_step_too_long_for_the_cells_or_the_drag_is_a_warning_with_the_step_to_take() {
    let out = dusty_out(&["check", "cases/stress/stiff_drag.toml"]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("warning: the step of 4e-2 s spans 1.043e4 Stokes relaxation times"),
        "{err}"
    );
    assert!(err.contains("take dt <= 3.834e-6 s"), "{err}");
    assert!(
        err.contains("crosses 48000.000 collision cells of 2.5000e-4 m"),
        "{err}"
    );
    for f in [
        "cases/sphere_m6.toml",
        "cases/sphere_m6_dsmc_bird.toml",
        "cases/box_dsmc_bird.toml",
    ] {
        let out = dusty_out(&["check", f]);
        assert!(
            !String::from_utf8_lossy(&out.stderr).contains("warning"),
            "{f}"
        );
    }
}
