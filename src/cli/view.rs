//! `cosim view`: the same episode as `cosim render`, played in sumo-gui over TraCI for a
//! person at a display: the warm-up at full speed, then the view zoomed in on the ego and
//! following it at the chosen pace, the final state held until the window is closed.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;

use crate::backend::gui::{AtEnd, GuiOptions};
use crate::backend::traci::TraciBackend;
use crate::cli::render::EpisodeArgs;
use crate::render::record;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub episode: EpisodeArgs,
    /// Milliseconds between simulation steps once the ego drives (the warm-up runs at full
    /// speed).
    #[arg(long, default_value_t = 100.0)]
    pub delay_ms: f64,
    /// Half the view's shorter side around the ego, metres.
    #[arg(long, value_name = "METRES", default_value_t = 30.0)]
    pub view_m: f64,
    /// Close sumo-gui when the episode ends [default: keep the final state on screen until
    /// the window is closed].
    #[arg(long)]
    pub exit: bool,
    /// A folder for a PNG of the view at the start and after each decision (0000.png,
    /// 0001.png, ...: frames for a video).
    #[arg(long, value_name = "DIR")]
    pub screenshots: Option<PathBuf>,
    /// sumo-gui's window size in pixels [default: sumo-gui's own].
    #[arg(long, value_name = "WIDTH,HEIGHT", value_parser = window_size)]
    pub window_size: Option<(u32, u32)>,
}

/// `WIDTH,HEIGHT` in pixels, both positive.
fn window_size(text: &str) -> Result<(u32, u32), String> {
    let bad = || format!("{text:?} is not WIDTH,HEIGHT in pixels (e.g. 1280,800)");
    let (width, height) = text.split_once(',').ok_or_else(bad)?;
    let pixels = |s: &str| s.trim().parse::<u32>().ok().filter(|&p| p > 0).ok_or_else(bad);
    Ok((pixels(width)?, pixels(height)?))
}

pub fn run(args: Args) -> anyhow::Result<()> {
    ensure_display(&args.episode)?;
    let options = gui_options(&args)?;
    let hold = options.at_end == AtEnd::Hold;
    let (_, mut policy, mut env) = args.episode.open(Box::new(TraciBackend::gui(options)?))?;
    let frames = record(&mut env, &mut policy, args.episode.seed)?;
    println!(
        "{} decisions, outcome {}",
        frames.len() - 1,
        frames.last().and_then(|f| f.outcome.clone()).unwrap_or_default()
    );
    if hold {
        println!(
            "sumo-gui keeps the final state on screen (answer its question with No to keep the \
             view); close its window to finish (--exit closes it at the end)"
        );
    }
    env.close()?;
    if let Some(dir) = &args.screenshots {
        println!("screenshots in {}", dir.display());
    }
    Ok(())
}

fn ensure_display(episode: &EpisodeArgs) -> anyhow::Result<()> {
    let has_display = ["DISPLAY", "WAYLAND_DISPLAY"]
        .iter()
        .any(|v| std::env::var_os(v).is_some_and(|d| !d.is_empty()));
    anyhow::ensure!(
        has_display,
        "cosim view opens sumo-gui and needs a display, but neither DISPLAY nor WAYLAND_DISPLAY is set. \
         On a machine without one, draw the episode instead: cosim render --scenario {} --seed {} --out episode.gif",
        episode.scenario.display(),
        episode.seed
    );
    Ok(())
}

/// The options checked, the screenshots' folder made (sumo-gui gets its absolute path).
fn gui_options(args: &Args) -> anyhow::Result<GuiOptions> {
    anyhow::ensure!(
        args.delay_ms.is_finite() && args.delay_ms >= 0.0,
        "--delay-ms {} is not a number of milliseconds (0 or more)",
        args.delay_ms
    );
    anyhow::ensure!(
        args.view_m.is_finite() && args.view_m > 0.0,
        "--view-m {} is not a positive number of metres",
        args.view_m
    );
    let screenshots = match &args.screenshots {
        Some(dir) => {
            std::fs::create_dir_all(dir).with_context(|| {
                format!("cannot make the screenshots' folder {}", dir.display())
            })?;
            Some(std::path::absolute(dir)?)
        }
        None => None,
    };
    Ok(GuiOptions {
        delay: Duration::from_secs_f64(args.delay_ms / 1000.0),
        view_m: args.view_m,
        at_end: if args.exit { AtEnd::Exit } else { AtEnd::Hold },
        screenshots,
        window: args.window_size,
    })
}
