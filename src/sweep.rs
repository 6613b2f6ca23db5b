//! `dusty sweep SWEEP.toml`: one scene run with a list of collision methods and
//! parameters, each with several seeds, and the error of every run against a reference
//! method, next to its cost, in `sweep.csv`.
//!
//! A sweep file:
//!
//! ```toml
//! case = "box_dem_inelastic.toml"   # the scene, relative to this file
//! seeds = [1, 2, 3]                 # for every entry that gives none
//! set = { "run.steps" = 100 }       # optional: keys of the case replaced for every run
//!
//! [reference]                       # default: the case's own [collisions]
//! name = "dem_exact"
//! # from = ["../out/run_s1", "../out/run_s2"]   # or: finished runs of the case, read
//!
//! [[runs]]
//! name = "dem_probe"
//! collisions = { type = "dem_probe", model = { type = "hard_sphere", restitution = 0.5 } }
//! vary = { factor = [2, 5, 10] }    # one run per value (a product over several keys)
//! ```
//!
//! Each run is the case with its `[collisions]` table replaced (and `vary` applied), its
//! seed set, in `DIR/runs/NNN_name_sSEED/` with all its usual outputs. `sweep.csv` has one
//! row per run:
//!
//! `role,method,detector,parameters,seed,wall_s,cpu_s,peak_mem_bytes,particles,collisions,
//! collisions_real,err_intensity,err_normal_velocity,err_energy_flux,err_dissipated,
//! err_collisions,err_collisions_near,err_collisions_away,err_angles`
//!
//! - `role`: `reference`, `run`, or `noise_floor` (the last row);
//! - `wall_s` (s), `cpu_s` (user + system time of the process over the run, s; from
//!   /proc, NaN elsewhere), `peak_mem_bytes` (the process's peak resident set over the run:
//!   reset before it through /proc/self/clear_refs; NaN where that is not possible);
//! - the errors, against the mean of the reference runs: relative L2 norms
//!   ||a - a_ref|| / ||a_ref|| over the surface bands (intensity, normal velocity, energy
//!   flux; empty without a `surface` output) and over the angle histogram's fractions, and
//!   relative differences |a - a_ref| / |a_ref| of the dissipated energy (pairs and walls),
//!   the real pair collisions, and those near and away from the surface (a steady run,
//!   `trajectories`, has no dissipated energy to compare: its weights are rates);
//! - a reference given `from` finished run folders (relative to the sweep file) is read,
//!   not run: each folder must hold a finished run (`summary.json` without `interrupted`
//!   or `failed`) of the sweep's case (its `case.toml` equal to the case after `set`, but
//!   for `[output]` and the seed); its seed, wall time and outputs are the folder's (no
//!   CPU time or peak memory), and its CSV, JSON and TOML files are copied under `runs/`;
//!   for a reference that takes hours, such as full-scale DEM;
//! - a reference run is compared with the mean of the other reference runs, and the
//!   `noise_floor` row is the mean of those errors: what seed-to-seed scatter alone gives
//!   (slightly above what a run against the mean of all would see: the leave-one-out mean
//!   is over one run fewer).

use crate as dusty;
use dusty::error::{Error, RunError};
use dusty::input::{InputError, LoadedCase};
use dusty::runner::{self, RunOptions};
use serde_json::Value as Json;
use std::path::{Path, PathBuf};
use std::time::Instant;
use toml::{Table, Value};

/// The columns of `sweep.csv`.
pub const COLUMNS: &str = "role,method,detector,parameters,seed,wall_s,cpu_s,peak_mem_bytes,particles,collisions,collisions_real,err_intensity,err_normal_velocity,err_energy_flux,err_dissipated,err_collisions,err_collisions_near,err_collisions_away,err_angles";

/// Number of error columns (the last ones of [`COLUMNS`]).
const ERRORS: usize = 8;

/// One method of a sweep before `vary` is expanded.
#[derive(Clone, Debug)]
struct Entry {
    key: String,
    name: String,
    collisions: Option<Table>,
    vary: Vec<(String, Vec<Value>)>,
    seeds: Vec<u64>,
    /// Finished run folders to read the reference from (the reference only).
    from: Vec<PathBuf>,
}

/// One run to make.
#[derive(Clone, Debug)]
struct Job {
    reference: bool,
    /// Where the sweep file gives it: `reference` or `runs[k]`.
    key: String,
    name: String,
    collisions: Option<Table>,
    parameters: String,
    seed: u64,
    /// The finished run folder it is read from, instead of running it.
    from: Option<PathBuf>,
}

/// What a run gave.
#[derive(Clone, Debug)]
struct Outcome {
    job: Job,
    detector: String,
    wall_s: f64,
    cpu_s: f64,
    peak_mem: f64,
    particles: f64,
    collisions: f64,
    m: Measures,
}

