//! The command line: one file per subcommand, each with its `Args` and its `run`.

use clap::{Parser, Subcommand};

use crate::backend::BackendKind;
use crate::config::Override;

pub mod bench;
pub mod check;
pub mod eval;
pub mod pool;
pub mod render;
pub mod report;
pub mod run;
pub mod scenario;
pub mod sweep;
pub mod trace;
pub mod train;
pub mod view;
pub mod worker;

/// `--backend`, as every command that runs simulations takes it, with the one default.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct BackendArg {
    /// The simulation backend; TraCI, the fastest for whole runs here (docs/performance.md).
    #[arg(id = "backend", long = "backend", value_enum, default_value_t = BackendKind::Traci)]
    pub kind: BackendKind,
}

/// `--set KEY=VALUE`, as every command that loads a scenario takes it.
#[derive(Debug, Clone, clap::Args)]
pub struct SetArgs {
    /// Override a scenario key (traffic.density=1.5) or, for a command that trains, an agent
    /// key (agent.dqn.learning_rate=1e-3); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<Override>,
}

#[derive(Debug, Parser)]
#[command(
    name = "cosim",
    version,
    about = "SUMO co-simulation for the safety of deep RL at road junctions"
)]
pub struct Cli {
    /// More log output (-v debug, -vv trace). RUST_LOG overrides.
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    pub verbose: u8,
    /// Less log output (-q warnings only, -qq errors only).
    #[arg(short, long, global = true, action = clap::ArgAction::Count, conflicts_with = "verbose")]
    pub quiet: u8,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// The main job: train the default agent on the scenario of a network, test it, report.
    Run(run::Args),
    /// Speed figures side by side: raw SUMO, every backend, the C++ and Python reference loops,
    /// episode starts, vectors, learners.
    Bench(bench::Args),
    /// Probe SUMO, libsumo and libtorch, validate scenario files, optionally simulate them.
    Check(check::Args),
    /// Make a scenario for a junction of any SUMO network (`cosim scenario new --net FILE`).
    Scenario(scenario::Args),
    /// Test episodes of a scripted policy or a trained checkpoint; writes episodes.parquet.
    Eval(eval::Args),
    /// Build a scenario's pool of saved traffic states, which episodes start from.
    Pool(pool::Args),
    /// Train a learner (dqn, attn-dqn, multiq-dqn, a2c, ppo) on a scenario.
    Train(train::Args),
    /// Draw one episode decision by decision (GIF or PNG/SVG frames), attention lines included.
    Render(render::Args),
    /// The study's tables (summary.md, summary.parquet) from run folders' episodes.parquet.
    Report(report::Args),
    /// Train and test every cell of a sweep file, N at a time, resumably.
    Sweep(sweep::Args),
    /// Record every vehicle's state at every step of a simulation (CSV), to compare clients.
    Trace(trace::Args),
    /// Play one episode in sumo-gui with the view following the ego (needs a display).
    View(view::Args),
    /// A backend serving its parent over stdin/stdout (started by cosim itself).
    #[command(hide = true)]
    Worker(worker::Args),
}

impl Cli {
    /// The default log filter for the -v/-q flags.
    pub fn log_filter(&self) -> &'static str {
        match (self.verbose, self.quiet) {
            (0, 0) => "info",
            (1, _) => "debug",
            (v, _) if v >= 2 => "trace",
            (_, 1) => "warn",
            _ => "error",
        }
    }
}

pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Bench(args) => bench::run_cli(args),
        Command::Check(args) => check::run(args),
        Command::Run(args) => run::run(args),
        Command::Scenario(args) => scenario::run(args),
        Command::Eval(args) => eval::run(args),
        Command::Pool(args) => pool::run(args),
        Command::Render(args) => render::run(args),
        Command::Report(args) => report::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Trace(args) => trace::run(args),
        Command::Train(args) => train::run(args),
        Command::View(args) => view::run(args),
        Command::Worker(args) => worker::run(args),
    }
}
