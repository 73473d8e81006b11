//! `cosim pool`: a scenario's pool of saved traffic states (`traffic.start = "pool"`), built
//! into the cache ahead of the runs that start from it (they build it on first use), and the
//! check that its starts measure what warm-up starts measure.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;

use crate::env::pool::{StatePool, cache_root, folder_of, pool_of};
use crate::scenario::Scenario;
use crate::study::starts::{compare_starts, table};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// Build the scenario's pool unless a whole one is cached (a damaged one is rebuilt); print
    /// its folder, size and build time.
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
    /// States in the pool (`traffic.pool_size`; runs find it with the same key).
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
    let folder = folder_of(&scenario, &cache_root())?;
    let pool = match StatePool::open(&scenario, &folder) {
        Some(pool) => {
            println!("{}: a whole pool was found in the cache", scenario.scenario.name);
            Arc::new(pool)
        }
        None => {
            let started = Instant::now();
            let mut backend = args.backend.kind.open()?;
            let pool = pool_of(backend.as_mut(), &scenario).context("building the state pool")?;
            backend.close()?;
            let took = started.elapsed().as_secs_f64();
            println!("{}: the pool was built in {took:.1} s", scenario.scenario.name);
            pool
        }
    };
    let bytes: u64 = std::fs::read_dir(pool.folder())?
        .flatten()
        .filter_map(|e| e.metadata().ok())
        .map(|m| m.len())
        .sum();
    println!(
        "{} states, {:.1} MB, in {}",
        pool.size(),
        bytes as f64 / 1e6,
        pool.folder().display()
    );
    Ok(())
}
