//! The `dusty` command line: `dusty run`, `dusty check`, `dusty sweep`, `dusty plot`,
//! `dusty plugins`.
//!
//! It lives in the library so that a crate with its own plugins can ship the same command
//! line with them linked in: `fn main() -> ExitCode { dusty::cli::main() }` in a binary
//! that names the plugin crate.

use crate as dusty;
use clap::{Parser, Subcommand};
use dusty::registry::{self, Kind};
use dusty::runner::{self, RunOptions};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

#[derive(Parser)]
#[command(
    name = "dusty",
    version,
    about = "Particle dynamics in supersonic dusty flows around an obstacle"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case file and write its outputs.
    Run {
        /// The case file (TOML); not with --resume.
        #[arg(required_unless_present = "resume", conflicts_with = "resume")]
        case: Option<PathBuf>,
        /// Go on with the interrupted run in this output folder, from its checkpoint.
        #[arg(long, value_name = "DIR", conflicts_with_all = ["out", "seed"])]
        resume: Option<PathBuf>,
        /// Write checkpoint.json every N steps, N at least 1 (Ctrl-C writes one too; a
        /// resumed run keeps the interval it had).
        #[arg(long, value_name = "N")]
        checkpoint_every: Option<u64>,
        /// Clear an output folder that holds another run's outputs (without it, such a
        /// folder is refused; a folder of an earlier run of the same case is cleared
        /// anyway).
        #[arg(long, conflicts_with = "resume")]
        force: bool,
        /// Output folder (instead of `dir` in `[output]`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads, 1 to 4 per core (default: all cores); results do not depend on
        /// it.
        #[arg(long)]
        threads: Option<usize>,
        /// Process a DEM step's events in speculative batches on every thread
        /// (dem_exact, dem_probe; from 4096 particles, not in a sector): the same bits as
        /// one thread. Off by default: not yet faster on 2 cores (docs/performance.md).
        #[arg(long)]
        event_batches: bool,
        /// Seed of the random streams (instead of [run] seed).
        #[arg(long)]
        seed: Option<u64>,
    },
    /// Read and validate a case file (or a sweep file, every run of it) without running it.
    Check {
        /// The case file (TOML).
        case: PathBuf,
    },
    /// Run one scene with a list of methods and seeds; error against run time in sweep.csv.
    Sweep {
        /// The sweep file (TOML; see the README).
        sweep: PathBuf,
        /// Output folder (default `out/sweep_<name>`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Keep the runs that already finished in the sweep's folder with the same resolved
        /// case (a sweep stopped part way or given new entries goes on); without it every
        /// run is made again.
        #[arg(long)]
        resume: bool,
    },
    /// Draw the figures (PNG and SVG) of a run or sweep folder from its CSVs.
    Plot {
        /// The output folder of a run or a sweep.
        dir: PathBuf,
    },
    /// List every registered plugin by kind.
    Plugins,
}

