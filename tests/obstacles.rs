//! Obstacles on parry3d-f64: contact times against analytic values, signed distances,
//! band areas, meshes read from files, and a run that never leaves a particle inside.

mod common;
use common::{scratch, simulation, write_case};
use dusty::Vec3;
use dusty::build::{BuildCtx, SceneInfo};
use dusty::plugin::{Obstacle, ObstacleConfig, Segment};
use dusty::registry::Plugin;
use std::path::Path;

fn body(table: &str, dir: &Path) -> std::sync::Arc<dyn Obstacle> {
    dusty::init();
    let v: toml::Value = toml::from_str::<toml::Table>(table).unwrap().into();
    let cfg = Plugin::<dyn ObstacleConfig>::from_value(v).unwrap();
    let info = SceneInfo {
        has_obstacle: true,
        ..SceneInfo::new(1e-7, 1)
    };
    cfg.build(&BuildCtx::new("obstacle", dir, &info, false))
        .unwrap()
        .body
}

const WALL: &str = "wall = { type = \"restitution\", normal = 0.5 }";

/// A unit cube of half extent 1 cm as an OBJ file (outward triangles).
fn cube_obj(dir: &Path) {
    let v = "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n";
    let f = "f 1 4 3\nf 1 3 2\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 4 8 7\nf 4 7 3\nf 1 5 8\nf 1 8 4\nf 2 3 7\nf 2 7 6\n";
    std::fs::write(dir.join("cube.obj"), format!("{v}{f}")).unwrap();
}

#[test]
fn flat_faces_are_hit_at_the_analytic_time() {
    let dir = scratch("obstacles_faces");
    cube_obj(&dir);
    let a = 5e-6;
    let bodies = [
        format!("type = \"cuboid\"\nhalf_extents = [0.01, 0.01, 0.01]\n{WALL}"),
        // a cylinder turned so that its axis lies along x: a flat face towards the stream
        format!(
            "type = \"cylinder\"\nradius = 0.01\nhalf_height = 0.01\nrotation = [0, 0, \"90 deg\"]\n{WALL}"
        ),
        format!("type = \"mesh\"\nfile = \"cube.obj\"\nscale = 0.01\n{WALL}"),
        format!(
            "type = \"compound\"\nparts = [{{ shape = \"cuboid\", half_extents = [0.01, 0.01, 0.01] }}]\n{WALL}"
        ),
    ];
    for b in &bodies {
        let o = body(b, &dir);
        for (y, z, v) in [
            (0.0, 0.0, 1000.0),
            (0.004, -0.003, 37.0),
            (0.0051, 0.002, 1796.8),
        ] {
            let x0 = -0.05;
            let seg = Segment::linear(Vec3::new(x0, y, z), Vec3::new(v, 0.0, 0.0));
            let hit = o
                .first_hit(&seg, a, 1.0)
                .unwrap_or_else(|| panic!("{b}: no hit"));
            let want = (-0.01 - a - x0) / v;
            assert!(
                (hit.s - want).abs() <= 1e-9 * want,
                "{b}: {} vs {want}",
                hit.s
            );
            assert!(
                (hit.normal - Vec3::new(-1.0, 0.0, 0.0)).norm() < 1e-9,
                "{b}: normal {:?}",
                hit.normal
            );
            assert!(
                (hit.point.x + 0.01).abs() < 1e-9,
                "{b}: point {:?}",
                hit.point
            );
        }
        // a miss beside the body, and a receding start
        assert!(
            o.first_hit(
                &Segment::linear(Vec3::new(-0.05, 0.02, 0.0), Vec3::new(100.0, 0.0, 0.0)),
                a,
                1.0
            )
            .is_none(),
            "{b}"
        );
        assert!(
            o.first_hit(
                &Segment::linear(Vec3::new(-0.05, 0.0, 0.0), Vec3::new(-100.0, 0.0, 0.0)),
                a,
                1.0
            )
            .is_none(),
            "{b}"
        );
        // signed distance
        assert!(
            (o.signed_distance(&Vec3::new(-0.02, 0.0, 0.0)) - 0.01).abs() < 1e-9,
            "{b}"
        );
        assert!(
            o.signed_distance(&Vec3::new(0.0, 0.0, 0.005)) < 0.0,
            "{b}: inside"
        );
        assert!(
            (o.volume() - 8e-6).abs() < 1e-9 || b.contains("cylinder"),
            "{b}: volume {}",
            o.volume()
        );
    }
}

