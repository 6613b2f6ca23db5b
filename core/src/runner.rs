//! Running a case end to end: resolve, build, simulate, write the outputs.
//!
//! Outputs of `dusty run` (all written atomically, CSVs with a header row):
//! `case.toml` (the resolved case, written before the first step), the diagnostics' files
//! (`energy.csv`, `collision_angles.csv`, ...), and `summary.json` last.

use crate::error::Error;
use crate::input::{Case, LoadedCase, resolved_text};
use crate::scene::Scene;
use crate::sim::Simulation;
use serde_json::{Map, Value, json};
use std::path::PathBuf;
use std::time::Instant;

/// The version of dusty, written into every summary.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Options of a run that are not in the case file.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output folder instead of `[output] dir`.
    pub out: Option<PathBuf>,
    /// Seed instead of `[run] seed`.
    pub seed: Option<u64>,
}

/// How a run is driven beyond its case: checkpoints, interruption, restart, its folder.
#[derive(Debug, Default)]
pub struct RunControl<'a> {
    /// Write `checkpoint.json` every this many steps (0: never; a resumed run then keeps
    /// the interval of the run it resumes).
    pub checkpoint_every: u64,
    /// Clear an output folder that holds another run's outputs (`--force`); without it
    /// such a folder is refused. A folder of an earlier run of the same case is cleared
    /// either way (the run is repeated).
    pub force: bool,
    /// When set (by a SIGINT handler), the run stops after the current step, writes its
    /// checkpoint and outputs so far, and returns [`Error::Interrupted`].
    pub stop: Option<&'a std::sync::atomic::AtomicBool>,
    /// Go on from this checkpoint instead of from t = 0.
    pub resume: Option<crate::checkpoint::Checkpoint>,
}

/// A case ready to run: resolved and built.
#[derive(Debug)]
pub struct Prepared {
    /// The resolved case.
    pub case: Case,
    /// The built scene.
    pub scene: Scene,
    /// The text of the resolved case (`case.toml`).
    pub resolved_toml: String,
    /// The text of the case file as read (for a resumed run: the folder's `case.toml`,
    /// which its checkpoint must match).
    pub source_text: String,
    /// The case file's folder (relative file names of the case are relative to it).
    pub case_dir: PathBuf,
}

/// Resolves a loaded case (every default filled in, `opts` applied) and builds its scene.
/// With `check_only`, nothing heavy is built (`dusty check`).
pub fn prepare(
    mut loaded: LoadedCase,
    opts: &RunOptions,
    check_only: bool,
) -> Result<Prepared, Error> {
    crate::registry::check().map_err(crate::error::RunError::new)?;
    if let Some(s) = opts.seed {
        loaded.case.run.seed = s;
    }
    let stem = loaded.stem();
    loaded.case.resolve(&stem).map_err(|e| loaded.locate(&e))?;
    if let Some(out) = &opts.out {
        loaded.case.output.dir = Some(out.display().to_string());
    }
    let scene =
        Scene::build(&loaded.case, loaded.dir(), check_only).map_err(|e| loaded.locate(&e))?;
    let resolved_toml = resolved_text(&loaded.case, &loaded.label());
    let case_dir = loaded.dir().to_path_buf();
    Ok(Prepared {
        case: loaded.case,
        scene,
        resolved_toml,
        source_text: loaded.text,
        case_dir,
    })
}

/// What a finished run reports.
#[derive(Debug)]
pub struct RunReport {
    /// The output folder.
    pub out_dir: PathBuf,
    /// The contents of `summary.json`.
    pub summary: Value,
    /// What the run itself found, beyond the scene's load-time warnings (also in
    /// `summary.json`), for the caller to show.
    pub warnings: Vec<String>,
}

/// Runs a prepared case to its end and writes every output. `progress(step, steps)` is
/// called after each step.
pub fn run(prepared: Prepared, progress: &mut dyn FnMut(u64, u64)) -> Result<RunReport, Error> {
    run_with(prepared, &RunControl::default(), progress)
}

/// Runs a prepared case under `control` (checkpoints, interruption, restart); a two-way
/// coupled case runs its iterations ([`crate::coupling`]).
pub fn run_with(
    prepared: Prepared,
    control: &RunControl<'_>,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<RunReport, Error> {
    if crate::coupling::is_two_way(&prepared.case) {
        return crate::coupling::run_coupled(prepared, control, progress);
    }
    let Prepared {
        scene,
        resolved_toml,
        case,
        source_text,
        ..
    } = prepared;
    run_scene(
        scene,
        &case,
        (source_text, resolved_toml),
        control,
        progress,
        None,
    )
}

