//! The `sector` domain (a wedge about the x axis with rotationally periodic sides): the
//! ballistic impact statistics of the whole sphere from a 30 degree wedge, DSMC at the
//! kinetic-theory frequency in a wedge whose side cells it cuts, and the clear refusal of
//! DEM there.

mod common;
use common::{scratch, simulation, write_case};
use std::f64::consts::PI;

/// Ballistic particles on the sphere, as `sphere.rs`'s box test, in a wedge of 30 deg:
/// the inflow face is the circular sector Phi / 2 R^2, the surface bands hold Phi / 2 pi of
/// their area, and the normalised statistics must be the analytic ones of the whole
/// body: intensity (cos t1 + cos t2) / 2 and normal velocity
/// (2/3) (c1^3 - c2^3) / (c1^2 - c2^2), within 4 standard errors.
#[test]
fn a_wedge_gives_the_ballistic_impact_statistics_of_the_whole_sphere() {
    let text = r#"
[run]
dt = "0.1 us"
steps = 420

[domain]
type = "sector"
angle = "30 deg"
x = ["-4 cm", "2 cm"]
radius = "4 cm"
faces = { x_min = "inflow", x_max = "outflow", outer = "outflow" }

[particles]
material = { density = "3987 kg/m3", heat_capacity = "753 J/(kg K)" }
diameter = "10 um"
inflow = { volume_fraction = 1e-4 }

[gas]
type = "uniform"
altitude = "10 km"
velocity = ["1796.8 m/s", 0, 0]

[collisions]
type = "none"
factor = 30

[obstacle]
type = "sphere"
radius = "3 cm"
wall = { type = "restitution", normal = 0.5, tangential = 1.0 }

[output]
every = 420

[[diagnostics]]
type = "surface"
start = "24 us"
bands = 9
"#;
    let dir = scratch("sector_ballistic");
    let path = write_case(&dir, "case.toml", text);
    let out = dir.join("out");
    common::run_case(&path, &out);
    // the run's surface figures (the paper's figures 5 to 7)
    let figures = dusty::plot::plot(&out).unwrap();
    for name in [
        "surface_intensity",
        "surface_normal_velocity",
        "surface_energy_flux",
    ] {
        assert!(figures.contains(&out.join(format!("{name}.png"))), "{name}");
    }
    let svg = std::fs::read_to_string(out.join("surface_intensity.svg")).unwrap();
    assert!(svg.contains("Impact intensity") && svg.contains("polar angle"));
    let csv = std::fs::read_to_string(out.join("surface.csv")).unwrap();
    for line in csv.lines().skip(1) {
        let f: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let (t1, t2) = (f[0].to_radians(), f[1].to_radians());
        let (c1, c2) = (t1.cos(), t2.cos());
        // the wedge's part of the band: 2 pi R^2 (c1 - c2) / 12
        let area = 2.0 * PI * 0.03f64.powi(2) * (c1 - c2) / 12.0;
        assert!((f[2] / area - 1.0).abs() < 1e-3, "area {line}: want {area}");
        let count = f[3];
        let intensity = 0.5 * (c1 + c2);
        let vn = 2.0 / 3.0 * (c1.powi(3) - c2.powi(3)) / (c1 * c1 - c2 * c2);
        assert!(count > 500.0, "{line}");
        let tol = 4.0 / count.sqrt();
        assert!(
            (f[4] / intensity - 1.0).abs() < tol,
            "intensity {line}: want {intensity}"
        );
        let tol_vn = 4.0 * (c1 - c2) / (12.0 * count).sqrt() + 1e-9;
        assert!(
            (f[5] - vn).abs() < tol_vn,
            "normal velocity {line}: want {vn}"
        );
    }
}

