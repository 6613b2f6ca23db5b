//! The `dusty` binary: the command line of [`dusty::cli`] with the built-in plugins.

fn main() -> std::process::ExitCode {
    dusty::cli::main()
}
