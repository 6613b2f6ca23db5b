//! dusty's command line with this crate's plugins linked in:
//! `cargo run -p dusty-custom-sampler --bin dusty-custom -- run cases/box_custom.toml`.

use dusty_custom_sampler as _;

fn main() -> std::process::ExitCode {
    dusty::cli::main()
}