/// Parses the command line and runs it; the process's exit code (0, 1 for a failed run,
/// 2 for bad input).
pub fn main() -> ExitCode {
    dusty::init();
    let cli = Cli::parse();
    if let Err(e) = registry::check() {
        eprintln!("error: {e}");
        return ExitCode::from(1);
    }
    let result = match cli.command {
        Command::Run {
            case,
            resume,
            checkpoint_every,
            force,
            out,
            threads,
            event_batches,
            seed,
        } => {
            dusty::event_loop::set_speculative_batches(event_batches);
            run(
                case,
                resume,
                checkpoint_every,
                force,
                RunOptions { out, seed },
                threads,
            )
        }
        Command::Check { case } => check(case),
        Command::Sweep {
            sweep,
            out,
            threads,
            resume,
        } => sweep_cmd(sweep, out, threads, resume),
        Command::Plot { dir } => match dusty::plot::plot(&dir) {
            Ok(files) => {
                println!(
                    "{}: {} figures (PNG and SVG)",
                    dir.display(),
                    files.len() / 2
                );
                Ok(())
            }
            Err(e) => Err(dusty::error::Error::Io {
                action: "cannot draw the figures of",
                path: dir,
                source: e,
            }),
        },
        Command::Plugins => {
            plugins();
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

fn check(case: PathBuf) -> Result<(), dusty::error::Error> {
    if dusty::sweep::is_sweep_file(&case) {
        let runs = dusty::sweep::check(&case)?;
        println!("{}: valid sweep of {runs} runs", case.display());
        return Ok(());
    }
    let p = dusty::check(&case)?;
    for w in &p.scene.warnings {
        eprintln!("warning: {w}");
    }
    let c = &p.case;
    let name = |o: Option<&str>| o.unwrap_or("none").to_string();
    let line = format!(
        "domain {}, gas {}, collisions {}, obstacle {}, {} species, {} steps of {:e} s",
        c.domain.typetag_name(),
        name(c.gas.as_ref().map(|g| g.typetag_name())),
        name(c.collisions.as_ref().map(|g| g.typetag_name())),
        name(c.obstacle.as_ref().map(|g| g.typetag_name())),
        p.scene.species.len(),
        p.scene.steps,
        p.scene.dt
    );
    let first = match dusty::try_first_step(p) {
        Ok(dusty::FirstStep::Ran(n)) => format!("its first step runs ({n} particles)"),
        Ok(dusty::FirstStep::TooBig(n)) => format!(
            "its first step not tried: it starts with {n:.3e} particles, above {:e}",
            dusty::CHECK_STEP_PARTICLES
        ),
        Err(e) => {
            eprintln!(
                "error: {}: the run would stop in its first step:",
                case.display()
            );
            return Err(e);
        }
    };
    println!("{}: valid. {line}; {first}", case.display());
    Ok(())
}

/// Bad input on the command line (exit code 2): the option and what is allowed.
fn bad_option(message: String) -> dusty::error::Error {
    dusty::error::Error::Input(dusty::input::InputError::new(
        "the command line",
        None,
        None,
        &message,
    ))
}

/// The most worker threads a core: the workers spin between the stages of a step, so
/// many more threads than cores only wait on each other.
const THREADS_PER_CORE: usize = 4;

fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool, dusty::error::Error> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = threads.unwrap_or(cores);
    let most = THREADS_PER_CORE * cores;
    if threads == 0 || threads > most {
        return Err(bad_option(format!(
            "--threads {threads}: must lie in 1 to {most} ({THREADS_PER_CORE} a core on \
             this machine's {cores}); results are the same for any thread count, and more \
             threads than cores only wait on each other"
        )));
    }
    Ok(rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| dusty::error::RunError::new(format!("cannot start {threads} threads: {e}")))?)
}

fn sweep_cmd(
    file: PathBuf,
    out: Option<PathBuf>,
    threads: Option<usize>,
    resume: bool,
) -> Result<(), dusty::error::Error> {
    pool(threads)?.install(|| {
        let r = dusty::sweep::sweep(&file, out.as_deref(), resume)?;
        println!(
            "{}: {} runs; {}",
            file.display(),
            r.runs,
            r.out_dir.join("sweep.csv").display()
        );
        Ok(())
    })
}

/// Set by the SIGINT handler; the run loop stops after the current step.
static STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

fn run(
    case: Option<PathBuf>,
    resume: Option<PathBuf>,
    checkpoint_every: Option<u64>,
    force: bool,
    mut opts: RunOptions,
    threads: Option<usize>,
) -> Result<(), dusty::error::Error> {
    if checkpoint_every == Some(0) {
        return Err(bad_option(
            "--checkpoint-every 0: must be at least 1 (steps between checkpoints); leave it \
             out for no checkpoints but Ctrl-C's"
                .into(),
        ));
    }
    let (case, checkpoint) = match resume {
        None => (case.expect("clap requires a case without --resume"), None),
        Some(dir) => {
            let c = dusty::checkpoint::read(&dir.join("checkpoint.json"))?;
            opts.out = Some(dir.clone());
            (dir.join("case.toml"), Some(c))
        }
    };
    // a second Ctrl-C while the checkpoint is written ends the process at once
    let _ = ctrlc::set_handler(|| {
        if STOP.swap(true, std::sync::atomic::Ordering::SeqCst) {
            std::process::exit(130);
        }
    });
    let control = runner::RunControl {
        checkpoint_every: checkpoint_every.unwrap_or(0),
        force,
        stop: Some(&STOP),
        resume: checkpoint,
    };
    pool(threads)?.install(|| {
        let loaded = dusty::input::load(&case)?;
        let prepared = runner::prepare(loaded, &opts, false)?;
        for w in &prepared.scene.warnings {
            eprintln!("warning: {w}");
        }
        let mut progress = Progress::new();
        let report = runner::run_with(prepared, &control, &mut |s, n| progress.update(s, n));
        progress.finish();
        let report = report?;
        for w in &report.warnings {
            eprintln!("warning: {w}");
        }
        let s = &report.summary;
        println!(
            "{}: {} steps, {} particles, {} pair and {} wall collisions, {:.2} s; outputs in {}",
            case.display(),
            s["steps"],
            s["particles"],
            s["pair_collisions"],
            s["wall_collisions"],
            s["wall_time_s"].as_f64().unwrap_or(0.0),
            report.out_dir.display()
        );
        Ok(())
    })
}

/// A progress bar on a terminal for runs longer than a second; plain lines at every
/// tenth of the run otherwise.
struct Progress {
    start: Instant,
    tty: bool,
    bar: Option<ProgressBar>,
    last_tenth: u64,
}

impl Progress {
    fn new() -> Self {
        Self {
            start: Instant::now(),
            tty: std::io::stderr().is_terminal(),
            bar: None,
            last_tenth: 0,
        }
    }

    fn update(&mut self, step: u64, steps: u64) {
        let late = self.start.elapsed() > Duration::from_secs(1);
        if self.tty {
            if self.bar.is_none() && late {
                let bar = ProgressBar::new(steps);
                bar.set_style(
                    ProgressStyle::with_template(
                        "{bar:40} {pos}/{len} steps, {elapsed} (eta {eta})",
                    )
                    .expect("valid template"),
                );
                self.bar = Some(bar);
            }
            if let Some(b) = &self.bar {
                b.set_position(step);
            }
        } else {
            let tenth = step * 10 / steps.max(1);
            if tenth > self.last_tenth {
                self.last_tenth = tenth;
                if late {
                    eprintln!(
                        "step {step}/{steps} ({}%), {:.1} s",
                        tenth * 10,
                        self.start.elapsed().as_secs_f64()
                    );
                }
            }
        }
    }

    fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}

fn plugins() {
    for kind in Kind::ALL {
        let list: Vec<_> = registry::plugins()
            .into_iter()
            .filter(|p| p.kind == kind)
            .collect();
        println!("{}:", kind.label());
        if list.is_empty() {
            println!("  (none registered)");
        }
        for p in list {
            println!("  {:<18} {}", p.name, p.summary);
        }
    }
}
