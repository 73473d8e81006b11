//! `cosim run --net FILE`: the main job. Picks the scenario that uses the network, trains the
//! default agent (attention-DQN) with a preset sized for about 15 minutes on a 2-core machine,
//! tests the best checkpoint with the study's protocol (trials × 100 episodes on fixed test
//! seeds), writes the report, and says where everything is.

use std::path::{Path, PathBuf};

use anyhow::Context;

use crate::agent::Algo;
use crate::backend::BackendKind;
use crate::config::Override;
use crate::scenario::Scenario;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// A SUMO network that a scenario in scenarios/ uses (e.g. sumo_nets/roundabout.net.xml).
    #[arg(long, value_name = "FILE")]
    pub net: PathBuf,
    /// Training episodes (the preset takes about 15 minutes on 2 cores and shows learning).
    #[arg(long, default_value_t = 10_000)]
    pub episodes: u64,
    /// Test trials of 100 episodes each.
    #[arg(long, default_value_t = 10)]
    pub trials: u32,
    #[arg(long, value_enum, default_value_t = Algo::AttnDqn)]
    pub algo: Algo,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The run folder [default: results/<scenario>-<algo>-s<seed>].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t = BackendKind::Libsumo)]
    pub backend: BackendKind,
    /// Override a scenario or agent key (repeatable), as for `cosim train`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<Override>,
    /// Where the scenario files are.
    #[arg(long, default_value = "scenarios", value_name = "DIR")]
    pub scenarios: PathBuf,
}

/// The scenario file in `dir` whose network is `net`.
pub fn scenario_for_net(dir: &Path, net: &Path) -> anyhow::Result<PathBuf> {
    let wanted = std::fs::canonicalize(net).with_context(|| format!("--net {}: no such file", net.display()))?;
    let mut known = Vec::new();
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("no scenario folder {} here", dir.display()))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    entries.sort();
    for path in entries {
        let Ok(loaded) = Scenario::load(&path, &[]) else { continue };
        let net_of = std::fs::canonicalize(&loaded.scenario.sumo.net).unwrap_or_default();
        if net_of == wanted {
            return Ok(path);
        }
        known.push(format!("{} (net {})", path.display(), loaded.scenario.sumo.net.display()));
    }
    anyhow::bail!(
        "no scenario in {} uses the network {}. The scenarios there: {}. To use this network, copy a \
         scenario file, point its sumo.net (and sumo.routes) at it, set the ego's route, start \
         and goal on its edges, and check it with `cosim check <file>`",
        dir.display(),
        net.display(),
        if known.is_empty() { "none".into() } else { known.join("; ") }
    )
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let scenario_file = scenario_for_net(&args.scenarios, &args.net)?;
    let name = Scenario::load(&scenario_file, &[])?.scenario.name;
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from(format!("results/{name}-{}-s{}", args.algo.name(), args.seed)));
    println!("cosim run: {} ({}), {} training episodes of {}, then {} test trials", name, scenario_file.display(), args.episodes, args.algo.name(), args.trials);
    super::train::run(super::train::Args {
        scenario: Some(scenario_file.clone()),
        algo: args.algo,
        episodes: args.episodes,
        seed: args.seed,
        out: Some(out.clone()),
        backend: args.backend,
        checkpoint_every: args.episodes.div_ceil(5).max(1),
        overrides: args.overrides.clone(),
        resume: None,
    })?;
    let best = out.join("checkpoints/best.safetensors");
    let checkpoint = if best.is_file() { best } else { out.join("checkpoints/last.safetensors") };
    let scenario_overrides = args.overrides.iter().filter(|o| o.key.first().is_none_or(|k| k != "agent")).cloned().collect();
    super::eval::run(super::eval::Args {
        scenario: scenario_file,
        policy: None,
        checkpoint: Some(checkpoint.clone()),
        greedy: false,
        episodes: 100,
        trials: args.trials,
        seed: args.seed,
        out: out.join("test"),
        backend: args.backend,
        overrides: scenario_overrides,
    })?;
    // The report shows what a user looks at first: the run's training figure beside the test table.
    super::report::run(super::report::Args { inputs: vec![out.clone()], out: Some(out.join("report")) })?;
    println!("\nrun folder {}:", out.display());
    println!("  training episodes   {}", out.join("episodes.parquet").display());
    println!("  checkpoints         {} (tested: {})", out.join("checkpoints").display(), checkpoint.display());
    println!("  test episodes       {}", out.join("test/episodes.parquet").display());
    println!("  report              {}", out.join("report/summary.md").display());
    Ok(())
}