/// What a run gathers of the particles' exchange with the gas (a two-way coupled run):
/// two deposits, the first filled by the steps that start at or after `start` (s) and
/// before `split` (s), the second by those from `split` on (the window's two halves,
/// whose difference is the sources' noise); in a steady run (discrete trajectories, whose
/// weights are discharges) the first by every step, as rates.
#[derive(Debug)]
pub struct Gather<'a> {
    /// Where the exchanges of the window's first part go.
    pub first: &'a mut crate::exchange::Deposit,
    /// Where those of its second part go.
    pub second: &'a mut crate::exchange::Deposit,
    /// The start of the window (s).
    pub start: f64,
    /// The start of its second part (s).
    pub split: f64,
}

/// Runs a built scene of `case` to its end under `control` and writes every output in
/// the scene's folder (`texts`: the case file's text as read, and the resolved case);
/// with `gather`, measures the particles' exchange with the gas and gathers it.
pub fn run_scene(
    scene: Scene,
    case: &Case,
    (source_text, resolved_toml): (String, String),
    control: &RunControl<'_>,
    progress: &mut dyn FnMut(u64, u64),
    mut gather: Option<Gather<'_>>,
) -> Result<RunReport, Error> {
    let started = Instant::now();
    let out_dir = scene.output_dir.clone();
    let io = |e: std::io::Error, path: &PathBuf| Error::Io {
        action: "cannot write",
        path: path.clone(),
        source: e,
    };
    // a diagnostic's files, in the folder
    let io_in = |e: std::io::Error, dir: &PathBuf| Error::Io {
        action: "cannot write the outputs in",
        path: dir.clone(),
        source: e,
    };
    let resume_error = |e: String| resume_error(&out_dir, e);
    let (out, case_toml) = take_folder(control, &out_dir, source_text, resolved_toml)?;

    let mut sim = Simulation::new(scene)?;
    if let Some(c) = &control.resume {
        sim.restore(c).map_err(resume_error)?;
    }
    if gather.is_some() {
        sim.measure_exchange()?;
    }
    let resumed_at = control.resume.as_ref().map(|c| c.step);
    let steps = sim.scene.steps;
    // a resumed run adds its wall time to that of the segments before it, and keeps their
    // checkpoint interval unless told another
    let earlier_wall = control.resume.as_ref().map_or(0.0, |c| c.wall_time_s);
    let wall = || earlier_wall + started.elapsed().as_secs_f64();
    let checkpoint_every = match (&control.resume, control.checkpoint_every) {
        (Some(c), 0) => c.checkpoint_every,
        (_, n) => n,
    };
    let save = |sim: &Simulation| -> Result<(), Error> {
        let bytes = sim
            .checkpoint(&case_toml, checkpoint_every, wall())
            .encode();
        out.write("checkpoint.json", &bytes)
            .map_err(|e| io(e, &out_dir.join("checkpoint.json")))
    };
    let finish = |sim: &Simulation, end: End<'_>| -> Result<Value, Error> {
        for d in &sim.scene.diagnostics {
            d.write(&out).map_err(|e| io_in(e, &out_dir))?;
        }
        let mut summary = summary(sim, case, wall());
        if let Some(m) = summary.as_object_mut() {
            mark_end(m, sim, end, resumed_at);
        }
        let text = serde_json::to_string_pretty(&summary).expect("summary serializes");
        out.write("summary.json", text.as_bytes())
            .map_err(|e| io(e, &out_dir.join("summary.json")))?;
        Ok(summary)
    };
    let flush = |sim: &mut Simulation| -> Result<(), Error> {
        for d in &mut sim.scene.diagnostics {
            d.flush(&out).map_err(|e| io_in(e, &out_dir))?;
        }
        Ok(())
    };
    flush(&mut sim)?;
    while !sim.done() {
        if let Err(e) = sim.step() {
            // nothing lost: the diagnostics took only whole steps, so they are written as
            // they are, with a summary that says where and why the run stopped
            finish(&sim, End::Failed(&e))?;
            return Err(Error::Run(crate::error::RunError {
                stopped: Some(crate::error::Stopped {
                    step: sim.step,
                    time: sim.time(),
                    outputs: out_dir.clone(),
                }),
                ..e
            }));
        }
        if let Some(g) = &mut gather {
            let dt = sim.scene.dt;
            let exchanges = sim.exchange().expect("measured");
            if sim.is_steady() {
                // a steady method's particles carry discharges (real particles a second):
                // every step of every trajectory counts, the sums are already rates
                g.first.add(exchanges, 0.0);
                g.first.time = 1.0;
            } else if sim.time() - dt >= g.split - 1e-9 * dt {
                // (the step that just ended started at time - dt)
                g.second.add(exchanges, dt);
            } else if sim.time() - dt >= g.start - 1e-9 * dt {
                g.first.add(exchanges, dt);
            }
        }
        flush(&mut sim)?;
        progress(sim.step, steps);
        let stop = control
            .stop
            .is_some_and(|s| s.load(std::sync::atomic::Ordering::SeqCst));
        if stop || (checkpoint_every > 0 && sim.step % checkpoint_every == 0) {
            save(&sim)?;
        }
        if stop && !sim.done() {
            finish(&sim, End::Interrupted)?;
            return Err(Error::Interrupted {
                step: sim.step,
                dir: out_dir.clone(),
            });
        }
    }
    let summary = finish(&sim, End::Done)?;
    let warnings = run_warnings(&sim).split_off(sim.scene.warnings.len());
    Ok(RunReport {
        out_dir,
        summary,
        warnings,
    })
}

