//! The axisymmetric Euler solver: wall time to converge the Mach 6 sphere field (10 km,
//! R = 3 cm, HLL, MUSCL, density residual 1e-5 in units of rho u / L) on 100 x 100,
//! 200 x 200 (the default of `euler_hll` is 180 x 180) and the 400 x 200 grid of issue
//! 8, with the threads of the machine, on the grid alone (an impulsive start) and with
//! grid sequencing (3 grids); one solve each (they take seconds to a minute).
//!
//! `cargo bench --bench euler` (`-- --quick`: the two smaller grids only; `-- 400x200:3`
//! one grid with its levels; `--cfl 0.5` another Courant number).

use dusty::plugins::gas::euler::flux::Scheme;
use dusty::plugins::gas::euler::solver::{Limiter, Setup, sphere};
use std::time::Instant;

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let (rho, p, t): (f64, f64, f64) = (0.41351, 26_499.9, 223.252);
    let c = (1.4 * 287.053 * t).sqrt();
    let standoff = 0.143 * (3.24f64 / 36.0).exp();
    let args: Vec<String> = std::env::args().collect();
    let cfl: f64 = args
        .iter()
        .position(|a| a == "--cfl")
        .and_then(|k| args.get(k + 1))
        .map_or(0.45, |v| v.parse().expect("--cfl takes a number"));
    let picked: Vec<([usize; 2], usize)> = args
        .iter()
        .filter_map(|a| {
            let (g, l) = a.split_once(':')?;
            let (x, r) = g.split_once('x')?;
            Some(([x.parse().ok()?, r.parse().ok()?], l.parse().ok()?))
        })
        .collect();
    let runs: &[([usize; 2], usize)] = if !picked.is_empty() {
        &picked
    } else if quick {
        &[
            ([100, 100], 1),
            ([100, 100], 3),
            ([200, 200], 1),
            ([200, 200], 3),
        ]
    } else {
        &[
            ([100, 100], 1),
            ([100, 100], 3),
            ([200, 200], 1),
            ([200, 200], 3),
            ([400, 200], 3),
            ([400, 200], 4),
        ]
    };
    println!(
        "euler solver, M = 6 sphere, {} threads, CFL {cfl}",
        rayon::current_num_threads()
    );
    for &(n, levels) in runs {
        let s = Setup {
            n,
            x: [-(1.0 + 2.5 * standoff) * 0.03, 0.005],
            r_max: 0.045,
            gamma: 1.4,
            free: (rho, 6.0 * c, p),
            body: sphere(0.03),
            cfl,
            scheme: Scheme::Hll,
            second_order: true,
            limiter: Limiter::VanAlbada,
            planar: false,
            levels,
            sources: None,
            duct: false,
            start: None,
        };
        let clock = Instant::now();
        let sol = s.solve(40_000, 1e-5, &mut |p| {
            if p.iteration % 2000 == 0 {
                eprintln!(
                    "  {} x {}: {} {:.2e}",
                    p.n[0], p.n[1], p.iteration, p.residual
                );
            }
        });
        let secs = clock.elapsed().as_secs_f64();
        let cells = (n[0] * n[1]) as f64;
        let seq: Vec<String> = sol
            .levels
            .iter()
            .map(|l| format!("{}x{}: {}", l.n[0], l.n[1], l.iterations))
            .collect();
        println!(
            "{} x {}, {} grid(s): {} iterations to {:.1e} ({}; {:.0} fine-grid iterations of work), {secs:.1} s, {:.1} ns per cell-iteration",
            n[0],
            n[1],
            sol.levels.len(),
            sol.iterations,
            sol.residuals.last().unwrap(),
            seq.join(", "),
            sol.work(),
            1e9 * secs / (cells * sol.work())
        );
    }
}
