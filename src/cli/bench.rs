//! `cosim bench`: the project's speed figures measured side by side in one run (see `bench`).

use std::path::PathBuf;

use anyhow::Context;

use crate::bench::{BenchOptions, GROUPS, run, table};
use crate::scenario::Scenario;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[arg(long, value_name = "FILE", default_value = "scenarios/intersection.toml")]
    pub scenario: PathBuf,
    /// Also write the figures with the machine's description as JSON.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// A few decisions per figure, once each: checks that everything runs (seconds).
    #[arg(long)]
    pub quick: bool,
    /// Repetitions of each figure (median and spread).
    #[arg(long, default_value_t = 5)]
    pub repeats: usize,
    /// Decisions per repetition.
    #[arg(long, default_value_t = 650)]
    pub decisions: u64,
    /// Only these groups of figures (comma-separated).
    #[arg(long, value_delimiter = ',', value_parser = clap::builder::PossibleValuesParser::new(GROUPS))]
    pub only: Vec<String>,
    /// A Python interpreter with PyTorch: the DQN gradient steps are also measured in PyTorch
    /// eager (scripts/reference/torch_dqn_step.py) and compared.
    #[arg(long, value_name = "PYTHON")]
    pub torch_python: Option<PathBuf>,
}

pub fn run_cli(args: Args) -> anyhow::Result<()> {
    /// The pool of the pool-start figures (built ahead, unmeasured): a state for each of the
    /// eval group's 200 test episodes; with `--quick`, for its 10.
    const POOL_SIZE: u32 = 400;
    const QUICK_POOL_SIZE: u32 = 20;
    let scenario = Scenario::load(&args.scenario, &[])?;
    let program = std::env::current_exe().context("locating the cosim binary")?;
    let repo = std::env::current_dir()?;
    let options = if args.quick {
        BenchOptions {
            only: args.only,
            decisions: 20,
            repeats: 1,
            train_episodes: 2,
            pool_size: QUICK_POOL_SIZE,
            program,
            repo,
            torch_python: args.torch_python,
        }
    } else {
        BenchOptions {
            only: args.only,
            decisions: args.decisions,
            repeats: args.repeats,
            train_episodes: 60,
            pool_size: POOL_SIZE,
            program,
            repo,
            torch_python: args.torch_python,
        }
    };
    let report = run(&scenario, &options, &|what| tracing::info!("measuring {what}"))?;
    print!("{}", table(&report));
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&report)?;
        crate::atomic_file::write_atomically(path, |w| w.write_all(text.as_bytes()))?;
        println!("figures written to {}", path.display());
    }
    Ok(())
}
