//! The sampling window of the sphere scene: when the flow of reflected particles has
//! settled (docs/theory.md section 10), derived from the flight of single particles in the
//! scene's gas, and checked against every ready-made sphere case.

mod common;
use common::*;

/// Collects the wall hits of every step (a diagnostic that only asks for them).
#[derive(Debug, Default)]
struct Hits;

impl dusty::plugin::Diagnostic for Hits {
    fn needs(&self) -> dusty::plugin::Needs {
        dusty::plugin::Needs {
            wall_events: true,
            ..Default::default()
        }
    }
    fn record(&mut self, _: &dusty::plugin::Frame<'_>) {}
    fn write(&self, _: &dusty::output::OutputDir) -> std::io::Result<()> {
        Ok(())
    }
}

/// The wall-hit times (s) of single particles entering the sphere scene (shock layer,
/// Henderson drag, walls of normal restitution 0.5) at the inflow face x = -4 cm, at the
/// free-stream velocity, at distance `r` (m) from the axis, one list per particle; and
/// the time each left the domain (NaN if still in it after 400 us).
fn flights(radii: &[f64]) -> (Vec<Vec<f64>>, Vec<f64>) {
    let dir = scratch(&format!("return_time_{}", radii.len()));
    let mut csv = String::from("x,y,z,vx,vy,vz\n");
    for r in radii {
        csv += &format!("-0.03999,{r},0,1796.8,0,0\n");
    }
    std::fs::write(dir.join("particles.csv"), csv).unwrap();
    let case = format!(
        r#"
[run]
dt = "0.1 us"
steps = 4000

[domain]
type = "box"
min = ["-4 cm", "-4 cm", "-4 cm"]
max = ["2 cm", "4 cm", "4 cm"]
faces = {{ x_min = "outflow", x_max = "outflow", y = "outflow", z = "outflow" }}

[particles]
material = {{ density = "3987 kg/m3", heat_capacity = "753 J/(kg K)" }}
diameter = "10 um"
file = "particles.csv"
{SPHERE_SHOCK_LAYER}
[collisions]
type = "none"
{SPHERE_OBSTACLE}
"#
    );
    let path = write_case(&dir, "case.toml", &case);
    let mut scene = prepared(&path, &dir.join("out")).scene;
    scene.diagnostics.push(Box::new(Hits));
    let mut sim = dusty::sim::Simulation::new(scene).unwrap();
    let n = radii.len();
    let mut hits = vec![Vec::new(); n];
    let mut left = vec![f64::NAN; n];
    while !sim.done() && !sim.particles.is_empty() {
        sim.step().unwrap();
        for e in &sim.log().walls {
            hits[e.id as usize].push(e.time);
        }
        let alive: std::collections::HashSet<u64> = sim.particles.id.iter().collect();
        for (k, l) in left.iter_mut().enumerate() {
            if l.is_nan() && !alive.contains(&(k as u64)) {
                *l = sim.time();
            }
        }
    }
    (hits, left)
}

/// A particle on the axis reaches the nose after t1 = 5.8 us, is reflected (e = 0.5),
/// turns round in the shock layer and hits again after the return time tau = 51.5 us;
/// those reflected off the axis up to 4 mm return too (a little later) and leave after
/// their second hit, within about another tau (at 106-136 us for 2-4 mm). The flow of
/// reflected particles has settled from t1 + 2 tau = 108.8 us: every ready-made sphere
/// case samples from there (110 us) over a window of at least 60 us.
#[test]
fn every_sphere_case_samples_after_the_reflected_particles_have_settled() {
    let radii: Vec<f64> = (0..8).map(|k| k as f64 * 1e-3).collect();
    let (hits, left) = flights(&radii);
    let t1 = hits[0][0];
    let tau = hits[0][1] - t1;
    println!(
        "first hit on the axis at {:.2} us, again {:.2} us later",
        t1 * 1e6,
        tau * 1e6
    );
    for (k, h) in hits.iter().enumerate() {
        println!(
            "r = {} mm: hits at {:?} us, leaves at {:.1} us",
            k,
            h.iter()
                .map(|t| (t * 1e7).round() / 10.0)
                .collect::<Vec<_>>(),
            left[k] * 1e6
        );
    }
    assert!((t1 * 1e6 - 5.8).abs() < 0.1, "{t1}");
    assert!((tau * 1e6 - 51.5).abs() < 1.0, "{tau}");
    // off the axis up to 4 mm: one return, no later than 1.2 tau after the first hit;
    // from 2 mm on they have left by t1 + 2.6 tau
    for k in 1..=4 {
        assert_eq!(hits[k].len(), 2, "r = {k} mm: {:?}", hits[k]);
        assert!(hits[k][1] - hits[k][0] < 1.2 * tau, "r = {k} mm");
        if k >= 2 {
            assert!(left[k] < t1 + 2.6 * tau, "r = {k} mm leaves at {}", left[k]);
        }
    }
    // beyond 5 mm no return
    for (k, h) in hits.iter().enumerate().skip(5) {
        assert_eq!(h.len(), 1, "r = {k} mm: {h:?}");
    }
    let settled = t1 + 2.0 * tau;
    let mut checked = 0;
    for entry in std::fs::read_dir(root("cases")).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        if !name.starts_with("sphere_m6") || !name.ends_with(".toml") {
            continue;
        }
        let prepared = dusty::check(&path).unwrap();
        let case: toml::Value = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        if case["collisions"]["type"].as_str() == Some("trajectories") {
            continue;
        }
        let end = prepared.scene.dt * prepared.scene.steps as f64;
        for d in case["diagnostics"].as_array().unwrap() {
            let Some(start) = d.get("start") else {
                continue;
            };
            let start: f64 = start
                .as_str()
                .unwrap()
                .trim_end_matches(" us")
                .parse()
                .unwrap();
            let start = start * 1e-6;
            assert!(
                start >= settled,
                "{name}: {} starts at {start} s",
                d["type"]
            );
            assert!(
                end - start >= 60e-6,
                "{name}: a window of {} s",
                end - start
            );
            checked += 1;
        }
    }
    assert!(checked >= 16, "{checked} windows checked");
}