/// The outputs compared between runs.
#[derive(Clone, Debug, Default)]
struct Measures {
    intensity: Option<Vec<f64>>,
    normal_velocity: Option<Vec<f64>>,
    energy_flux: Option<Vec<f64>>,
    dissipated: f64,
    collisions_real: f64,
    near: Option<f64>,
    away: Option<f64>,
    angles: Option<Vec<f64>>,
}

fn bad(file: &Path, key: &str, message: impl Into<String>) -> Error {
    InputError::new(
        file.display().to_string(),
        None,
        (!key.is_empty()).then(|| key.to_string()),
        &message.into(),
    )
    .into()
}

fn seeds_of(file: &Path, key: &str, v: Option<&Value>) -> Result<Option<Vec<u64>>, Error> {
    let Some(v) = v else { return Ok(None) };
    let list = v
        .as_array()
        .ok_or_else(|| bad(file, key, "must be a list of seeds (non-negative integers)"))?;
    let mut out = Vec::new();
    for s in list {
        match s.as_integer() {
            Some(i) if i >= 0 => out.push(i as u64),
            _ => {
                return Err(bad(
                    file,
                    key,
                    format!("seeds are non-negative integers, got {s}"),
                ));
            }
        }
    }
    if out.is_empty() {
        return Err(bad(file, key, "must hold at least one seed"));
    }
    Ok(Some(out))
}

fn entry(file: &Path, key: &str, t: &Table, seeds: &[u64]) -> Result<Entry, Error> {
    let known: &[&str] = if key == "reference" {
        &["name", "collisions", "vary", "seeds", "from"]
    } else {
        &["name", "collisions", "vary", "seeds"]
    };
    for k in t.keys() {
        if !known.contains(&k.as_str()) {
            return Err(bad(
                file,
                &format!("{key}.{k}"),
                format!("unknown key; known: {}", known.join(", ")),
            ));
        }
    }
    let dir = file
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let from: Vec<PathBuf> = match t.get("from") {
        None => Vec::new(),
        Some(Value::String(s)) => vec![dir.join(s)],
        Some(Value::Array(a)) if !a.is_empty() && a.iter().all(Value::is_str) => a
            .iter()
            .filter_map(Value::as_str)
            .map(|s| dir.join(s))
            .collect(),
        Some(_) => {
            return Err(bad(
                file,
                &format!("{key}.from"),
                "must be a folder of a finished run, or a non-empty list of them (relative to \
                 the sweep file)",
            ));
        }
    };
    if !from.is_empty() {
        if let Some(k) = ["collisions", "vary", "seeds"]
            .iter()
            .find(|k| t.contains_key(**k))
        {
            return Err(bad(
                file,
                &format!("{key}.{k}"),
                "a reference read `from` finished runs is the case's own method with the \
                 runs' seeds: no `collisions`, `vary` or `seeds` beside it",
            ));
        }
    }
    let name = match t.get("name") {
        Some(Value::String(s)) => s.clone(),
        Some(_) => return Err(bad(file, &format!("{key}.name"), "must be a string")),
        None => {
            return Err(bad(
                file,
                &format!("{key}.name"),
                "missing: name the method",
            ));
        }
    };
    let collisions = match t.get("collisions") {
        Some(Value::Table(c)) => Some(c.clone()),
        Some(_) => return Err(bad(file, &format!("{key}.collisions"), "must be a table")),
        None => None,
    };
    let mut vary = Vec::new();
    match t.get("vary") {
        Some(Value::Table(v)) => {
            if collisions.is_none() {
                return Err(bad(
                    file,
                    &format!("{key}.vary"),
                    "needs a `collisions` table to vary",
                ));
            }
            for (k, vals) in v {
                let list = vals.as_array().filter(|a| !a.is_empty()).ok_or_else(|| {
                    bad(
                        file,
                        &format!("{key}.vary.{k}"),
                        "must be a non-empty list of values",
                    )
                })?;
                vary.push((k.clone(), list.clone()));
            }
        }
        Some(_) => {
            return Err(bad(
                file,
                &format!("{key}.vary"),
                "must be a table of lists",
            ));
        }
        None => {}
    }
    let seeds = seeds_of(file, &format!("{key}.seeds"), t.get("seeds"))?.unwrap_or(seeds.to_vec());
    Ok(Entry {
        key: key.to_string(),
        name,
        collisions,
        vary,
        seeds,
        from,
    })
}

