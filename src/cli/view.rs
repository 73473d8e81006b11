//! `cosim view`: the same episode as `cosim render`, played in sumo-gui over TraCI with the
//! view following the ego, for a person at a display.

use crate::backend::traci::TraciBackend;
use crate::cli::render::EpisodeArgs;
use crate::render::record;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub episode: EpisodeArgs,
    /// Milliseconds sumo-gui waits between simulation steps.
    #[arg(long, default_value_t = 100.0)]
    pub delay_ms: f64,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let has_display = ["DISPLAY", "WAYLAND_DISPLAY"]
        .iter()
        .any(|v| std::env::var_os(v).is_some_and(|d| !d.is_empty()));
    anyhow::ensure!(
        has_display,
        "cosim view opens sumo-gui and needs a display, but neither DISPLAY nor WAYLAND_DISPLAY is set. \
         On a machine without one, draw the episode instead: cosim render --scenario {} --seed {} --out episode.gif",
        args.episode.scenario.display(),
        args.episode.seed
    );
    let (_, mut policy, mut env) =
        args.episode.open(Box::new(TraciBackend::gui(args.delay_ms)?))?;
    let frames = record(&mut env, &mut policy, args.episode.seed)?;
    println!(
        "{} decisions, outcome {}",
        frames.len() - 1,
        frames.last().and_then(|f| f.outcome.clone()).unwrap_or_default()
    );
    env.close()?;
    Ok(())
}
