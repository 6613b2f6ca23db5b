//! The `sector` domain (a wedge about the x axis with rotationally periodic sides): the
//! ballistic impact statistics of the whole sphere from a 30 degree wedge, DSMC at the
//! kinetic-theory frequency in a wedge whose side cells it cuts, and the DEM there
//! (rotated images across the side planes): against a brute-force reference over the
//! rotated images, its conservation laws for e = 1, its kinetic-theory rate and its
//! thread independence.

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

/// A wedge of `angle_deg` about the x axis, `x = [0, len]`, of outer `radius` (m), periodic
/// along x and reflecting outside, filled at volume fraction `phi` with spheres of diameter
/// `d` (m) at speed `v` (m/s) in isotropic directions; `steps` steps of `dt` (s), one
/// output at the end; `collisions` the body of its `[collisions]` table.
fn wedge_case(
    angle_deg: f64,
    (dt, steps): (f64, u64),
    (d, phi, v): (f64, f64, f64),
    (len, radius): (f64, f64),
    collisions: &str,
) -> String {
    format!(
        r#"
[run]
dt = {dt:e}
steps = {steps}
seed = 1

[domain]
type = "sector"
angle = "{angle_deg} deg"
x = [0, {len:e}]
radius = {radius:e}
faces = {{ x_min = "periodic", x_max = "periodic", outer = "reflect" }}

[particles]
material = {{ density = 3987.0, heat_capacity = 753.0 }}
diameter = {d:e}
fill = {{ volume_fraction = {phi:e}, speed = {v:e} }}

[collisions]
{collisions}

[output]
every = {steps}
"#
    )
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
    let text = wedge_case(
        60.0,
        (dt, steps),
        (d, phi, v),
        (len, radius),
        "type = \"dsmc_ntc\"\nsampler = { type = \"bird\" }\ncell_size = 1e-3\nmodel = { type = \"hard_sphere\", restitution = 1.0 }",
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

/// Pair collisions of the step, as (time, smaller id, larger id).
#[derive(Debug, Default)]
struct Pairs(std::sync::Arc<std::sync::Mutex<Vec<(f64, u64, u64)>>>);

impl dusty::plugin::Diagnostic for Pairs {
    fn needs(&self) -> dusty::plugin::Needs {
        dusty::plugin::Needs {
            pair_events: true,
            ..Default::default()
        }
    }
    fn record(&mut self, f: &dusty::plugin::Frame<'_>) {
        let mut v = self.0.lock().unwrap();
        for e in &f.log.pairs {
            v.push((e.time, e.id_i.min(e.id_j), e.id_i.max(e.id_j)));
        }
    }
    fn write(&self, _: &dusty::output::OutputDir) -> std::io::Result<()> {
        Ok(())
    }
}

/// A dense wedge of 30 degrees (x periodic over 0.2 mm, radius 1 mm; 400 particles of
/// 10 um, volume fraction about 7 %, at about 1 m/s, placed 0.05-0.25 mm from the axis) in
/// free flight, as a case file; its particle file is written beside it.
fn dense_wedge(dir: &std::path::Path, restitution: f64, steps: u64) -> std::path::PathBuf {
    let (angle, len, d) = (PI / 6.0, 2e-4, 1e-5);
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut u = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut placed: Vec<[f64; 3]> = Vec::new();
    let mut csv = String::from("x,y,z,vx,vy,vz\n");
    while placed.len() < 400 {
        let r = (2.5e-9 + u() * (6.25e-8 - 2.5e-9)).sqrt(); // uniform in area, 0.05-0.25 mm
        let phi = angle * (u() - 0.5);
        let x = [len * u(), r * phi.cos(), r * phi.sin()];
        // apart from every particle and its rotated images
        let far = placed.iter().all(|q| {
            [-angle, 0.0, angle].iter().all(|&a| {
                let q = rot(*q, a);
                let dx = (x[0] - q[0]) - len * ((x[0] - q[0]) / len).round();
                dx * dx + (x[1] - q[1]).powi(2) + (x[2] - q[2]).powi(2) > 1.2 * d * d
            })
        });
        if !far {
            continue;
        }
        placed.push(x);
        let v = [u() - 0.5, u() - 0.5, u() - 0.5].map(|c| 2.0 * c);
        csv += &format!(
            "{:e},{:e},{:e},{:e},{:e},{:e}\n",
            x[0], x[1], x[2], v[0], v[1], v[2]
        );
    }
    std::fs::write(dir.join("particles.csv"), csv).unwrap();
    let text = format!(
        r#"
[run]
dt = "5 us"
steps = {steps}

[domain]
type = "sector"
angle = "30 deg"
x = [0, "0.2 mm"]
radius = "1 mm"
faces = {{ x_min = "periodic", x_max = "periodic", outer = "reflect" }}

[particles]
material = {{ density = "3987 kg/m3", heat_capacity = "753 J/(kg K)" }}
diameter = "10 um"
file = "particles.csv"

[collisions]
type = "dem_exact"
model = {{ type = "hard_sphere", restitution = {restitution} }}

[output]
every = {steps}
"#
    );
    write_case(dir, "case.toml", &text)
}

/// `v` rotated about x by `a`.
fn rot(v: [f64; 3], a: f64) -> [f64; 3] {
    let (s, c) = a.sin_cos();
    [v[0], c * v[1] - s * v[2], s * v[1] + c * v[2]]
}

/// The brute-force reference of a periodic wedge (angle `angle`, x period `len`) in free
/// flight: each step, every pair and every relation (a, R^k b) for k = -1, 0, 1 (the
/// rotations by -Phi, 0, +Phi, x by its minimum image) is solved for its next contact at
/// distance `d`; the earliest is taken, the pair collided (hard spheres of equal mass,
/// restitution `e`, no friction), and so on to the step's end, where the particles
/// outside are rotated back into the wedge and x is wrapped. A particle and its own
/// image are not a pair (as in the DEM: docs of its rotated images). Returns the
/// collisions (time, ids) with the number of those through a rotated image; the states
/// are left at the end.
#[allow(clippy::type_complexity)]
fn brute_force(
    pos: &mut [[f64; 3]],
    vel: &mut [[f64; 3]],
    (angle, len, d, e, dt, steps): (f64, f64, f64, f64, f64, u64),
) -> (Vec<(f64, u64, u64)>, usize) {
    let n = pos.len();
    let mut out = Vec::new();
    let mut across = 0;
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    for step in 0..steps {
        let (mut t, end) = (0.0, dt);
        loop {
            let mut best: Option<(f64, usize, usize, f64)> = None;
            for a in 0..n {
                for b in a + 1..n {
                    for k in [-1.0, 0.0, 1.0] {
                        let mut dx = sub(rot(pos[b], k * angle), pos[a]);
                        dx[0] -= len * (dx[0] / len).round();
                        let dv = sub(rot(vel[b], k * angle), vel[a]);
                        let bb = dot(dx, dv);
                        if bb >= 0.0 {
                            continue;
                        }
                        let (aa, c) = (dot(dv, dv), dot(dx, dx) - d * d);
                        let disc = bb * bb - aa * c;
                        if disc <= 0.0 {
                            continue;
                        }
                        let s = if c <= 0.0 {
                            0.0
                        } else {
                            c / (-bb + disc.sqrt())
                        };
                        if t + s <= end && best.is_none_or(|x| s < x.0) {
                            best = Some((s, a, b, k));
                        }
                    }
                }
            }
            let Some((s, a, b, k)) = best else { break };
            for (x, v) in pos.iter_mut().zip(vel.iter()) {
                for c in 0..3 {
                    x[c] += v[c] * s;
                }
            }
            t += s;
            let mut dx = sub(rot(pos[b], k * angle), pos[a]);
            dx[0] -= len * (dx[0] / len).round();
            let r = dot(dx, dx).sqrt();
            let nn = dx.map(|c| c / r);
            let vb = rot(vel[b], k * angle);
            let gn = dot(sub(vel[a], vb), nn);
            if gn > 0.0 {
                let j = 0.5 * (1.0 + e) * gn;
                for c in 0..3 {
                    vel[a][c] -= j * nn[c];
                }
                let vb2 = [vb[0] + j * nn[0], vb[1] + j * nn[1], vb[2] + j * nn[2]];
                vel[b] = rot(vb2, -k * angle);
            }
            out.push((step as f64 * dt + t, a as u64, b as u64));
            across += usize::from(k != 0.0);
        }
        for (x, v) in pos.iter_mut().zip(vel.iter_mut()) {
            for c in 0..3 {
                x[c] += v[c] * (end - t);
            }
            x[0] = x[0].rem_euclid(len);
            for _ in 0..16 {
                let phi = x[2].atan2(x[1]);
                if phi.abs() <= 0.5 * angle {
                    break;
                }
                let a = if phi > 0.0 { -angle } else { angle };
                *x = rot(*x, a);
                *v = rot(*v, a);
            }
        }
    }
    (out, across)
}

/// The DEM in a wedge (rotated images of the particles near a side plane) finds the same
/// collisions, in the same order, at the same times, as the brute-force reference over
/// every pair and rotated image, and ends with the same states: 400 particles, e = 0.5,
/// 20 steps, about a thousand collisions of which a tenth across the side planes.
#[test]
fn dem_in_a_wedge_finds_the_collisions_of_the_brute_force_reference_over_rotated_images() {
    let dir = scratch("sector_dem_reference");
    let path = dense_wedge(&dir, 0.5, 20);
    let mut scene = common::prepared(&path, &dir.join("out")).scene;
    let pairs = Pairs::default();
    let seen = pairs.0.clone();
    scene.diagnostics.push(Box::new(pairs));
    let mut sim = dusty::sim::Simulation::new(scene).unwrap();
    let mut pos: Vec<[f64; 3]> = sim
        .particles
        .pos
        .iter()
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    let mut vel: Vec<[f64; 3]> = sim
        .particles
        .vel
        .iter()
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    let (angle, len, d) = (PI / 6.0, 2e-4, 1e-5);
    while !sim.done() {
        sim.step().unwrap();
        // no particle outside the wedge at a step end
        for p in &sim.particles.pos {
            assert!(p[2].atan2(p[1]).abs() <= 0.5 * angle + 1e-12, "{p:?}");
            assert!(
                (0.0..len).contains(&p[0]) && p[1].hypot(p[2]) < 1e-3,
                "{p:?}"
            );
        }
    }
    let (want, across) = brute_force(&mut pos, &mut vel, (angle, len, d, 0.5, 5e-6, 20));
    let got = seen.lock().unwrap().clone();
    println!(
        "{} collisions (reference {}, {across} of them across a side plane)",
        got.len(),
        want.len()
    );
    assert!(want.len() > 500 && across > 50, "{} {across}", want.len());
    assert_eq!(got.len(), want.len());
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!((g.1, g.2), (w.1, w.2), "collision {k}: {g:?} vs {w:?}");
        // the two round differently, and the differences grow from collision to
        // collision (to about 1e-15 s after 700)
        assert!(
            (g.0 - w.0).abs() < 1e-9 * 5e-6,
            "collision {k}: {g:?} vs {w:?}"
        );
    }
    let ids: Vec<u64> = sim.particles.id.iter().collect();
    for (k, id) in ids.iter().enumerate() {
        let (x, v) = (sim.particles.pos[k], sim.particles.vel[k]);
        let (y, u) = (pos[*id as usize], vel[*id as usize]);
        for c in 0..3 {
            assert!((x[c] - y[c]).abs() < 1e-12, "particle {id}: {x:?} vs {y:?}");
            assert!((v[c] - u[c]).abs() < 1e-9, "particle {id}: {v:?} vs {u:?}");
        }
    }
}

/// Elastic collisions in the periodic wedge keep the kinetic energy and the angular
/// momentum about the axis, L_x = sum m (y v_z - z v_y) (a pair across a side plane
/// exchanges an impulse along its line of centres between one particle and the other's
/// image, and a rotation about x keeps the x part of a moment), to rounding; the
/// particles stay in the wedge at every step end. 100 steps, about 1900 collisions, the
/// outer cylinder reflecting (specularly, where the path crossed it).
#[test]
fn elastic_dem_in_a_wedge_keeps_energy_and_angular_momentum_about_the_axis() {
    let dir = scratch("sector_dem_elastic");
    let path = dense_wedge(&dir, 1.0, 100);
    let mut sim = simulation(&path, &dir.join("out"));
    let sums = |s: &dusty::sim::Simulation| {
        let p = &s.particles;
        let e: f64 = p.vel.iter().map(|v| v.norm_squared()).sum();
        let l: f64 = p
            .pos
            .iter()
            .zip(&p.vel)
            .map(|(x, v)| x[1] * v[2] - x[2] * v[1])
            .sum();
        let scale: f64 = p
            .pos
            .iter()
            .zip(&p.vel)
            .map(|(x, v)| x[1].hypot(x[2]) * v.norm())
            .sum();
        (e, l, scale)
    };
    let (e0, l0, scale) = sums(&sim);
    let n = sim.particles.len();
    while !sim.done() {
        sim.step().unwrap();
        for p in &sim.particles.pos {
            assert!(p[2].atan2(p[1]).abs() <= PI / 12.0 + 1e-12, "{p:?}");
        }
    }
    let (e1, l1, _) = sums(&sim);
    let c = sim.counts.pair_collisions;
    println!(
        "{c} collisions: energy {:+.2e}, L_x {:+.2e} of sum r |v|",
        e1 / e0 - 1.0,
        (l1 - l0) / scale
    );
    assert_eq!(sim.particles.len(), n);
    assert!(c > 1500, "{c}");
    assert!((e1 / e0 - 1.0).abs() < 1e-12, "{e0} -> {e1}");
    assert!((l1 - l0).abs() < 1e-12 * scale, "{l0} -> {l1}");
}

/// Full-scale DEM in a wedge of 30 degrees (x periodic, outer cylinder reflecting), a
/// dilute gas at volume fraction 1e-3 of particles at one speed v in isotropic
/// directions: each particle collides at the kinetic-theory rate n pi d^2 (4/3) v
/// (within 2 %; measured +0.19 %, and -0.14 % and +0.08 % at 60 and 90 degrees), the
/// images across the side planes included; and the run is the same bits on one thread
/// and on two (54000 particles: the parallel first pass, images among them).
#[test]
fn dem_in_a_wedge_collides_at_the_kinetic_theory_rate_on_any_thread_count() {
    let (d, v, phi, len, radius, angle): (f64, f64, f64, f64, f64, f64) =
        (1e-5, 100.0, 1e-3, 3e-3, 6e-3, PI / 6.0);
    let n = phi * 6.0 / (PI * d * d * d);
    let nu = n * PI * d * d * 4.0 * v / 3.0;
    let dt = 0.5 * d / v;
    let steps = (0.5 / nu / dt).round() as u64;
    let text = wedge_case(
        30.0,
        (dt, steps),
        (d, phi, v),
        (len, radius),
        "type = \"dem_exact\"\nmodel = { type = \"hard_sphere\", restitution = 1.0 }",
    );
    let dir = scratch("sector_dem_rate");
    let path = write_case(&dir, "case.toml", &text);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut sim = simulation(&path, &dir.join("out"));
            while !sim.done() {
                sim.step().unwrap();
            }
            sim
        })
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.particles.pos, b.particles.pos);
    assert_eq!(a.particles.vel, b.particles.vel);
    assert_eq!(a.counts, b.counts);
    let count = a.particles.len();
    let t = steps as f64 * dt;
    let c = a.counts.pair_collisions;
    let volume = 0.5 * angle * radius * radius * len;
    let measured = 2.0 * c as f64 / count as f64 / t;
    let theory = count as f64 / volume * PI * d * d * 4.0 * v / 3.0;
    println!(
        "{count} particles, {c} collisions: {measured:.1} /s against {theory:.1} /s ({:+.2} %)",
        100.0 * (measured / theory - 1.0)
    );
    assert!(count > 50_000 && c > 10_000, "{count} {c}");
    assert!(
        (measured / theory - 1.0).abs() < 0.02,
        "{measured} vs {theory}"
    );
}