/// The jobs of an entry: the product of its `vary` lists, times its seeds.
fn expand(e: &Entry, reference: bool) -> Vec<Job> {
    if !e.from.is_empty() {
        // the seeds are the runs' own (read when the folders are checked)
        return e
            .from
            .iter()
            .enumerate()
            .map(|(k, d)| Job {
                reference,
                key: format!("{}.from[{k}]", e.key),
                name: e.name.clone(),
                collisions: None,
                parameters: String::new(),
                seed: 0,
                from: Some(d.clone()),
            })
            .collect();
    }
    let mut combos: Vec<(Table, Vec<String>)> =
        vec![(e.collisions.clone().unwrap_or_default(), Vec::new())];
    for (k, vals) in &e.vary {
        let mut next = Vec::new();
        for (t, p) in &combos {
            for v in vals {
                let mut t = t.clone();
                t.insert(k.clone(), v.clone());
                let mut p = p.clone();
                let shown = match v {
                    Value::String(s) => s.clone(),
                    other => other.to_string(),
                };
                p.push(format!("{k}={shown}"));
                next.push((t, p));
            }
        }
        combos = next;
    }
    let mut jobs = Vec::new();
    for (t, p) in combos {
        for &seed in &e.seeds {
            jobs.push(Job {
                reference,
                key: e.key.clone(),
                name: e.name.clone(),
                collisions: e.collisions.as_ref().map(|_| t.clone()),
                parameters: p.join(" "),
                seed,
                from: None,
            });
        }
    }
    jobs
}

/// Sets `path` (dotted keys) in `t` to `v`.
fn set_path(t: &mut Table, path: &str, v: Value) -> Result<(), String> {
    let mut parts: Vec<&str> = path.split('.').collect();
    let last = parts
        .pop()
        .filter(|s| !s.is_empty())
        .ok_or("an empty key")?;
    let mut cur = t;
    for p in parts {
        let next = cur
            .entry(p.to_string())
            .or_insert_with(|| Value::Table(Table::new()));
        cur = next
            .as_table_mut()
            .ok_or_else(|| format!("`{p}` is not a table"))?;
    }
    cur.insert(last.to_string(), v);
    Ok(())
}

/// The process's user + system CPU time (s), from /proc/self/stat (100 ticks per second,
/// Linux's USER_HZ); NaN where there is no /proc.
fn cpu_seconds() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // fields after the command name in parentheses: state is field 3, utime 14, stime 15
    let Some(rest) = s.rfind(')').map(|i| &s[i + 2..]) else {
        return f64::NAN;
    };
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| {
        f.get(i)
            .and_then(|x| x.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    (tick(11) + tick(12)) / 100.0
}

/// Resets the peak resident set (true if it could).
fn reset_peak_memory() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// The peak resident set since the last reset (bytes), from /proc/self/status.
fn peak_memory() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|k| k.parse::<f64>().ok())
            })
        })
        .map_or(f64::NAN, |kb| kb * 1024.0)
}

fn measures(dir: &Path, summary: &Json) -> Measures {
    let num = |k: &str| summary.get(k).and_then(Json::as_f64);
    let surface = dir.join("surface.csv");
    // a steady run's weights are rates: its dissipation is a power, not an energy
    let steady = summary.get("steady").and_then(Json::as_bool) == Some(true);
    Measures {
        intensity: crate::plot::numbers(&surface, "intensity"),
        normal_velocity: crate::plot::numbers(&surface, "normal_velocity"),
        energy_flux: crate::plot::numbers(&surface, "energy_flux"),
        dissipated: if steady {
            f64::NAN
        } else {
            num("dissipated_pairs").unwrap_or(0.0) + num("dissipated_walls").unwrap_or(0.0)
        },
        collisions_real: num("pair_collisions_real").unwrap_or(f64::NAN),
        near: num("collisions_near_surface_real"),
        away: num("collisions_away_real"),
        angles: crate::plot::numbers(&dir.join("collision_angles.csv"), "fraction"),
    }
}

fn mean_vec(list: &[&Option<Vec<f64>>]) -> Option<Vec<f64>> {
    let first = list.first()?.as_ref()?;
    let mut m = vec![0.0; first.len()];
    for v in list {
        let v = v.as_ref()?;
        if v.len() != m.len() {
            return None;
        }
        for (a, b) in m.iter_mut().zip(v) {
            *a += b / list.len() as f64;
        }
    }
    Some(m)
}

