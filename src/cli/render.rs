//! `cosim render`: one greedy test episode (of a checkpoint, or of a scripted policy) drawn
//! decision by decision, as a GIF or as numbered PNG/SVG frames (see `render`).

use std::path::PathBuf;

use crate::agent::baseline::Baseline;
use crate::agent::policy::Policy;
use crate::env::JunctionEnv;
use crate::env::action::EGO;
use crate::render::{Output, Scene, record};
use crate::scenario::{LoadedScenario, Scenario};
use crate::study::eval::policy;

/// Which episode, played by whom: shared by `render` and `view`.
#[derive(Debug, clap::Args)]
pub struct EpisodeArgs {
    /// A trained agent (greedy).
    #[arg(long, value_name = "FILE", required_unless_present = "policy")]
    pub checkpoint: Option<PathBuf>,
    /// A policy that needs no training.
    #[arg(long, value_enum, conflicts_with = "checkpoint")]
    pub policy: Option<Baseline>,
    #[arg(long, value_name = "FILE")]
    pub scenario: PathBuf,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

impl EpisodeArgs {
    /// The scenario, its policy, and an environment on `backend` (SUMO driving the ego for the
    /// `sumo` policy).
    pub fn open(
        &self,
        backend: Box<dyn crate::backend::Backend>,
    ) -> anyhow::Result<(LoadedScenario, Policy, JunctionEnv)> {
        let scenario = Scenario::load(&self.scenario, &[])?;
        let policy = policy(self.policy, self.checkpoint.as_deref(), true, &scenario)?;
        let mut env = JunctionEnv::new(scenario.clone(), backend);
        if policy.is_sumo_driver() {
            env = env.with_sumo_driver();
        }
        Ok((scenario, policy, env))
    }
}

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub episode: EpisodeArgs,
    /// `episode.gif`, or a folder for numbered PNG and SVG frames.
    #[arg(long, value_name = "PATH")]
    pub out: PathBuf,
    /// Milliseconds per GIF frame.
    #[arg(long, default_value_t = 700)]
    pub frame_delay_ms: u32,
    #[command(flatten)]
    pub backend: super::BackendArg,
    /// Half the width of the view around the junction, metres [default: the observation's
    /// position range + 20 m].
    #[arg(long, value_name = "METRES")]
    pub view_m: Option<f64>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let (scenario, mut policy, mut env) = args.episode.open(args.backend.kind.open()?)?;
    let frames = record(&mut env, &mut policy, args.episode.seed)?;
    env.close()?;
    let view = args.view_m.unwrap_or(scenario.scenario.observation.position_range_m + 20.0);
    let scene = Scene::new(
        &scenario.net,
        &scenario.scenario.ego.route,
        EGO,
        scenario.scenario.sumo.junction_centre_m,
        Some(view),
    );
    let files = scene.render(&frames, &Output::for_path(&args.out), args.frame_delay_ms)?;
    println!(
        "{} frames of {} on {} (seed {}, outcome {}) in {}",
        frames.len(),
        policy.name(),
        scenario.scenario.name,
        args.episode.seed,
        frames.last().and_then(|f| f.outcome.clone()).unwrap_or_default(),
        if files.len() == 1 {
            files[0].display().to_string()
        } else {
            args.out.display().to_string()
        }
    );
    Ok(())
}