/// DSMC in a 60 deg wedge, periodic in x, with a reflecting outer cylinder, filled with
/// equal-speed particles: the collision frequency per particle must be kinetic theory's
/// nu = n pi d^2 (4/3) v at n = N / (Phi / 2 R^2 L). Cells of 1 mm tile the wedge's
/// bounding box and the side planes cut many: taken whole they would dilute those
/// cells, and the rate came out 16 % low (with their wedge part: -1.7 %, and -0.3 to
/// -1.2 % with five other seeds; the tolerance is 3 %). Every particle stays in the
/// wedge, and elastic collisions, rotations and reflections keep the energy.
#[test]
fn dsmc_in_a_wedge_collides_at_the_kinetic_theory_rate() {
    let (d, v, phi, len, radius, angle): (f64, f64, f64, f64, f64, f64) =
        (1e-5, 100.0, 1e-3, 3e-3, 6e-3, PI / 3.0);
    let n = phi * 6.0 / (PI * d * d * d);
    let nu = n * PI * d * d * 4.0 * v / 3.0;
    let dt = 0.5 * d / v;
    let steps = (0.25 / nu / dt).round() as u64;
    let text = format!(
        r#"
[run]
dt = {dt:e}
steps = {steps}
seed = 1

[domain]
type = "sector"
angle = "60 deg"
x = [0, {len:e}]
radius = {radius:e}
faces = {{ x_min = "periodic", x_max = "periodic", outer = "reflect" }}

[particles]
material = {{ density = 3987.0, heat_capacity = 753.0 }}
diameter = {d:e}
fill = {{ volume_fraction = {phi:e}, speed = {v:e} }}

[collisions]
type = "dsmc_ntc"
sampler = {{ type = "bird" }}
cell_size = 1e-3
model = {{ type = "hard_sphere", restitution = 1.0 }}

[output]
every = {steps}
"#
    );
    let dir = scratch("sector_dsmc");
    let path = write_case(&dir, "case.toml", &text);
    let mut sim = simulation(&path, &dir.join("out"));
    let energy = |s: &dusty::sim::Simulation| {
        s.particles
            .vel
            .iter()
            .map(|u| u.norm_squared())
            .sum::<f64>()
    };
    let e0 = energy(&sim);
    let count = sim.particles.len();
    while !sim.done() {
        sim.step().unwrap();
    }
    assert_eq!(sim.particles.len(), count);
    for p in &sim.particles.pos {
        let r = p[1].hypot(p[2]);
        assert!(
            r < radius && p[2].atan2(p[1]).abs() <= 0.5 * angle + 1e-12,
            "{p:?}"
        );
        assert!((0.0..len).contains(&p[0]));
    }
    assert!((energy(&sim) / e0 - 1.0).abs() < 1e-10);
    let t = steps as f64 * dt;
    let c = sim.counts.pair_collisions;
    let n_real = count as f64 * sim.particles.weight;
    let volume = 0.5 * angle * radius * radius * len;
    let measured = 2.0 * c as f64 * sim.particles.weight / n_real / t;
    let theory = n_real / volume * PI * d * d * 4.0 * v / 3.0;
    println!(
        "{count} particles, {c} collisions: {measured:.1} /s against {theory:.1} /s ({:+.2} %)",
        100.0 * (measured / theory - 1.0)
    );
    assert!(c > 5000);
    assert!(
        (measured / theory - 1.0).abs() < 0.03,
        "{measured} vs {theory}"
    );
}

#[test]
fn dem_in_a_wedge_is_refused_with_the_reason() {
    let text = r#"
[run]
dt = 1e-6
steps = 2

[domain]
type = "sector"
angle = "30 deg"
x = [0, 0.01]
radius = 0.01
faces = { x_min = "periodic", x_max = "periodic", outer = "reflect" }

[particles]
material = { density = 3987.0, heat_capacity = 753.0 }
diameter = 1e-5
fill = { volume_fraction = 1e-4, speed = 10.0 }

[collisions]
type = "dem_exact"
model = { type = "hard_sphere", restitution = 1.0 }
"#;
    let dir = scratch("sector_dem");
    let path = write_case(&dir, "case.toml", text);
    let out = common::dusty_out(&["check", path.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("sector") && err.contains("collisions"),
        "{err}"
    );
}