fn mean_opt(list: &[Option<f64>]) -> Option<f64> {
    let v: Option<Vec<f64>> = list.iter().copied().collect();
    let v = v?;
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// The mean of several runs' measures.
fn mean(ms: &[&Measures]) -> Measures {
    let k = ms.len() as f64;
    Measures {
        intensity: mean_vec(&ms.iter().map(|m| &m.intensity).collect::<Vec<_>>()),
        normal_velocity: mean_vec(&ms.iter().map(|m| &m.normal_velocity).collect::<Vec<_>>()),
        energy_flux: mean_vec(&ms.iter().map(|m| &m.energy_flux).collect::<Vec<_>>()),
        dissipated: ms.iter().map(|m| m.dissipated).sum::<f64>() / k,
        collisions_real: ms.iter().map(|m| m.collisions_real).sum::<f64>() / k,
        near: mean_opt(&ms.iter().map(|m| m.near).collect::<Vec<_>>()),
        away: mean_opt(&ms.iter().map(|m| m.away).collect::<Vec<_>>()),
        angles: mean_vec(&ms.iter().map(|m| &m.angles).collect::<Vec<_>>()),
    }
}

/// ||a - b|| / ||b||; NaN when either is missing or b is zero.
fn rel_l2(a: &Option<Vec<f64>>, b: &Option<Vec<f64>>) -> f64 {
    match (a, b) {
        (Some(a), Some(b)) if a.len() == b.len() => {
            let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
            let n: f64 = b.iter().map(|y| y * y).sum();
            if n > 0.0 { (d / n).sqrt() } else { f64::NAN }
        }
        _ => f64::NAN,
    }
}

fn rel(a: f64, b: f64) -> f64 {
    if b != 0.0 {
        (a - b).abs() / b.abs()
    } else {
        f64::NAN
    }
}

fn errors(m: &Measures, r: &Measures) -> [f64; ERRORS] {
    let opt = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => rel(a, b),
        _ => f64::NAN,
    };
    [
        rel_l2(&m.intensity, &r.intensity),
        rel_l2(&m.normal_velocity, &r.normal_velocity),
        rel_l2(&m.energy_flux, &r.energy_flux),
        rel(m.dissipated, r.dissipated),
        rel(m.collisions_real, r.collisions_real),
        opt(m.near, r.near),
        opt(m.away, r.away),
        rel_l2(&m.angles, &r.angles),
    ]
}

/// A CSV field: quoted when it holds a comma or a quote; NaN written empty.
/// The case table without what may differ between runs of one scene: `[output]` and
/// `run.seed`.
fn scene_of(t: &Table) -> Table {
    let mut t = t.clone();
    t.remove("output");
    if let Some(Value::Table(run)) = t.get_mut("run") {
        run.remove("seed");
    }
    t
}

/// Checks that `dir` holds a finished run of the sweep's case (`base`: after `set`,
/// resolved as a run folder keeps it; `[output]` and the seed aside) and returns its seed. `file` and `key` name the sweep
/// entry in errors.
fn finished_run(
    file: &Path,
    key: &str,
    dir: &Path,
    base: &Table,
    case_path: &Path,
) -> Result<u64, Error> {
    let shown = dir.display();
    let summary = dir.join("summary.json");
    let text = std::fs::read_to_string(&summary).map_err(|e| {
        bad(
            file,
            key,
            format!(
                "cannot read {}: {e}; run the reference first (`dusty run {} --out {shown}`)",
                summary.display(),
                case_path.display()
            ),
        )
    })?;
    let s: Json = serde_json::from_str(&text)
        .map_err(|e| bad(file, key, format!("{} is not JSON: {e}", summary.display())))?;
    for k in ["interrupted", "failed"] {
        if s.get(k).is_some() {
            return Err(bad(
                file,
                key,
                format!(
                    "the run in {shown} did not finish ({k}): resume it with `dusty run --resume {shown}`"
                ),
            ));
        }
    }
    let case_text = std::fs::read_to_string(dir.join("case.toml"))
        .map_err(|e| bad(file, key, format!("cannot read {shown}/case.toml: {e}")))?;
    let theirs: Table = case_text.parse().map_err(|e: toml::de::Error| {
        bad(
            file,
            key,
            format!("{shown}/case.toml is not TOML: {}", e.message()),
        )
    })?;
    let (a, b) = (scene_of(&theirs), scene_of(base));
    if a != b {
        let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
        keys.sort();
        keys.dedup();
        let differ: Vec<&str> = keys
            .into_iter()
            .filter(|k| a.get(*k) != b.get(*k))
            .map(|k| k.as_str())
            .collect();
        return Err(bad(
            file,
            key,
            format!(
                "{shown} holds a run of another scene: its case.toml differs from {} (with the \
                 sweep's `set`) in [{}]",
                case_path.display(),
                differ.join("], [")
            ),
        ));
    }
    s.get("seed")
        .and_then(Json::as_u64)
        .ok_or_else(|| bad(file, key, format!("{} has no `seed`", summary.display())))
}