#[test]
fn a_ball_part_matches_the_analytic_sphere_on_curved_paths_and_in_band_areas() {
    let dir = scratch("obstacles_ball");
    let ball = body(
        &format!("type = \"compound\"\nparts = [{{ shape = \"ball\", radius = 0.03 }}]\n{WALL}"),
        &dir,
    );
    let sphere = body(&format!("type = \"sphere\"\nradius = 0.03\n{WALL}"), &dir);
    let a = 5e-6;
    for (y, g) in [(0.0, 0.0), (0.01, 3e6), (-0.02, -8e6), (0.025, 1e7)] {
        let seg = Segment {
            r0: Vec3::new(-0.06, y, 0.0),
            r1: Vec3::new(1500.0, 0.0, 0.0),
            r2: Vec3::new(0.0, g, 0.0),
        };
        let (h1, h2) = (
            ball.first_hit(&seg, a, 1e-4),
            sphere.first_hit(&seg, a, 1e-4),
        );
        match (h1, h2) {
            (Some(h1), Some(h2)) => {
                // the triangulation-free ball: exact up to the bisection's resolution
                assert!(
                    (h1.s - h2.s).abs() < 1e-9 * h2.s,
                    "{y}, {g}: {} vs {}",
                    h1.s,
                    h2.s
                );
                assert!((h1.normal - h2.normal).norm() < 1e-6);
            }
            (None, None) => {}
            other => panic!("{y}, {g}: {other:?}"),
        }
    }
    // band areas from the triangulated surface (64 x 64) within 1 % of 2 pi R^2 (cos lo - cos hi)
    for k in 0..9 {
        let (lo, hi) = (
            (10.0 * k as f64).to_radians(),
            (10.0 * k as f64 + 10.0).to_radians(),
        );
        let (x, y) = (ball.band_area(lo, hi), sphere.band_area(lo, hi));
        assert!((x / y - 1.0).abs() < 0.01, "band {k}: {x} vs {y}");
    }
}

/// Regression: the band areas of a cone were sampled at 8 rows of points per triangle,
/// and its triangles run from apex to rim over 144 degrees of polar angle, so 5-degree
/// bands came out with no area at all and the surface diagnostic wrote an infinite impact
/// intensity. Each band of the parry cone (half-angle 20 degrees, apex upstream, polar
/// angles about its centre) now matches the band of the exact cone, integrated along
/// its generatrix and base, within 1 %.
#[test]
fn every_polar_band_of_a_cone_has_its_exact_area() {
    let dir = scratch("obstacles_cone_bands");
    let (r, h): (f64, f64) = (0.015, 0.020_606);
    let o = body(
        &format!(
            "type = \"cone\"\nradius = {r}\nhalf_height = {h}\nrotation = [0, 0, \"90 deg\"]\n{WALL}"
        ),
        &dir,
    );
    // exact: the lateral surface from the apex (-h, 0) to the rim (h, r), then the base
    // from the rim to the axis at x = h; polar angle from -x about the centre
    let bands = 36;
    let mut exact = vec![0.0; bands];
    let n = 200_000;
    let tau = std::f64::consts::TAU;
    let slant = (4.0 * h * h + r * r).sqrt();
    let mut put = |x: f64, rad: f64, da: f64| {
        let th = rad.atan2(-x);
        let k = ((th / std::f64::consts::PI * bands as f64) as usize).min(bands - 1);
        exact[k] += da;
    };
    for k in 0..n {
        let f = (k as f64 + 0.5) / n as f64;
        let rad = f * r;
        put(-h + 2.0 * h * f, rad, tau * rad * slant / n as f64);
        put(h, rad, tau * rad * r / n as f64);
    }
    for (k, &e) in exact.iter().enumerate() {
        let lo = (k as f64 * 5.0).to_radians();
        let a = o.band_area(lo, lo + 5f64.to_radians());
        assert!(
            e > 0.0 && (a / e - 1.0).abs() < 0.01,
            "band {k}: {a:e} vs {e:e}"
        );
    }
}

