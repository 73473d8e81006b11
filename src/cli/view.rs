//! `cosim view`: the same episode as `cosim render`, played in sumo-gui over TraCI with the
//! view following the ego, for a person at a display.

use std::path::PathBuf;

use crate::agent::baseline::Baseline;
use crate::backend::traci::TraciBackend;
use crate::cli::eval::{Policy, trained};
use crate::cli::render::record;
use crate::env::JunctionEnv;
use crate::scenario::Scenario;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[arg(long, value_name = "FILE", required_unless_present = "policy")]
    pub checkpoint: Option<PathBuf>,
    #[arg(long, value_enum, conflicts_with = "checkpoint")]
    pub policy: Option<Baseline>,
    #[arg(long, value_name = "FILE")]
    pub scenario: PathBuf,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Milliseconds sumo-gui waits between simulation steps.
    #[arg(long, default_value_t = 100.0)]
    pub delay_ms: f64,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let has_display = ["DISPLAY", "WAYLAND_DISPLAY"].iter().any(|v| std::env::var_os(v).is_some_and(|d| !d.is_empty()));
    anyhow::ensure!(
        has_display,
        "cosim view opens sumo-gui and needs a display, but neither DISPLAY nor WAYLAND_DISPLAY is set. \
         On a machine without one, draw the episode instead: cosim render --scenario {} --seed {} --out episode.gif",
        args.scenario.display(),
        args.seed
    );
    let scenario = Scenario::load(&args.scenario, &[])?;
    let mut policy = match (&args.checkpoint, args.policy) {
        (Some(weights), _) => trained(weights, &scenario)?,
        (None, Some(b)) => Policy::Baseline(b),
        (None, None) => unreachable!("clap requires --checkpoint or --policy"),
    };
    let mut env = JunctionEnv::new(scenario, Box::new(TraciBackend::gui(args.delay_ms)?));
    if matches!(policy, Policy::Baseline(Baseline::Sumo)) {
        env = env.with_sumo_driver();
    }
    let frames = record(&mut env, &mut policy, args.seed)?;
    println!("{} decisions, outcome {}", frames.len() - 1, frames.last().and_then(|f| f.outcome.clone()).unwrap_or_default());
    env.close()?;
    Ok(())
}