/// The outcome of a finished run in `dir`, read: its measures, wall time, particles and
/// collisions from its outputs (no CPU time or peak memory: NaN); its CSV, JSON and TOML
/// files copied into `copy` (the sweep's run folder), for the figures.
fn read_run(dir: &Path, copy: &Path, base: &Table, job: Job) -> Result<Outcome, Error> {
    let io = |e: std::io::Error| RunError::new(format!("cannot copy {}: {e}", dir.display()));
    let text = std::fs::read_to_string(dir.join("summary.json")).map_err(io)?;
    let s: Json = serde_json::from_str(&text)
        .map_err(|e| RunError::new(format!("{}/summary.json: {e}", dir.display())))?;
    std::fs::create_dir_all(copy).map_err(io)?;
    for e in std::fs::read_dir(dir).map_err(io)? {
        let p = e.map_err(io)?.path();
        let small = p
            .extension()
            .and_then(|x| x.to_str())
            .is_some_and(|x| ["csv", "json", "toml"].contains(&x));
        if small && p.is_file() {
            std::fs::copy(&p, copy.join(p.file_name().unwrap_or_default())).map_err(io)?;
        }
    }
    let detector = base
        .get("collisions")
        .and_then(|c| c.get("type"))
        .and_then(Value::as_str)
        .unwrap_or("none")
        .to_string();
    let wall_s = s
        .get("wall_time_s")
        .and_then(Json::as_f64)
        .unwrap_or(f64::NAN);
    Ok(outcome(
        job,
        detector,
        (wall_s, f64::NAN, f64::NAN),
        dir,
        &s,
    ))
}