#[test]
fn a_bad_mesh_file_is_a_located_error() {
    let dir = scratch("obstacles_bad_mesh");
    std::fs::write(dir.join("bad.obj"), "v 0 0 0\nv 1 0 0\nf 1 2 3\n").unwrap();
    let text = format!(
        "[run]\ndt = 1e-7\nsteps = 1\n[domain]\ntype = \"periodic_box\"\nsize = [0.1, 0.1, 0.1]\n[particles]\nmaterial = {{ density = 1000.0, heat_capacity = 1000.0 }}\ndiameter = 1e-5\nfill = {{ volume_fraction = 1e-9, speed = 1.0 }}\n[obstacle]\ntype = \"mesh\"\nfile = \"bad.obj\"\n{WALL}\n"
    );
    let path = write_case(&dir, "case.toml", &text);
    let e = dusty::check(&path).unwrap_err().to_string();
    assert!(e.contains("bad.obj: line 3: index `3` out of range"), "{e}");
    assert!(e.contains("key `obstacle.file`"), "{e}");
}

/// A stream at 500 m/s along +x from x = -4 cm past a cone of base radius 2 cm and height
/// 4 cm, apex upstream at x = -2 cm, for 800 steps of 0.2 us (the stream's front reaches
/// x = +4 cm); returns the run's wall hits and the deepest a particle centre ever went
/// into the body less its radius (m, negative inside).
fn cone_run(name: &str, volume_fraction: f64, collisions: &str) -> (u64, f64) {
    let text = format!(
        r#"
[run]
dt = "0.2 us"
steps = 800

[domain]
type = "box"
min = ["-4 cm", "-3 cm", "-3 cm"]
max = ["3 cm", "3 cm", "3 cm"]
faces = {{ x_min = "inflow", x_max = "outflow", y = "outflow", z = "outflow" }}

[particles]
material = {{ density = 3987.0, heat_capacity = 753.0 }}
diameter = "10 um"
inflow = {{ volume_fraction = {volume_fraction:e}, velocity = [500.0, 0, 0] }}

[collisions]
{collisions}

[obstacle]
type = "cone"
radius = "2 cm"
half_height = "2 cm"
rotation = [0, 0, "90 deg"]
{WALL}
"#
    );
    let dir = scratch(name);
    let path = write_case(&dir, "case.toml", &text);
    let mut sim = simulation(&path, &dir.join("out"));
    let mut worst = f64::INFINITY;
    while !sim.done() {
        sim.step().unwrap();
        let o = sim.scene.obstacle.as_ref().unwrap().body.as_ref();
        for p in &sim.particles.pos {
            worst = worst.min(o.signed_distance(p) - 5e-6);
        }
    }
    (sim.counts.wall_collisions, worst)
}

#[test]
fn ballistic_hits_on_a_cone_match_the_swept_volume() {
    // A particle at distance rho from the axis meets the surface at x = -2 cm + 2 rho; by
    // the end the front is at +4 cm, so the swept volume is
    // int_0^R 2 pi rho (6 cm - 2 rho) d rho = 2 pi (0.06 R^2 / 2 - 2 R^3 / 3), R = 2 cm.
    // Reflected particles leave upstream and outward: each hits once.
    let phi = 1e-8;
    let n = phi / (std::f64::consts::PI / 6.0 * 1e-15);
    let r: f64 = 0.02;
    let want = n * 2.0 * std::f64::consts::PI * (0.03 * r * r - 2.0 * r.powi(3) / 3.0);
    let (hits, worst) = cone_run("obstacles_cone_ballistic", phi, "type = \"none\"");
    // Poisson noise of ~800 hits: 3.5 %; 4 sigma
    assert!(
        (hits as f64 / want - 1.0).abs() < 0.14,
        "{hits} hits, {want:.0} expected"
    );
    assert!(worst > -1e-9, "a particle {worst:e} m inside the cone");
}

/// Regression: a particle leaving the cone's surface it had just hit was met again at the
/// same time, without end (the DEM event cap stopped the run).
#[test]
fn a_dem_run_past_a_cone_leaves_no_particle_inside() {
    let (hits, worst) = cone_run(
        "obstacles_cone_dem",
        1e-4,
        "type = \"dem_probe\"\nfactor = 20000\nmodel = { type = \"hard_sphere\", restitution = 0.5 }",
    );
    // ballistically ~400 hits; reflected particles shield part of the stream
    assert!(hits > 150, "{hits}");
    assert!(worst > -1e-9, "a particle {worst:e} m inside the cone");
}

