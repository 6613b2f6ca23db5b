//! The `concentration` diagnostic: a uniform stream has the free-stream density in every
//! cell (3-D boxes and x-r rings), the cells hold exactly the particles the run had, the
//! body's volume is taken out of the cells it cuts, and its shadow is empty.

mod common;
use common::{scratch, simulation, write_case};
use dusty::output::OutputDir;

fn stream_case(diagnostic: &str, obstacle: &str) -> String {
    format!(
        r#"
[run]
dt = "0.5 us"
steps = 320

[domain]
type = "box"
min = ["-4 cm", "-1 cm", "-1 cm"]
max = ["0 cm", "1 cm", "1 cm"]
faces = {{ x_min = "inflow", x_max = "outflow", y = "outflow", z = "outflow" }}

[particles]
material = {{ density = 3987.0, heat_capacity = 753.0 }}
diameter = "10 um"
inflow = {{ volume_fraction = 1e-5, velocity = [500.0, 0, 0] }}

[collisions]
type = "none"
factor = 100

{obstacle}

[[diagnostics]]
type = "concentration"
start = "80 us"
{diagnostic}
"#
    )
}

/// Runs a case by steps; returns the CSV rows, and the real particles in the domain
/// averaged over the sampled steps.
fn run(name: &str, text: &str) -> (Vec<Vec<f64>>, f64) {
    let dir = scratch(name);
    let path = write_case(&dir, "case.toml", text);
    let mut sim = simulation(&path, &dir.join("out"));
    let (mut sum, mut steps) = (0.0, 0);
    while !sim.done() {
        sim.step().unwrap();
        if sim.time() > 80e-6 + 1e-12 {
            sum += sim.particles.len() as f64 * sim.particles.weight;
            steps += 1;
        }
    }
    let out = OutputDir::create(dir.join("files")).unwrap();
    for d in &sim.scene.diagnostics {
        d.write(&out).unwrap();
    }
    let text = std::fs::read_to_string(dir.join("files/concentration.csv")).unwrap();
    let rows = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (rows, sum / steps as f64)
}

// n_inf = 1e-5 / (pi/6 (10 um)^3) = 1.9099e10 /m^3; computational, over F = 100
const N_INF: f64 = 1e-5 / (std::f64::consts::PI / 6.0 * 1e-15);

#[test]
fn a_uniform_stream_has_the_free_stream_density_in_every_box_cell() {
    let (rows, mean_real) = run("conc_box", &stream_case("cells = [4, 2, 2]", ""));
    assert_eq!(rows.len(), 16);
    // each cell (1 cm x 1 cm x 1 cm) sees n V A T / F = 1.9e10 * 500 * 1e-4 * 80e-6 / 100
    // = 764 computational particles pass in the window: 3.6 % Poisson noise
    let per_cell = N_INF * 500.0 * 1e-4 * 80e-6 / 100.0;
    let sigma = 1.0 / per_cell.sqrt();
    let mut total = 0.0;
    for r in &rows {
        assert_eq!(r[3], 1.0, "no obstacle: all fluid");
        assert!((r[4] / N_INF - r[7]).abs() < 1e-9, "relative column");
        assert!(
            (r[7] - 1.0).abs() < 4.5 * sigma,
            "cell at {:?}: {}",
            &r[..3],
            r[7]
        );
        assert!((r[5] / r[4] - std::f64::consts::PI / 6.0 * 1e-15).abs() < 1e-25);
        total += r[4] * 1e-6;
    }
    let mean = rows.iter().map(|r| r[7]).sum::<f64>() / 16.0;
    println!(
        "box cells: mean n/n_inf = {mean:.4}, sigma per cell {sigma:.4}; cells hold {total:.4e}, run {mean_real:.4e}"
    );
    assert!((mean - 1.0).abs() < 4.0 * sigma / 4.0, "mean {mean}");
    // the cells hold what the run held, on average over the window
    assert!(
        (total / mean_real - 1.0).abs() < 1e-9,
        "{total} vs {mean_real}"
    );
}

#[test]
fn rings_about_the_axis_have_the_free_stream_density_too() {
    // r_max defaults to the largest ring inside the box: 1 cm
    let (rows, mean_real) = run(
        "conc_rings",
        &stream_case("geometry = \"axisymmetric\"\ncells = [2, 4]", ""),
    );
    assert_eq!(rows.len(), 8);
    let mut inside = 0.0;
    for r in &rows {
        // ring j has the volume pi h_x (r_hi^2 - r_lo^2): 2 cm x pi (j+1/2)/8 cm^2 ...
        let ring =
            0.02 * std::f64::consts::PI * ((r[1] + 0.00125).powi(2) - (r[1] - 0.00125).powi(2));
        let passing = N_INF * 500.0 * (ring / 0.02) * 80e-6 / 100.0;
        assert!(
            (r[6] - 1.0).abs() < 4.5 / passing.sqrt(),
            "ring at {:?}: {}",
            &r[..2],
            r[6]
        );
        inside += r[3] * ring;
    }
    println!("rings: {:?}", rows.iter().map(|r| r[6]).collect::<Vec<_>>());
    // the rings hold the particles within 1 cm of the axis: pi/4 of the square section
    assert!((inside / (mean_real * std::f64::consts::FRAC_PI_4) - 1.0).abs() < 0.03);
}

#[test]
fn the_body_is_taken_out_of_its_cells_and_its_shadow_is_empty() {
    let obstacle = "[obstacle]\ntype = \"sphere\"\nradius = \"0.6 cm\"\ncenter = [\"-1 cm\", 0, 0]\nwall = { type = \"restitution\", normal = 0.5 }";
    let (rows, _) = run(
        "conc_sphere",
        &stream_case("geometry = \"axisymmetric\"\ncells = [40, 10]", obstacle),
    );
    let (hx, hr) = (0.001, 0.001);
    let mut fluid = 0.0;
    for r in &rows {
        let ring =
            hx * std::f64::consts::PI * ((r[1] + hr / 2.0).powi(2) - (r[1] - hr / 2.0).powi(2));
        fluid += r[2] * ring;
        // the shadow: behind the body's equator, within 0.8 R of the axis
        let (x, rr) = (r[0] + 0.01, r[1]);
        if x > 0.0 && rr < 0.8 * 0.006 {
            assert_eq!(r[3], 0.0, "particles in the shadow at {:?}", &r[..2]);
        }
        if r[2] == 0.0 {
            assert_eq!(r[3], 0.0);
        }
    }
    let want =
        0.04 * std::f64::consts::PI * 1e-4 - 4.0 / 3.0 * std::f64::consts::PI * 0.006f64.powi(3);
    assert!((fluid / want - 1.0).abs() < 2e-3, "{fluid} vs {want}");
    // upstream of the body, away from the reflected particles, the stream is undisturbed
    let far: Vec<f64> = rows
        .iter()
        .filter(|r| r[0] < -0.035)
        .map(|r| r[6])
        .collect();
    let mean = far.iter().sum::<f64>() / far.len() as f64;
    println!("sphere: fluid volume {fluid:.5e} vs {want:.5e}; far upstream n/n_inf = {mean:.4}");
    assert!((mean - 1.0).abs() < 0.1, "{mean}");
}