fn field(s: &str) -> String {
    if s.contains(',') || s.contains('"') {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

fn slug(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// What a sweep wrote.
#[derive(Debug)]
pub struct SweepReport {
    /// The sweep's folder.
    pub out_dir: PathBuf,
    /// Runs made (reference ones included).
    pub runs: usize,
    /// The text of `sweep.csv`.
    pub csv: String,
}

/// Runs the sweep in `path`, into `out` (default `out/sweep_<file stem>`), printing one
/// line per run. With `resume`, a run whose folder already holds a finished run of the
/// same resolved case (its `case.toml` equal, byte for byte, to this run's), with the cost
/// the sweep recorded beside it (`sweep_run.json`), is kept instead of run again: a sweep
/// stopped part way, or extended by new entries, goes on where it was.
pub fn sweep(path: &Path, out: Option<&Path>, resume: bool) -> Result<SweepReport, Error> {
    sweep_or_check(path, out, Mode::Run { resume })
}

/// What [`sweep_or_check`] does.
#[derive(Clone, Copy, Debug)]
enum Mode {
    /// Resolve and check every run, run none.
    Check,
    /// Run the sweep; keep finished runs of the same case with `resume`.
    Run { resume: bool },
}

/// The file beside each run's outputs in which the sweep keeps what it measured of the run.
const COST_FILE: &str = "sweep_run.json";

/// The outcome of a finished run in `dir` with summary `s`, given what the sweep measured
/// of it: wall time (s), CPU time (s) and peak memory (bytes), NaN where unknown.
fn outcome(
    job: Job,
    detector: String,
    (wall_s, cpu_s, peak_mem): (f64, f64, f64),
    dir: &Path,
    s: &Json,
) -> Outcome {
    let get = |k: &str| s.get(k).and_then(Json::as_f64).unwrap_or(f64::NAN);
    Outcome {
        job,
        detector,
        wall_s,
        cpu_s,
        peak_mem,
        particles: get("particles"),
        collisions: get("pair_collisions"),
        m: measures(dir, s),
    }
}

/// The outcome of a run the sweep made earlier in `dir`, when that folder holds a finished
/// run of exactly `case_toml` and its cost file; `None` otherwise (the run is made again).
fn kept_run(dir: &Path, case_toml: &str, job: &Job, detector: &str) -> Option<Outcome> {
    let read = |name: &str| std::fs::read_to_string(dir.join(name)).ok();
    if read("case.toml")? != case_toml {
        return None;
    }
    let s: Json = serde_json::from_str(&read("summary.json")?).ok()?;
    if s.get("interrupted").is_some() || s.get("failed").is_some() {
        return None;
    }
    let cost: Json = serde_json::from_str(&read(COST_FILE)?).ok()?;
    let f = |k: &str| cost.get(k).and_then(Json::as_f64).unwrap_or(f64::NAN);
    let measured = (f("wall_s"), f("cpu_s"), f("peak_mem_bytes"));
    Some(outcome(
        job.clone(),
        detector.to_string(),
        measured,
        dir,
        &s,
    ))
}

/// Reads a sweep file and checks every run of it without running any (what `dusty check`
/// does with a sweep file); the number of runs.
pub fn check(path: &Path) -> Result<usize, Error> {
    Ok(sweep_or_check(path, None, Mode::Check)?.runs)
}

/// Whether a TOML file is a sweep file: it has a top-level `case` key.
pub fn is_sweep_file(path: &Path) -> bool {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| t.parse::<Table>().ok())
        .is_some_and(|t| t.contains_key("case") && !t.contains_key("run"))
}

/// The text of `sweep.csv` for the runs' outcomes (the reference runs among them, named
/// `reference_name`): one row a run with its errors against the mean of the reference
/// runs (a reference run against the mean of the others), and the noise floor.
fn sweep_csv(outcomes: &[Outcome], reference_name: &str) -> String {
    let refs: Vec<usize> = (0..outcomes.len())
        .filter(|&i| outcomes[i].job.reference)
        .collect();
    let all_refs = mean(&refs.iter().map(|&i| &outcomes[i].m).collect::<Vec<_>>());
    let mut rows = Vec::new();
    let mut floor = [0.0; ERRORS];
    let mut floor_n = 0;
    for (i, o) in outcomes.iter().enumerate() {
        let err = if o.job.reference {
            let others: Vec<&Measures> = refs
                .iter()
                .filter(|&&j| j != i)
                .map(|&j| &outcomes[j].m)
                .collect();
            if others.is_empty() {
                [f64::NAN; ERRORS]
            } else {
                let e = errors(&o.m, &mean(&others));
                for (f, x) in floor.iter_mut().zip(e) {
                    *f += x;
                }
                floor_n += 1;
                e
            }
        } else {
            errors(&o.m, &all_refs)
        };
        let mut row = vec![
            if o.job.reference { "reference" } else { "run" }.to_string(),
            field(&o.job.name),
            o.detector.clone(),
            field(&o.job.parameters),
            o.job.seed.to_string(),
            num(o.wall_s),
            num(o.cpu_s),
            num(o.peak_mem),
            num(o.particles),
            num(o.collisions),
            num(o.m.collisions_real),
        ];
        row.extend(err.iter().map(|&x| num(x)));
        rows.push(row.join(","));
    }
    let mut last = vec![
        "noise_floor".to_string(),
        field(reference_name),
        String::new(),
        String::new(),
        String::new(),
    ];
    last.extend(std::iter::repeat_n(String::new(), 6));
    last.extend(floor.iter().map(|&f| {
        if floor_n > 0 {
            num(f / floor_n as f64)
        } else {
            String::new()
        }
    }));
    rows.push(last.join(","));
    format!("{COLUMNS}\n{}\n", rows.join("\n"))
}

/// Makes one run of a sweep (its folder `run_dir` cleared first) and measures it: wall
/// time, CPU time and peak memory, kept beside its outputs for `--resume`
/// ([`COST_FILE`]), and its outputs' measures.
fn run_job(
    prepared: runner::Prepared,
    job: Job,
    detector: String,
    label: &str,
    run_dir: &Path,
) -> Result<Outcome, Error> {
    let peak_ok = reset_peak_memory();
    let cpu0 = cpu_seconds();
    let clock = Instant::now();
    // the sweep owns its run folders: a run of an earlier, changed sweep is cleared
    let control = runner::RunControl {
        force: true,
        ..runner::RunControl::default()
    };
    let report = runner::run_with(prepared, &control, &mut |_, _| {})?;
    let wall_s = clock.elapsed().as_secs_f64();
    for w in &report.warnings {
        eprintln!("warning: {label}: {w}");
    }
    let cpu_s = cpu_seconds() - cpu0;
    let peak_mem = if peak_ok { peak_memory() } else { f64::NAN };
    // non-finite values are written as null
    let cost = serde_json::json!({
        "wall_s": wall_s,
        "cpu_s": cpu_s,
        "peak_mem_bytes": peak_mem,
    });
    let file = run_dir.join(COST_FILE);
    dusty::output::write_atomic(&file, format!("{cost:#}\n").as_bytes())
        .map_err(|e| RunError::new(format!("cannot write {}: {e}", file.display())))?;
    let measured = (wall_s, cpu_s, peak_mem);
    Ok(outcome(job, detector, measured, run_dir, &report.summary))
}

/// A sweep file read and checked: the scene's case file, its table with the sweep's `set`
/// applied, the reference and the runs expanded into jobs (the reference's first).
struct SweepFile {
    case_path: PathBuf,
    base: Table,
    reference: Entry,
    jobs: Vec<Job>,
}

/// Reads the sweep file `path`: its keys, its case, `set`, `reference` and `runs`; no
/// run is prepared.
fn read_sweep(path: &Path) -> Result<SweepFile, Error> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad(path, "", format!("cannot read the sweep file: {e}")))?;
    let doc: Table = text
        .parse()
        .map_err(|e: toml::de::Error| bad(path, "", format!("invalid TOML: {}", e.message())))?;
    for k in doc.keys() {
        if !["case", "seeds", "set", "reference", "runs"].contains(&k.as_str()) {
            return Err(bad(
                path,
                k,
                "unknown key; known: case, seeds, set, reference, runs",
            ));
        }
    }
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let case_path = match doc.get("case") {
        Some(Value::String(s)) => dir.join(s),
        _ => {
            return Err(bad(
                path,
                "case",
                "missing: the case file of the scene (a string)",
            ));
        }
    };
    let seeds = seeds_of(path, "seeds", doc.get("seeds"))?.unwrap_or(vec![1]);
    let base_text = std::fs::read_to_string(&case_path).map_err(|e| {
        bad(
            path,
            "case",
            format!("cannot read {}: {e}", case_path.display()),
        )
    })?;
    let mut base: Table = base_text.parse().map_err(|e: toml::de::Error| {
        bad(&case_path, "", format!("invalid TOML: {}", e.message()))
    })?;
    if let Some(set) = doc.get("set") {
        let set = set
            .as_table()
            .ok_or_else(|| bad(path, "set", "must be a table of dotted keys"))?;
        for (k, v) in set {
            set_path(&mut base, k, v.clone()).map_err(|m| bad(path, &format!("set.{k}"), m))?;
        }
    }
    let reference = match doc.get("reference") {
        Some(Value::Table(t)) => entry(path, "reference", t, &seeds)?,
        Some(_) => return Err(bad(path, "reference", "must be a table")),
        None => Entry {
            key: "reference".into(),
            name: "reference".into(),
            collisions: None,
            vary: Vec::new(),
            seeds: seeds.clone(),
            from: Vec::new(),
        },
    };
    if !reference.vary.is_empty() {
        return Err(bad(
            path,
            "reference.vary",
            "the reference is one method: no `vary`",
        ));
    }
    let mut jobs = expand(&reference, true);
    if let Some(runs) = doc.get("runs") {
        let runs = runs
            .as_array()
            .ok_or_else(|| bad(path, "runs", "must be an array of tables ([[runs]])"))?;
        for (i, r) in runs.iter().enumerate() {
            let key = format!("runs[{i}]");
            let t = r
                .as_table()
                .ok_or_else(|| bad(path, &key, "must be a table"))?;
            jobs.extend(expand(&entry(path, &key, t, &seeds)?, false));
        }
    }
    Ok(SweepFile {
        case_path,
        base,
        reference,
        jobs,
    })
}