/// The volume a fill takes out for the body is the body's part inside the domain: a
/// sphere of R = 3 cm whose back 1 cm lies past the domain's x_max = 2 cm (the sphere
/// scene's box) within 1e-3 of 4/3 pi R^3 minus the cap pi h^2 (3R - h) / 3; a cube cut
/// in half by a face exactly half; a body inside whole; one outside nothing.
#[test]
fn the_volume_a_fill_takes_out_is_the_body_s_part_inside_the_domain() {
    use dusty::plugin::Boundary;
    use dusty::plugins::domain::BoxDomain;
    use dusty::scene::volume_inside;
    let dir = scratch("volume_inside");
    let closed = [[Boundary::Reflect; 2]; 3];
    let scene_box = BoxDomain::new(
        Vec3::new(-0.04, -0.04, -0.04),
        Vec3::new(0.02, 0.04, 0.04),
        closed,
    );
    let sphere = body(&format!("type = \"sphere\"\nradius = 0.03\n{WALL}"), &dir);
    let (r, h) = (0.03f64, 0.01f64);
    let pi = std::f64::consts::PI;
    let exact = 4.0 / 3.0 * pi * r.powi(3) - pi * h * h * (3.0 * r - h) / 3.0;
    let v = volume_inside(sphere.as_ref(), &scene_box);
    assert!((v / exact - 1.0).abs() < 1e-3, "{v:e} against {exact:e}");
    // the cube of half extent 1 cm cut at x = 0
    let cube = body(
        &format!("type = \"cuboid\"\nhalf_extents = [0.01, 0.01, 0.01]\n{WALL}"),
        &dir,
    );
    let half = BoxDomain::new(Vec3::new(0.0, -0.04, -0.04), Vec3::repeat(0.04), closed);
    let v = volume_inside(cube.as_ref(), &half);
    assert!((v / 4e-6 - 1.0).abs() < 1e-12, "{v:e}");
    let wide = BoxDomain::new(Vec3::repeat(-0.1), Vec3::repeat(0.1), closed);
    assert_eq!(volume_inside(sphere.as_ref(), &wide), sphere.volume());
    let away = BoxDomain::new(Vec3::repeat(0.5), Vec3::repeat(0.6), closed);
    assert_eq!(volume_inside(sphere.as_ref(), &away), 0.0);
}

/// A fill around a body that sticks out of the domain asks for the volume fraction of
/// the free volume: the count is C_V (V_domain - V_inside) / V_particle, 3 % more than
/// with the whole sphere taken out.
#[test]
fn a_fill_round_a_body_that_sticks_out_has_the_volume_fraction_asked_for() {
    let dir = scratch("fill_round_cut_body");
    let text = format!(
        r#"
[run]
dt = 1e-7
steps = 1
[domain]
type = "box"
min = ["-4 cm", "-4 cm", "-4 cm"]
max = ["2 cm", "4 cm", "4 cm"]
faces = {{ x = "reflect", y = "reflect", z = "reflect" }}
[particles]
material = {{ density = 3987.0, heat_capacity = 753.0 }}
diameter = "200 um"
fill = {{ volume_fraction = 1e-4, speed = 1.0 }}
[obstacle]
type = "sphere"
radius = "3 cm"
{WALL}
"#
    );
    let path = write_case(&dir, "case.toml", &text);
    let sim = simulation(&path, &dir.join("out"));
    let pi = std::f64::consts::PI;
    let (r, h) = (0.03f64, 0.01f64);
    let inside = 4.0 / 3.0 * pi * r.powi(3) - pi * h * h * (3.0 * r - h) / 3.0;
    let v_p = pi * 2e-4f64.powi(3) / 6.0;
    let want = 1e-4 * (0.06 * 0.08 * 0.08 - inside) / v_p;
    let got = sim.particles.len() as f64;
    assert!(
        (got / want - 1.0).abs() < 1e-3,
        "{got} particles, {want:.1} asked for"
    );
    let whole = 1e-4 * (0.06 * 0.08 * 0.08 - 4.0 / 3.0 * pi * r.powi(3)) / v_p;
    assert!(
        got > 1.02 * whole,
        "{got} against {whole:.1} with the whole sphere out"
    );
}
