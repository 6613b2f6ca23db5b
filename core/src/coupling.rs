//! Two-way coupling: the particle run and the gas solve iterated to a fixed point
//! (docs/theory.md section 14).
//!
//! Iteration k runs the whole particle case in the gas solved with the sources S_k (S_0 = 0:
//! the first run is the one-way run), measures every particle's exchange with the gas
//! ([`crate::exchange`]) and gathers it over the sampling window `[coupling] start` to the
//! run's end on the gas solver's cells ([`crate::plugin::GasField::source_grid`]), as
//! rates S_new per unit volume (in a `sector`, over its angular fraction: the whole
//! turn's). The next sources are under-relaxed, S_(k+1) = S_k + w (S_new - S_k), and the
//! gas is solved again with them, from the field the particles ran in
//! ([`crate::plugin::GasField::cell_states`]; cached by a key that includes the sources
//! and that start, so a repeated run solves nothing). The iteration stops when the
//! relative change of the sources, rms(S_(k+1) - S_k) / rms(S_(k+1)), and the relative
//! changes of the surface's real impact rate and impact energy rate from the run before
//! are all below `tolerance`, or after `iterations` runs.
//!
//! The window is gathered in two halves; their difference gives each run's sources a
//! relative noise nu = rms(S_a - S_b) / (2 rms(S)), and the change of the relaxed sources
//! a floor of w sqrt(2 / (2 - w)) nu at the fixed point, which a run that does not settle
//! names in its warning (a change at the floor is converged as far as the noise lets it).
//!
//! Outputs: each run in `iteration_K/` of the output folder (all its usual files; K = 0 is
//! the one-way run), `coupling.csv` (a row per iteration: the changes, the shock
//! stand-off and stagnation pressure on the axis, the surface rates, the noise, the run
//! time), `sources.csv` (the last sources per cell: x, r relative to the axis point, S_x,
//! S_r, S_E), `gas.csv` (the gas the last run ran in, per cell: x, r, u, v, rho, p) and
//! `summary.json` (the last run's summary, with the coupling's figures under `coupling`
//! and the whole wall time).

use crate::error::{Error, RunError};
use crate::exchange::{Deposit, GasSources, RingGrid};
use crate::input::{Case, CouplingMode};
use crate::output::RunFolder;
use crate::runner::{Gather, Prepared, RunControl, RunReport, run_scene, take_folder};
use crate::scene::Scene;
use serde_json::{Value, json};
use std::path::Path;

/// Whether the case asks for two-way coupling.
pub fn is_two_way(case: &Case) -> bool {
    case.coupling
        .as_ref()
        .is_some_and(|c| c.mode == CouplingMode::TwoWay)
}

/// One iteration's figures (a row of `coupling.csv`).
#[derive(Clone, Debug, PartialEq)]
pub struct Iteration {
    /// The iteration (0: the one-way run).
    pub k: usize,
    /// The relative change of the sources it gives, rms(S_(k+1) - S_k) / rms(S_(k+1)).
    pub source_change: f64,
    /// The root mean square of its new sources' axial momentum over the cells (N/m^3).
    pub rms_sx: f64,
    /// The shock stand-off on the axis (m) of the gas it ran in.
    pub standoff: f64,
    /// The pressure on the axis half a grid cell ahead of the body (Pa) of that gas.
    pub stagnation_pressure: f64,
    /// The surface's real impact rate (1/s) and impact energy rate (W).
    pub surface: [f64; 2],
    /// The relative changes of the two surface rates from the run before (0 for the
    /// first).
    pub surface_change: [f64; 2],
    /// The relative statistical error of the run's new sources, from the window's two
    /// halves a and b: rms(S_a - S_b) / (2 rms(S)) (each component, the largest; 0 for a
    /// steady run, whose trajectories have no noise). At the fixed point the sources'
    /// change keeps a floor of about w sqrt(2 / (2 - w)) times it (module doc).
    pub source_noise: f64,
    /// The particle run's wall time (s).
    pub wall_s: f64,
}

