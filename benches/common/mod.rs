//! Helpers shared by the benchmarks (each bench includes this with `mod common;`).

#![allow(dead_code)]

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