/// A job checked before any runs: its case text, the label its errors carry, its
/// resolved case, its options and its run folder (the texts empty for a job read from a
/// finished run).
type Checked = (String, String, String, RunOptions, PathBuf);

/// What the check of a sweep's jobs reads: the sweep file, its case file and case, and the
/// sweep's output folder.
struct Checking<'a> {
    path: &'a Path,
    case_path: &'a PathBuf,
    base: &'a Table,
    out_dir: &'a Path,
}

impl Checking<'_> {
    /// The case of the text (its errors labelled `label`), as if read from the case file.
    fn load(&self, text: &str, label: &str) -> Result<LoadedCase, Error> {
        Ok(LoadedCase {
            case: dusty::input::parse(text, label)?,
            path: self.case_path.clone(),
            text: text.to_string(),
        })
    }

    /// Checks job `i` (preparing its case, or reading the finished run it is taken from,
    /// whose seed it then gets).
    fn check(&self, i: usize, job: &mut Job) -> Result<Checked, Error> {
        if let Some(d) = &job.from {
            // the run folder keeps the case resolved (every default filled in): compare
            // with the sweep's case resolved alike
            let text = toml::to_string(self.base)
                .map_err(|e| RunError::new(format!("cannot write a case: {e}")))?;
            let opts = RunOptions {
                out: Some(d.clone()),
                seed: None,
            };
            let prepared = runner::prepare(
                self.load(&text, &self.case_path.display().to_string())?,
                &opts,
                true,
            )?;
            let resolved: Table = prepared
                .resolved_toml
                .parse()
                .map_err(|e: toml::de::Error| RunError::new(format!("the resolved case: {e}")))?;
            job.seed = finished_run(self.path, &job.key, d, &resolved, self.case_path)?;
            let opts = RunOptions {
                out: Some(d.clone()),
                seed: Some(job.seed),
            };
            let run_dir =
                self.out_dir
                    .join("runs")
                    .join(format!("{i:03}_{}_s{}", slug(&job.name), job.seed));
            return Ok((String::new(), String::new(), String::new(), opts, run_dir));
        }
        let mut t = self.base.clone();
        if let Some(c) = &job.collisions {
            t.insert("collisions".into(), Value::Table(c.clone()));
        }
        let text =
            toml::to_string(&t).map_err(|e| RunError::new(format!("cannot write a case: {e}")))?;
        // errors name the case, the run and the sweep file, without a line: the case
        // text here is the sweep's rewrite of the file
        let label = format!(
            "{}, as run `{}`{} of sweep {} ({})",
            self.case_path.display(),
            job.name,
            if job.parameters.is_empty() {
                String::new()
            } else {
                format!(" {}", job.parameters)
            },
            self.path.display(),
            job.key
        );
        let relabel = |e: Error| match e {
            Error::Input(mut i) => {
                i.file = label.clone();
                i.line = None;
                Error::Input(i)
            }
            other => other,
        };
        let run_dir = self.out_dir.join("runs").join(format!(
            "{i:03}_{}_{}s{}",
            slug(&job.name),
            if job.parameters.is_empty() {
                String::new()
            } else {
                format!("{}_", slug(&job.parameters))
            },
            job.seed
        ));
        let opts = RunOptions {
            out: Some(run_dir.clone()),
            seed: Some(job.seed),
        };
        let resolved = runner::prepare(self.load(&text, &label).map_err(relabel)?, &opts, true)
            .map_err(relabel)?
            .resolved_toml;
        Ok((text, label, resolved, opts, run_dir))
    }
}