impl Iteration {
    /// The CSV header of [`Iteration::row`].
    pub const HEADER: &'static str = "iteration,source_change,rms_source_x_N_m3,standoff_m,stagnation_pressure_Pa,impact_rate_real_1_s,impact_energy_rate_W,impact_rate_change,impact_energy_rate_change,source_noise,wall_s";

    /// The row of `coupling.csv`.
    pub fn row(&self) -> Vec<f64> {
        vec![
            self.k as f64,
            self.source_change,
            self.rms_sx,
            self.standoff,
            self.stagnation_pressure,
            self.surface[0],
            self.surface[1],
            self.surface_change[0],
            self.surface_change[1],
            self.source_noise,
            self.wall_s,
        ]
    }
}

/// The root mean square of the three components of `a - b` over the cells, each over
/// that of `a`, largest of the three (0 where `a` is zero).
fn relative_change(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    (0..3)
        .map(|k| {
            let (mut d, mut s) = (0.0, 0.0);
            for (x, y) in a.iter().zip(b) {
                d += (x[k] - y[k]) * (x[k] - y[k]);
                s += x[k] * x[k];
            }
            if s > 0.0 { (d / s).sqrt() } else { 0.0 }
        })
        .fold(0.0, f64::max)
}

/// The floor of the sources' change at the fixed point, from the relative noise `noise`
/// of each run's new sources and the under-relaxation `w`: S_k, an exponential average of
/// the runs' sources, has the variance w / (2 - w) of one run's, so S_new - S_k has
/// 2 / (2 - w) of it, and the change w (S_new - S_k) an rms of w sqrt(2 / (2 - w)) noise.
fn noise_floor(w: f64, noise: f64) -> f64 {
    w * (2.0 / (2.0 - w)).sqrt() * noise
}

/// The relative statistical error of the sources `total` from those of the window's two
/// halves `a` and `b`: rms(a - b) / (2 rms(total)) per component, the largest (0 where
/// `total` is zero).
fn noise(a: &[[f64; 3]], b: &[[f64; 3]], total: &[[f64; 3]]) -> f64 {
    (0..3)
        .map(|k| {
            let (mut d, mut s) = (0.0, 0.0);
            for ((x, y), t) in a.iter().zip(b).zip(total) {
                d += (x[k] - y[k]) * (x[k] - y[k]);
                s += t[k] * t[k];
            }
            if s > 0.0 { 0.5 * (d / s).sqrt() } else { 0.0 }
        })
        .fold(0.0, f64::max)
}

/// The shock stand-off (m) and the pressure half a cell ahead of the body (Pa) on the
/// axis of `grid`: the shock where the density first exceeds twice the free stream's,
/// marching from the grid's upstream end to the body's front.
fn axis_figures(scene: &Scene, grid: &RingGrid) -> (f64, f64) {
    let Some(gas) = scene.gas.as_deref() else {
        return (f64::NAN, f64::NAN);
    };
    let front = scene
        .obstacle
        .as_ref()
        .map_or(grid.x[1] + grid.center.x, |o| o.body.aabb().min.x);
    let hx = (grid.x[1] - grid.x[0]) / grid.n[0] as f64;
    let x0 = grid.center.x + grid.x[0];
    let samples = ((front - x0) / (0.05 * hx)).ceil().max(2.0) as usize;
    let points: Vec<crate::Vec3> = (0..samples)
        .map(|s| {
            let x = x0 + (front - 0.5 * hx - x0) * s as f64 / (samples - 1) as f64;
            crate::Vec3::new(x, grid.center.y, grid.center.z)
        })
        .collect();
    let mut states = vec![crate::plugin::GasState::default(); points.len()];
    gas.sample(&points, &mut states);
    let free = gas.free_stream().density;
    let shock = points
        .iter()
        .zip(&states)
        .find(|(_, s)| s.density > 2.0 * free)
        .map_or(f64::NAN, |(p, _)| p.x);
    let stagnation = states.last().map_or(f64::NAN, |s| s.pressure);
    (front - shock, stagnation)
}

