//! The axisymmetric Euler solver: wall time to converge the Mach 6 sphere field (10 km,
//! R = 3 cm, HLL, MUSCL, density residual 1e-6) on 100 x 100, 200 x 200 (the default of
//! `euler_hll` is 180 x 180) and the 400 x 200 grid of issue 8, with the threads of the
//! machine; one solve each (they take seconds to minutes).
//!
//! `cargo bench --bench euler` (`-- --quick`: the two smaller grids only).

use dusty::plugins::gas::euler::flux::Scheme;
use dusty::plugins::gas::euler::solver::{Setup, sphere};
use std::time::Instant;

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let (rho, p, t): (f64, f64, f64) = (0.41351, 26_499.9, 223.252);
    let c = (1.4 * 287.053 * t).sqrt();
    let standoff = 0.143 * (3.24f64 / 36.0).exp();
    let grids: &[[usize; 2]] = if quick {
        &[[100, 100], [200, 200]]
    } else {
        &[[100, 100], [200, 200], [400, 200]]
    };
    println!(
        "euler solver, M = 6 sphere, {} threads",
        rayon::current_num_threads()
    );
    for &n in grids {
        let s = Setup {
            n,
            x: [-(1.0 + 2.5 * standoff) * 0.03, 0.005],
            r_max: 0.045,
            gamma: 1.4,
            free: (rho, 6.0 * c, p),
            body: sphere,
            radius: 0.03,
            cfl: 0.4,
            scheme: Scheme::Hll,
            second_order: true,
            planar: false,
        };
        let clock = Instant::now();
        let sol = s.solve(200_000, 1e-6, &mut |_, _| {});
        let secs = clock.elapsed().as_secs_f64();
        let cells = (n[0] * n[1]) as f64;
        println!(
            "{} x {}: {} iterations to {:.1e}, {secs:.1} s, {:.1} ns per cell-iteration",
            n[0],
            n[1],
            sol.iterations,
            sol.residuals.last().unwrap(),
            1e9 * secs / (cells * sol.iterations as f64)
        );
    }
}
