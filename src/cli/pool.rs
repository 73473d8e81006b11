//! `cosim pool`: a scenario's pool of saved traffic states (`traffic.start = "pool"`), built
//! into the cache ahead of the runs that start from it (they build it on first use), and the
//! check that its starts measure what warm-up starts measure.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;

use crate::env::pool::pool_of;
use crate::scenario::Scenario;
use crate::study::starts::{compare_starts, table};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// Build every state of the scenario's pool that is not whole in the cache (runs build
    /// the states they start from as they need them); print how many were built, and where.
    Build(BuildArgs),
    /// Play the scripted policies on the same test seeds from warm-up starts and from pool
    /// starts: their rates, the vehicles in view at the first decision, and each difference's p.
    Check(CheckArgs),
}

#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// The scenario file.
    pub scenario: PathBuf,
    /// Test episodes of each policy from each kind of start.
    #[arg(long, default_value_t = 1000)]
    pub episodes: u64,
    /// The policies compared.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "idle,faster,slower,random,sumo"
    )]
    pub policies: Vec<crate::agent::baseline::Baseline>,
    #[command(flatten)]
    pub backend: super::BackendArg,
    #[command(flatten)]
    pub set: super::SetArgs,
}

#[derive(Debug, clap::Args)]
pub struct BuildArgs {
    /// The scenario file.
    pub scenario: PathBuf,
    /// States to build: the first N of the pool (`traffic.pool_size`, which runs use too).
    #[arg(long, value_name = "N")]
    pub size: Option<u32>,
    #[command(flatten)]
    pub backend: super::BackendArg,
    #[command(flatten)]
    pub set: super::SetArgs,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        Command::Build(args) => build(args),
        Command::Check(args) => check(args),
    }
}

fn check(args: CheckArgs) -> anyhow::Result<()> {
    crate::interrupt::install_stop_signals();
    let scenario = Scenario::load(&args.scenario, &args.set.overrides)?;
    let program = std::env::current_exe()?;
    let backend = (args.backend.kind, program.as_path());
    let comparisons = compare_starts(&scenario, &args.policies, backend, args.episodes)?;
    println!(
        "{}: warm-up starts against pool starts, on the same test seeds",
        scenario.scenario.name
    );
    println!("{}", table(&comparisons));
    Ok(())
}

fn build(args: BuildArgs) -> anyhow::Result<()> {
    let mut overrides = args.set.overrides.clone();
    if let Some(size) = args.size {
        overrides.push(format!("traffic.pool_size={size}").parse().map_err(anyhow::Error::msg)?);
    }
    let scenario = Scenario::load(&args.scenario, &overrides)?;
    let pool = pool_of(&scenario)?;
    let size = scenario.scenario.traffic.pool_size;
    let bar = crate::progress::Progress::new(
        u64::from(size),
        "state pool",
        "states",
        "{msg} [{bar:30}] {pos}/{len} states, eta {eta}",
    );
    bar.set_message(format!("state pool of {}", scenario.scenario.name));
    let started = Instant::now();
    let mut backend = args.backend.kind.open()?;
    let filled = pool
        .fill(backend.as_mut(), &scenario, &mut |n| bar.set_position(u64::from(n)))
        .context("building the state pool")?;
    backend.close()?;
    bar.finish_and_clear();
    let took = started.elapsed().as_secs_f64();
    let name = &scenario.scenario.name;
    println!("{name}: {} states found whole, {} built in {took:.1} s", filled.found, filled.built);
    let bytes: u64 = std::fs::read_dir(pool.folder())?
        .flatten()
        .filter_map(|e| e.metadata().ok())
        .map(|m| m.len())
        .sum();
    println!("{:.1} MB in {}", bytes as f64 / 1e6, pool.folder().display());
    Ok(())
}