/// The surface's real impact rate and impact energy rate from a run's summary (zeros
/// without a `surface` diagnostic).
fn surface_rates(summary: &Value) -> [f64; 2] {
    let get = |k: &str| summary.get(k).and_then(Value::as_f64).unwrap_or(0.0);
    [get("surface_impact_rate_real"), get("surface_energy_rate")]
}

/// Removes the `iteration_K` folders of an earlier coupled run in `dir` (they hold a
/// `case.toml` written by dusty), so that no run's outputs mix with another's.
fn clear_iterations(dir: &Path) -> Result<(), Error> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let path = e.path();
        let ours = name
            .strip_prefix("iteration_")
            .is_some_and(|k| k.parse::<u32>().is_ok())
            && std::fs::read_to_string(path.join("case.toml"))
                .is_ok_and(|t| crate::output::is_dusty_case(&t));
        if ours && path.is_dir() {
            std::fs::remove_dir_all(&path).map_err(|source| Error::Io {
                action: "cannot clear the earlier iteration",
                path: path.clone(),
                source,
            })?;
        }
    }
    Ok(())
}

/// Writes `coupling.csv` and `sources.csv` in the folder.
fn write_tables(
    out: &RunFolder,
    dir: &Path,
    rows: &[Iteration],
    sources: Option<&GasSources>,
    gas: Option<(&RingGrid, &[[f64; 4]])>,
) -> Result<(), Error> {
    let io = |name: &str| {
        let path = dir.join(name);
        move |source| Error::Io {
            action: "cannot write",
            path,
            source,
        }
    };
    let table: Vec<Vec<f64>> = rows.iter().map(Iteration::row).collect();
    out.write_csv("coupling.csv", Iteration::HEADER, &table)
        .map_err(io("coupling.csv"))?;
    if let Some(s) = sources {
        let g = &s.grid;
        let (hx, hr) = ((g.x[1] - g.x[0]) / g.n[0] as f64, g.r_max / g.n[1] as f64);
        let cells: Vec<Vec<f64>> = s
            .rate
            .iter()
            .enumerate()
            .map(|(c, r)| {
                let (i, j) = (c % g.n[0], c / g.n[0]);
                let x = g.x[0] + (i as f64 + 0.5) * hx;
                vec![x, (j as f64 + 0.5) * hr, r[0], r[1], r[2]]
            })
            .collect();
        out.write_csv("sources.csv", "x_m,r_m,S_x_N_m3,S_r_N_m3,S_E_W_m3", &cells)
            .map_err(io("sources.csv"))?;
    }
    if let Some((g, states)) = gas {
        let (hx, hr) = ((g.x[1] - g.x[0]) / g.n[0] as f64, g.r_max / g.n[1] as f64);
        let cells: Vec<Vec<f64>> = states
            .iter()
            .enumerate()
            .map(|(c, q)| {
                let (i, j) = (c % g.n[0], c / g.n[0]);
                let x = g.x[0] + (i as f64 + 0.5) * hx;
                vec![x, (j as f64 + 0.5) * hr, q[1], q[2], q[0], q[3]]
            })
            .collect();
        out.write_csv("gas.csv", "x_m,r_m,u_m_s,v_m_s,rho_kg_m3,p_Pa", &cells)
            .map_err(io("gas.csv"))?;
    }
    Ok(())
}