/// The error of a run that cannot resume from the checkpoint in `out_dir`.
fn resume_error(out_dir: &std::path::Path, e: String) -> Error {
    Error::Run(crate::error::RunError::new(format!(
        "cannot resume from {}: {e}",
        out_dir.join("checkpoint.json").display()
    )))
}

/// Takes the output folder for the run: a fresh run's (empty, or its own earlier outputs,
/// or any with `force`), writing its `case.toml` (the `resolved` text); or, resuming, the
/// folder whose `case.toml` (`source_text`) the checkpoint was written for and whose run
/// is not finished. Gives the folder and the text of the run's `case.toml`.
pub(crate) fn take_folder(
    control: &RunControl<'_>,
    out_dir: &std::path::Path,
    source_text: String,
    resolved: String,
) -> Result<(crate::output::RunFolder, String), Error> {
    let out_dir = out_dir.to_path_buf();
    let resume_error = |e: String| resume_error(&out_dir, e);
    // the text of the run's case.toml, which every checkpoint names by its hash
    let case_toml = match &control.resume {
        Some(c) => {
            c.check_origin(&source_text).map_err(resume_error)?;
            source_text
        }
        None => resolved,
    };
    let how = match control.resume {
        Some(_) => crate::output::Claim::Resume,
        None => crate::output::Claim::Fresh {
            case_toml: &case_toml,
            force: control.force,
        },
    };
    let out = crate::output::claim(&out_dir, how).map_err(|e| match e {
        crate::output::ClaimError::Io(action, path, source) => Error::Io {
            action,
            path,
            source,
        },
        crate::output::ClaimError::Refused(m) => Error::Run(crate::error::RunError::new(m)),
    })?;
    // read while the folder is this run's
    if control.resume.is_some()
        && let Some(s) = finished_summary(&out_dir)
    {
        return Err(resume_error(format!(
            "the run in {} is finished ({s}): there is nothing to resume, and its outputs \
             stay as they are",
            out_dir.display()
        )));
    }
    if control.resume.is_none() {
        out.write("case.toml", case_toml.as_bytes())
            .map_err(|source| Error::Io {
                action: "cannot write",
                path: out_dir.join("case.toml"),
                source,
            })?;
    }
    Ok((out, case_toml))
}

/// Marks in a run's summary `m` how it ended (`interrupted`, or `failed` with the step,
/// the time, the error and what the outputs hold) and the step it resumed from.
fn mark_end(m: &mut Map<String, Value>, sim: &Simulation, end: End<'_>, resumed_at: Option<u64>) {
    if let Some(k) = resumed_at {
        m.insert("resumed_at_step".into(), json!(k));
    }
    match end {
        End::Done => {}
        End::Interrupted => {
            m.insert("interrupted".into(), json!(true));
        }
        End::Failed(e) => {
            m.insert(
                "failed".into(),
                json!({
                    "step": sim.step,
                    "time": sim.time(),
                    "error": e.message,
                    "outputs": format!(
                        "the diagnostics and counts hold the run up to t = {:e} s ({} whole \
                         steps); particles, kinetic_energy_final and momentum_final are the \
                         state where step {} stopped",
                        sim.time(), sim.step, sim.step
                    ),
                }),
            );
        }
    }
}

