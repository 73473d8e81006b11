//! `cosim train`: trains one of the study's learners on a scenario, writing the run folder
//! (resolved scenario and configuration, episodes.parquet, checkpoints); `--resume DIR`
//! continues a run from its last checkpoint.

use std::path::PathBuf;

use anyhow::Context;

use crate::agent::{AgentConfig, Algo};
use crate::backend::BackendKind;
use crate::config::Override;
use crate::metrics::Rates;
use crate::scenario::Scenario;
use crate::train::{RunConfig, TrainConfig, Trainer};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[arg(long, value_name = "FILE", required_unless_present = "resume")]
    pub scenario: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t = Algo::AttnDqn)]
    pub algo: Algo,
    #[arg(long, default_value_t = 1000)]
    pub episodes: u64,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The run folder.
    #[arg(long, value_name = "DIR", required_unless_present = "resume")]
    pub out: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t = BackendKind::Libsumo)]
    pub backend: BackendKind,
    /// Episodes between numbered checkpoints.
    #[arg(long, default_value_t = 500)]
    pub checkpoint_every: u64,
    /// Override a scenario key (traffic.density=1.5) or an agent key (agent.dqn.learning_rate=1e-3).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<Override>,
    /// Continue the run in this folder from its last checkpoint (its settings are reused).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["scenario", "out", "overrides"])]
    pub resume: Option<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let program = std::env::current_exe().context("locating the cosim binary for worker processes")?;
    let (mut trainer, out) = match &args.resume {
        Some(dir) => (Trainer::resume(dir, &program)?, dir.clone()),
        None => {
            let (agent_overrides, scenario_overrides): (Vec<Override>, Vec<Override>) =
                args.overrides.iter().cloned().partition(|o| o.key.first().is_some_and(|k| k == "agent"));
            let scenario_file = args.scenario.as_ref().expect("clap requires --scenario");
            let scenario = Scenario::load(scenario_file, &scenario_overrides)?;
            let agent = agent_config(&agent_overrides)?;
            let run = RunConfig {
                algo: args.algo,
                episodes: args.episodes,
                seed: args.seed,
                backend: args.backend,
                checkpoint_every: args.checkpoint_every,
            };
            let out = args.out.clone().expect("clap requires --out");
            (Trainer::create(scenario, TrainConfig { run, agent }, &out, &program)?, out)
        }
    };
    trainer.run()?;
    let rates = Rates::of(&trainer.records()[trainer.records().len().saturating_sub(crate::train::ROLLING)..]);
    println!(
        "trained {} episodes; the last {}: collision {:.1}%, success {:.1}%, freezing {:.1}%",
        trainer.records().len(),
        rates.episodes,
        rates.collision,
        rates.success,
        rates.freezing
    );
    println!("run folder {} (checkpoints/last.safetensors, checkpoints/best.safetensors, episodes.parquet)", out.display());
    Ok(())
}

/// The study's agent settings with `agent.…` overrides applied (unknown keys refused).
fn agent_config(overrides: &[Override]) -> anyhow::Result<AgentConfig> {
    let mut table = toml::Table::try_from(AgentConfig::default())?;
    for o in overrides {
        let mut here = &mut table;
        let (last, parents) = o.key[1..].split_last().with_context(|| format!("--set {o}: name a key under agent."))?;
        for part in parents {
            here = here
                .get_mut(part)
                .and_then(toml::Value::as_table_mut)
                .with_context(|| format!("--set {o}: agent has no table {part:?} (tables: dqn, a2c, ppo)"))?;
        }
        here.insert(last.clone(), o.value.clone());
    }
    AgentConfig::deserialize(table).context("agent settings after --set")
}

use serde::Deserialize as _;