/// Runs a two-way coupled case: its iterations, each a whole particle run in its own
/// folder, until the sources and surface rates settle (module doc).
pub fn run_coupled(
    prepared: Prepared,
    control: &RunControl<'_>,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<RunReport, Error> {
    let Prepared {
        case,
        scene,
        resolved_toml,
        source_text,
        case_dir,
    } = prepared;
    let cfg = case.coupling.clone().expect("a two-way case");
    let refuse = |m: String| Error::Run(RunError::new(m));
    if control.resume.is_some() || control.checkpoint_every > 0 {
        return Err(refuse(
            "checkpoints and --resume are not supported with [coupling] mode = \"two_way\" \
             yet: run it whole (each iteration is one particle run)"
                .into(),
        ));
    }
    let grid = scene
        .gas
        .as_deref()
        .and_then(|g| g.source_grid())
        .ok_or_else(|| {
            refuse(
                "[coupling] mode = \"two_way\" needs a gas that is solved here with the \
                 particles' sources: [gas] type = \"euler_hll\""
                    .into(),
            )
        })?;
    let relax = cfg.relaxation.si();
    let tol = cfg.tolerance.si();
    let run_time = scene.dt * scene.steps as f64;
    let start = cfg.start.map_or(0.5 * run_time, |t| t.si());
    let top = scene.output_dir.clone();
    let (out, _) = take_folder(control, &top, source_text.clone(), resolved_toml.clone())?;
    clear_iterations(&top)?;
    let started = std::time::Instant::now();
    let mut rows: Vec<Iteration> = Vec::new();
    let mut sources: Option<GasSources> = None;
    let mut scene = Some(scene);
    let mut last = None;
    let mut converged = false;
    for k in 0..cfg.iterations.max(1) as usize {
        let mut s = match scene.take() {
            Some(s) => s,
            None => Scene::build_with(&case, &case_dir, false, sources.as_ref())
                .map_err(|e| refuse(format!("[gas] of iteration {k}: {e}")))?,
        };
        let (standoff, stagnation) = axis_figures(&s, &grid);
        // the next solve starts from this field; a sector's exchanges stand for the
        // whole turn's over its angular fraction
        let states = s.gas.as_deref().and_then(|g| g.cell_states());
        let fraction = s.domain.angular_fraction();
        s.output_dir = top.join(format!("iteration_{k}"));
        let (mut first, mut second) = (Deposit::new(grid.clone()), Deposit::new(grid.clone()));
        let clock = std::time::Instant::now();
        let report = run_scene(
            s,
            &case,
            (source_text.clone(), resolved_toml.clone()),
            control,
            progress,
            Some(Gather {
                first: &mut first,
                second: &mut second,
                start,
                split: 0.5 * (start + run_time),
            }),
        )?;
        let wall_s = clock.elapsed().as_secs_f64();
        let deposit = first.merged(&second);
        let source_noise = if first.time > 0.0 && second.time > 0.0 {
            noise(&first.rates(), &second.rates(), &deposit.rates())
        } else {
            0.0
        };
        let new: Vec<[f64; 3]> = deposit
            .rates()
            .into_iter()
            .map(|r| r.map(|v| v / fraction))
            .collect();
        let old = sources
            .as_ref()
            .map_or_else(|| vec![[0.0; 3]; new.len()], |s| s.rate.clone());
        let next: Vec<[f64; 3]> = old
            .iter()
            .zip(&new)
            .map(|(o, n)| std::array::from_fn(|c| o[c] + relax * (n[c] - o[c])))
            .collect();
        let surface = surface_rates(&report.summary);
        let surface_change = match rows.last() {
            Some(r) => std::array::from_fn(|c| {
                let a = surface[c].abs().max(r.surface[c].abs());
                if a > 0.0 {
                    (surface[c] - r.surface[c]).abs() / a
                } else {
                    0.0
                }
            }),
            None => [0.0; 2],
        };
        let rms_sx = (next.iter().map(|r| r[0] * r[0]).sum::<f64>() / next.len() as f64).sqrt();
        let row = Iteration {
            k,
            source_change: relative_change(&next, &old),
            rms_sx,
            standoff,
            stagnation_pressure: stagnation,
            surface,
            surface_change,
            source_noise,
            wall_s,
        };
        eprintln!(
            "coupling iteration {k}: sources change {:.3e}, surface impact rate change {:.3e}, \
             impact energy rate change {:.3e}, stand-off {:.4e} m, stagnation pressure {:.4e} Pa, {:.1} s",
            row.source_change,
            row.surface_change[0],
            row.surface_change[1],
            row.standoff,
            row.stagnation_pressure,
            wall_s
        );
        let settled =
            k > 0 && row.source_change < tol && row.surface_change.iter().all(|&c| c < tol);
        rows.push(row);
        last = Some(report);
        if settled {
            converged = true;
            write_tables(
                &out,
                &top,
                &rows,
                sources.as_ref(),
                states.as_deref().map(|w| (&grid, w)),
            )?;
            break;
        }
        // all zero (no particle gave anything): the gas stays the one-way field
        let zero = next.iter().flatten().all(|&v| v == 0.0);
        let gas = states.as_deref().map(|w| (&grid, w));
        let new_sources = (!zero).then(|| GasSources {
            grid: grid.clone(),
            rate: next,
            start: states.clone(),
        });
        write_tables(&out, &top, &rows, new_sources.as_ref(), gas)?;
        sources = new_sources;
    }
    let mut report = last.expect("at least one iteration");
    let final_dir = report.out_dir.clone();
    if !converged {
        let last_row = rows.last().expect("at least one iteration");
        let floor = noise_floor(relax, last_row.source_noise);
        let verdict = if last_row.source_change < 2.0 * floor {
            format!(
                "the last change is within twice its noise floor {floor:.3e} (the window's two \
                 halves' difference): the sources are converged to their noise, so raise the \
                 tolerance above it, or lower the weight F for less noise"
            )
        } else {
            format!(
                "the last change is above twice its noise floor {floor:.3e} (the window's two \
                 halves' difference): it needs more [coupling] iterations"
            )
        };
        report.warnings.push(format!(
            "the two-way coupling did not settle in {} iterations (sources change {}, \
             tolerance {tol:e}): the outputs are those of the last iteration, {}; {verdict}",
            rows.len(),
            rows.iter()
                .map(|r| format!("{:.3e}", r.source_change))
                .collect::<Vec<_>>()
                .join(", "),
            final_dir.display()
        ));
    }
    // the last run's summary, with the coupling's figures and the whole wall time
    let mut summary = report.summary.clone();
    if let Some(m) = summary.as_object_mut() {
        m.insert(
            "coupling".into(),
            json!({
                "mode": "two_way",
                "iterations": rows.len(),
                "converged": converged,
                "relaxation": relax,
                "tolerance": tol,
                "window_start_s": start,
                "final_run": final_dir.display().to_string(),
                "rows": rows.iter().map(Iteration::row).collect::<Vec<_>>(),
                "columns": Iteration::HEADER,
            }),
        );
        m.insert("warnings".into(), json!(report.warnings));
        m.insert("wall_time_s".into(), json!(started.elapsed().as_secs_f64()));
    }
    let text = serde_json::to_string_pretty(&summary).expect("summary serializes");
    out.write("summary.json", text.as_bytes())
        .map_err(|source| Error::Io {
            action: "cannot write",
            path: top.join("summary.json"),
            source,
        })?;
    report.out_dir = top;
    report.summary = summary;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_noise_of_two_halves_is_half_their_relative_difference() {
        // halves t (1 + e) and t (1 - e) about the total t: the noise is e; the floor of the
        // change is w sqrt(2 / (2 - w)) e
        let t: Vec<[f64; 3]> = (0..50).map(|c| [c as f64, -2.0 * c as f64, 1.0]).collect();
        let e = 0.03;
        let a: Vec<[f64; 3]> = t.iter().map(|v| v.map(|x| x * (1.0 + e))).collect();
        let b: Vec<[f64; 3]> = t.iter().map(|v| v.map(|x| x * (1.0 - e))).collect();
        assert!((noise(&a, &b, &t) - e).abs() < 1e-15);
        assert_eq!(noise(&t, &t, &t), 0.0);
        assert_eq!(noise(&a, &b, &vec![[0.0; 3]; 50]), 0.0);
        assert!((noise_floor(0.5, e) - 0.5 * (2.0f64 / 1.5).sqrt() * e).abs() < 1e-15);
        assert!((noise_floor(1.0, e) - 2.0f64.sqrt() * e).abs() < 1e-15);
    }
}
