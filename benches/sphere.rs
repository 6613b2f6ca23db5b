//! The sphere scene without inter-particle collisions: particle-steps per second per core
//! with each gas field (none, uniform, shock_layer with Henderson drag, and the same shock
//! layer tabulated on a 0.25 mm x-r grid read by `grid`), on 1 and 2 threads,
//! in the steady state (after the domain has filled); and the wall time of the whole
//! `cases/sphere_m6.toml` (probe-particle DEM).
//!
//! `cargo bench --bench sphere` (`-- --quick` skips the full case). Medians of 5.

mod common;
use common::median;

use dusty::sim::Simulation;
use std::time::Instant;

fn case(gas: &str) -> String {
    format!(
        r#"
[run]
dt = "0.1 us"
steps = 100000
[domain]
type = "box"
min = ["-4 cm", "-4 cm", "-4 cm"]
max = ["2 cm", "4 cm", "4 cm"]
faces = {{ x_min = "inflow", x_max = "outflow", y = "outflow", z = "outflow" }}
[particles]
material = {{ density = "3987 kg/m3", heat_capacity = "753 J/(kg K)" }}
diameter = "10 um"
inflow = {{ volume_fraction = 1e-4, velocity = ["1796.8 m/s", 0, 0] }}
{gas}
[collisions]
type = "none"
factor = 1000
[obstacle]
type = "sphere"
radius = "3 cm"
wall = {{ type = "restitution", normal = 0.5, tangential = 1.0 }}
[output]
every = 1000000
[[diagnostics]]
type = "energy"
"#
    )
}

fn build(text: &str) -> Simulation {
    common::simulation(text, "sphere")
}

/// The shock layer tabulated on an x-r grid of 0.25 mm cells, as a CSV file; its path.
fn shock_layer_csv() -> std::path::PathBuf {
    use dusty::plugin::GasField;
    let (t, p) = dusty::air::isa(10_000.0).unwrap();
    let sl = dusty::plugins::gas::ShockLayer::new(
        t,
        p,
        6.0,
        dusty::plugins::gas::PerfectGas::AIR,
        0.03,
        dusty::Vec3::zeros(),
    );
    let (nx, nr) = (241, 241);
    let mut csv = String::from("x,r,T,p,rho,u,v\n");
    let mut s = [dusty::plugin::GasState::default()];
    for i in 0..nx {
        for j in 0..nr {
            let (x, r) = (
                -0.04 + 0.06 * i as f64 / (nx - 1) as f64,
                0.06 * j as f64 / (nr - 1) as f64,
            );
            sl.sample(&[dusty::Vec3::new(x, r, 0.0)], &mut s);
            let g = s[0];
            csv += &format!(
                "{x:e},{r:e},{:e},{:e},{:e},{:e},{:e}\n",
                g.temperature, g.pressure, g.density, g.velocity.x, g.velocity.y
            );
        }
    }
    let path = std::env::temp_dir().join(format!("dusty-bench-shock-{}.csv", std::process::id()));
    std::fs::write(&path, csv).unwrap();
    path
}

fn main() {
    dusty::init();
    let quick = std::env::args().any(|a| a == "--quick");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!("sphere scene, collisionless, F = 1000 ({cores} cores); medians of 5");
    println!(
        "{:<42} {:>7} {:>10} {:>16} {:>12}",
        "gas", "threads", "particles", "part-steps/s/core", "ns/part-step"
    );
    let gases = [
        ("none (ballistic)", String::new()),
        ("uniform (free stream)", "[gas]\ntype = \"uniform\"\naltitude = \"10 km\"\nmach = 6.0\n".to_string()),
        (
            "shock_layer + henderson",
            "[gas]\ntype = \"shock_layer\"\naltitude = \"10 km\"\nmach = 6.0\nradius = \"3 cm\"\n[forces]\ndrag = { type = \"henderson\" }\n".to_string(),
        ),
        (
            "grid (tabulated shock_layer) + henderson",
            format!(
                "[gas]\ntype = \"grid\"\nfile = {:?}\ngeometry = \"axisymmetric\"\n[forces]\ndrag = {{ type = \"henderson\" }}\n",
                shock_layer_csv().display().to_string()
            ),
        ),
    ];
    for (name, gas) in &gases {
        for threads in [1usize, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut sim = build(&case(gas));
                for _ in 0..400 {
                    sim.step().unwrap();
                }
                let mut per = Vec::new();
                for _ in 0..5 {
                    let n = sim.particles.len() as f64;
                    let t = Instant::now();
                    for _ in 0..20 {
                        sim.step().unwrap();
                    }
                    per.push(t.elapsed().as_secs_f64() / (20.0 * n));
                }
                let ns = median(per) * 1e9;
                println!(
                    "{:<42} {:>7} {:>10} {:>16.3e} {:>12.1}",
                    name,
                    threads,
                    sim.particles.len(),
                    1e9 / (ns * threads as f64),
                    ns
                );
            });
        }
    }
    if !quick {
        let t = Instant::now();
        let case = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/sphere_m6.toml");
        let out = std::env::temp_dir().join("dusty-bench-sphere-m6");
        let opts = dusty::runner::RunOptions {
            out: Some(out),
            seed: None,
        };
        dusty::run(&case, &opts).unwrap();
        println!(
            "cases/sphere_m6.toml: {:.1} s wall time on {} threads",
            t.elapsed().as_secs_f64(),
            rayon::current_num_threads()
        );
    }
}