/// What the `summary.json` in `dir` says of a finished run ("200 steps"), if it is there
/// and the run it describes neither was interrupted nor failed.
fn finished_summary(dir: &std::path::Path) -> Option<String> {
    let text = std::fs::read(dir.join("summary.json")).ok()?;
    let s: Value = serde_json::from_slice(&text).ok()?;
    let m = s.as_object()?;
    if m.contains_key("interrupted") || m.contains_key("failed") {
        return None;
    }
    Some(format!(
        "its summary.json says {} steps done, {} s of wall time",
        m.get("steps").map_or("?".into(), |v| v.to_string()),
        m.get("wall_time_s").map_or("?".into(), |v| v.to_string())
    ))
}

/// How a run ended, for its summary.
#[derive(Clone, Copy)]
enum End<'a> {
    /// Every step done.
    Done,
    /// Stopped between steps by a SIGINT.
    Interrupted,
    /// A step failed with this error.
    Failed(&'a crate::error::RunError),
}

/// The load-time warnings of the scene, and what the run itself found: a steady run
/// (one trajectory per stream tube) that ended with trajectories still in flight has not
/// counted their impacts; and, once every step is done, the diagnostics' own warnings
/// ([`crate::plugin::Diagnostic::warnings`]).
pub fn run_warnings(sim: &Simulation) -> Vec<String> {
    let mut w = sim.scene.warnings.clone();
    if sim.is_steady() && !sim.particles.is_empty() && sim.step >= sim.scene.steps {
        w.push(format!(
            "{} of the steady run's trajectories were still in flight after the last step \
             ({}): the impacts they would still make are missing from the surface statistics; raise [run] steps",
            sim.particles.len(),
            sim.step
        ));
    }
    if sim.step >= sim.scene.steps {
        for d in &sim.scene.diagnostics {
            w.extend(d.warnings());
        }
    }
    w
}

/// The contents of `summary.json`.
fn summary(sim: &Simulation, case: &Case, wall_time: f64) -> Value {
    let fin = sim.particles.totals(&sim.scene.species);
    let v3 = |v: &crate::math::Vec3| json!([v.x, v.y, v.z]);
    let c = &sim.counts;
    let mut m = Map::new();
    m.insert("dusty_version".into(), json!(VERSION));
    m.insert("seed".into(), json!(case.run.seed));
    m.insert("threads".into(), json!(rayon::current_num_threads()));
    m.insert("steps".into(), json!(sim.step));
    m.insert("dt".into(), json!(sim.scene.dt));
    m.insert("steady".into(), json!(sim.is_steady()));
    m.insert("warnings".into(), json!(run_warnings(sim)));
    m.insert("time".into(), json!(sim.time()));
    m.insert("weight".into(), json!(sim.particles.weight));
    m.insert("particles_initial".into(), json!(sim.initial_count));
    m.insert("particles".into(), json!(sim.particles.len()));
    m.insert("injected".into(), json!(c.injected));
    m.insert("removed".into(), json!(c.removed));
    m.insert("pair_collisions".into(), json!(c.pair_collisions));
    m.insert(
        "pair_collisions_real".into(),
        json!(c.pair_collisions as f64 * sim.particles.weight),
    );
    m.insert("wall_collisions".into(), json!(c.wall_collisions));
    m.insert("dissipated_pairs".into(), json!(c.dissipated_pairs));
    m.insert("dissipated_walls".into(), json!(c.dissipated_walls));
    m.insert(
        "kinetic_energy_initial".into(),
        json!(sim.initial.kinetic_energy),
    );
    m.insert("kinetic_energy_final".into(), json!(fin.kinetic_energy));
    m.insert("momentum_initial".into(), v3(&sim.initial.momentum));
    m.insert("momentum_final".into(), v3(&fin.momentum));
    m.insert("wall_time_s".into(), json!(wall_time));
    m.insert(
        "work".into(),
        serde_json::to_value(sim.work.counts()).expect("counts serialize"),
    );
    for d in &sim.scene.diagnostics {
        d.summary(&mut m);
    }
    Value::Object(m)
}