fn sweep_or_check(path: &Path, out: Option<&Path>, mode: Mode) -> Result<SweepReport, Error> {
    dusty::init();
    let SweepFile {
        case_path,
        base,
        reference,
        mut jobs,
    } = read_sweep(path)?;
    let stem = path
        .file_stem()
        .map_or("sweep".into(), |s| s.to_string_lossy().into_owned());
    let out_dir = out.map_or_else(
        || PathBuf::from("out").join(format!("sweep_{stem}")),
        Path::to_path_buf,
    );
    // check every job before running any
    let sweep = Checking {
        path,
        case_path: &case_path,
        base: &base,
        out_dir: &out_dir,
    };
    let cases = jobs
        .iter_mut()
        .enumerate()
        .map(|(i, job)| sweep.check(i, job))
        .collect::<Result<Vec<_>, _>>()?;
    let load = |text: &str, label: &str| sweep.load(text, label);

    let n = jobs.len();
    let Mode::Run { resume } = mode else {
        return Ok(SweepReport {
            out_dir,
            runs: n,
            csv: String::new(),
        });
    };
    std::fs::create_dir_all(out_dir.join("runs"))
        .map_err(|e| RunError::new(format!("cannot create {}: {e}", out_dir.display())))?;
    let mut outcomes = Vec::new();
    for (k, (job, (text, label, resolved, opts, run_dir))) in
        jobs.into_iter().zip(cases).enumerate()
    {
        if let Some(d) = &job.from {
            // read, not run: its small outputs copied into the sweep's folder, for the
            // figures
            let o = read_run(d, &run_dir, &base, job.clone())?;
            eprintln!(
                "sweep {}/{n}: {} seed {}: read from {}",
                k + 1,
                job.name,
                job.seed,
                d.display()
            );
            outcomes.push(o);
            continue;
        }
        let loaded = load(&text, &label)?;
        let detector = loaded
            .case
            .collisions
            .as_ref()
            .map_or("none".to_string(), |c| c.typetag_name().to_string());
        if resume {
            if let Some(o) = kept_run(&run_dir, &resolved, &job, &detector) {
                eprintln!(
                    "sweep {}/{n}: {} {} seed {}: kept (finished in {})",
                    k + 1,
                    job.name,
                    job.parameters,
                    job.seed,
                    run_dir.display()
                );
                outcomes.push(o);
                continue;
            }
        }
        let prepared = runner::prepare(loaded, &opts, false)?;
        let o = run_job(prepared, job, detector, &label, &run_dir)?;
        eprintln!(
            "sweep {}/{n}: {} {} seed {}: {:.2} s, {} collisions",
            k + 1,
            o.job.name,
            o.job.parameters,
            o.job.seed,
            o.wall_s,
            o.collisions
        );
        outcomes.push(o);
    }

    let csv = sweep_csv(&outcomes, &reference.name);
    dusty::output::write_atomic(&out_dir.join("sweep.csv"), csv.as_bytes())
        .map_err(|e| RunError::new(format!("cannot write sweep.csv: {e}")))?;
    crate::plot::plot(&out_dir)
        .map_err(|e| RunError::new(format!("cannot draw the figures: {e}")))?;
    Ok(SweepReport {
        out_dir,
        runs: n,
        csv,
    })
}
