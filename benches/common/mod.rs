//! Helpers shared by the benchmarks (each bench includes this with `mod common;`).

#![allow(dead_code)]

#[path = "../../tests/common/boxes.rs"]
pub mod boxes;

/// The median of `v` (the upper one for an even count).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The comma-separated numbers after `flag` on the command line (`--sizes 1e5,1e6`), if
/// given.
pub fn list_arg(flag: &str) -> Option<Vec<f64>> {
    let args: Vec<String> = std::env::args().collect();
    let k = args.iter().position(|a| a == flag)?;
    let list = args.get(k + 1).expect("a list after the flag");
    Some(
        list.split(',')
            .map(|x| x.trim().parse().expect("a number"))
            .collect(),
    )
}

/// Resident memory of this process (bytes): (now, the peak since the last
/// [`reset_peak`]), from `/proc/self/status` (`VmRSS`, `VmHWM`); NaN where not known.
pub fn resident() -> (f64, f64) {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|k| k.parse::<f64>().ok())
            .map_or(f64::NAN, |kb| kb * 1024.0)
    };
    (field("VmRSS:"), field("VmHWM:"))
}

/// Resets the peak of [`resident`] to the resident memory now (Linux).
pub fn reset_peak() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// The simulation of the case `text`, written to a scratch folder named after `tag` and
/// this process (its outputs go there too).
pub fn simulation(text: &str, tag: &str) -> dusty::sim::Simulation {
    let dir = std::env::temp_dir().join(format!("dusty-bench-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("case.toml");
    std::fs::write(&path, text).unwrap();
    let loaded = dusty::input::load(&path).unwrap();
    let opts = dusty::runner::RunOptions {
        out: Some(dir.join("out")),
        seed: None,
    };
    let p = dusty::runner::prepare(loaded, &opts, false).unwrap();
    dusty::sim::Simulation::new(p.scene).unwrap()
}
