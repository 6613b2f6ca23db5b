//! The `euler_hll` gas field: solved once, cached by its inputs, loaded after; a run that
//! does not converge is a clear error. (The solver's physics is tested in
//! `plugins/src/gas/euler`: Sod against the exact Riemann solution; pitot pressure and
//! Billig's standoff at M = 3, 6 and 10.)

mod common;
use common::{dusty_out, scratch, write_case};

fn case(cells: u32, iterations: u32) -> String {
    format!(
        r#"
[run]
dt = "0.1 us"
steps = 5

[domain]
type = "box"
min = ["-4 cm", "-4 cm", "-4 cm"]
max = ["2 cm", "4 cm", "4 cm"]
faces = {{ x_min = "inflow", x_max = "outflow", y = "outflow", z = "outflow" }}

[particles]
material = {{ density = "3987 kg/m3", heat_capacity = "753 J/(kg K)" }}
diameter = "10 um"
inflow = {{ volume_fraction = 1e-4 }}

[gas]
type = "euler_hll"
altitude = "10 km"
mach = 6.0
radius = "3 cm"
cells = [{cells}, {cells}]
max_iterations = {iterations}

[collisions]
type = "none"
factor = 10000

[obstacle]
type = "sphere"
radius = "3 cm"
wall = {{ type = "restitution", normal = 0.5, tangential = 1.0 }}
"#
    )
}

fn caches(dir: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir.join(".dusty_cache"))
        .map(|it| {
            it.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn the_field_is_solved_once_cached_by_its_inputs_and_loaded_after() {
    let dir = scratch("euler_cache");
    let _ = std::fs::remove_dir_all(dir.join(".dusty_cache"));
    let path = write_case(&dir, "case.toml", &case(40, 20_000));
    let p = path.to_str().unwrap();
    // `dusty check` never solves
    assert!(dusty_out(&["check", p]).status.success());
    assert!(caches(&dir).is_empty());
    let out = dir.join("out");
    let first = dusty_out(&["run", p, "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&first.stderr);
    assert!(first.status.success(), "{err}");
    assert!(err.contains("euler_hll: converged in"), "{err}");
    let files = caches(&dir);
    assert_eq!(files.len(), 2, "{files:?}"); // the CSV and its VTK twin
    assert!(files[0].ends_with(".csv") && files[1].ends_with(".vtk"));
    // the second run loads it: no solving
    let second = dusty_out(&["run", p, "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(
        second.status.success() && !err.contains("converged"),
        "{err}"
    );
    assert_eq!(caches(&dir), files);
    // the cached field is the grid field: free stream upstream, the shock layer at the nose
    let mut sim = common::simulation(&path, &out);
    let gas = sim.scene.gas.as_ref().unwrap();
    let mut st = [dusty::plugin::GasState::default(); 2];
    gas.sample(
        &[
            dusty::Vec3::new(-0.045, 0.0, 0.0),
            dusty::Vec3::new(-0.0305, 0.0, 0.0),
        ],
        &mut st,
    );
    assert!((st[0].density / 0.41351 - 1.0).abs() < 2e-3, "{:?}", st[0]);
    assert!(
        st[1].density > 4.0 * 0.41351 && st[1].velocity.x < 400.0,
        "{:?}",
        st[1]
    );
    sim.step().unwrap();
    // other inputs, another cache
    let path2 = write_case(&dir, "case2.toml", &case(32, 20_000));
    let third = dusty_out(&[
        "run",
        path2.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(third.status.success());
    assert_eq!(caches(&dir).len(), 4);
}

#[test]
fn a_flow_that_does_not_converge_is_an_error_with_the_remedy() {
    let dir = scratch("euler_no_convergence");
    let _ = std::fs::remove_dir_all(dir.join(".dusty_cache"));
    let path = write_case(&dir, "case.toml", &case(40, 30));
    let out = dusty_out(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("did not converge") && err.contains("raise max_iterations"),
        "{err}"
    );
    assert!(err.contains("gas.max_iterations"), "{err}");
    assert!(caches(&dir).is_empty());
}
