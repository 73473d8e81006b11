//! `cosim render`: one greedy test episode (of a checkpoint, or of a scripted policy) drawn
//! decision by decision, as a GIF or as numbered PNG/SVG frames (see `render`).

use std::path::PathBuf;

use rand::SeedableRng;

use crate::agent::baseline::Baseline;
use crate::backend::BackendKind;
use crate::cli::eval::{Policy, trained};
use crate::env::JunctionEnv;
use crate::env::action::EGO;
use crate::render::{Frame, Output, Scene};
use crate::scenario::{LoadedScenario, Scenario};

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
    pub fn open(&self, backend: Box<dyn crate::backend::Backend>) -> anyhow::Result<(LoadedScenario, Policy, JunctionEnv)> {
        let scenario = Scenario::load(&self.scenario, &[])?;
        let policy = match (&self.checkpoint, self.policy) {
            (Some(weights), _) => trained(weights, &scenario)?,
            (None, Some(b)) => Policy::Baseline(b),
            (None, None) => unreachable!("clap requires --checkpoint or --policy"),
        };
        let mut env = JunctionEnv::new(scenario.clone(), backend);
        if matches!(policy, Policy::Baseline(Baseline::Sumo)) {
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
    #[arg(long, value_enum, default_value_t = BackendKind::Libsumo)]
    pub backend: BackendKind,
    /// Half the width of the view around the junction, metres [default: the observation's
    /// position range + 20 m].
    #[arg(long, value_name = "METRES")]
    pub view_m: Option<f64>,
}

/// Plays one episode of `seed` with `policy` and records a frame per decision, plus the last.
pub fn record(env: &mut JunctionEnv, policy: &mut Policy, seed: u64) -> anyhow::Result<Vec<Frame>> {
    let actions = env.scenario().scenario.actions.set.clone();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (mut obs, _) = env.reset(seed)?;
    let (mut frames, mut reward, mut time) = (Vec::new(), 0.0, 0.0);
    loop {
        let vehicles = env.vehicles()?;
        let speed = env.ego().map_or(0.0, |e| e.speed);
        let action = policy.act(&actions, &obs, &mut rng);
        let attention = policy
            .attention(&obs)
            .map(|heads| {
                heads.into_iter().map(|w| obs.ids.iter().zip(w).filter_map(|(id, w)| id.clone().map(|id| (id, w))).collect()).collect()
            })
            .unwrap_or_default();
        frames.push(Frame {
            time_s: time,
            action: format!("{:?}", actions[action]),
            ego_speed_mps: speed,
            reward_so_far: reward,
            outcome: None,
            vehicles,
            attention,
            observation: Some(obs.clone()),
        });
        let step = env.step(action)?;
        reward += step.reward;
        time = step.info.time_s;
        obs = step.obs;
        if step.terminated || step.truncated {
            frames.push(Frame {
                time_s: time,
                action: "–".into(),
                ego_speed_mps: step.info.ego_speed_mps,
                reward_so_far: reward,
                outcome: step.info.outcome.map(|o| o.as_str().to_owned()),
                vehicles: env.vehicles()?,
                attention: Vec::new(),
                observation: None,
            });
            return Ok(frames);
        }
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let (scenario, mut policy, mut env) = args.episode.open(args.backend.open()?)?;
    let frames = record(&mut env, &mut policy, args.episode.seed)?;
    env.close()?;
    let view = args.view_m.unwrap_or(scenario.scenario.observation.position_range_m + 20.0);
    let scene = Scene::new(&scenario.net, &scenario.scenario.ego.route, EGO, Some(view));
    let files = scene.render(&frames, &Output::for_path(&args.out), args.frame_delay_ms).map_err(|e| anyhow::anyhow!("drawing {}: {e}", args.out.display()))?;
    println!(
        "{} frames of {} on {} (seed {}, outcome {}) in {}",
        frames.len(),
        policy.name(),
        scenario.scenario.name,
        args.episode.seed,
        frames.last().and_then(|f| f.outcome.clone()).unwrap_or_default(),
        if files.len() == 1 { files[0].display().to_string() } else { args.out.display().to_string() }
    );
    Ok(())
}
