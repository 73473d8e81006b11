//! `cosim eval`: test episodes of a policy that needs no training or of a trained agent
//! (greedy, from a checkpoint), as the study's test protocol runs them (T trials × N episodes on fixed test seeds), written to
//! `DIR/episodes.parquet` with a summary of the outcome rates.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use rand::SeedableRng;

use crate::agent::baseline::Baseline;
use crate::agent::{AgentConfig, Algo, Learner, checkpoint};
use crate::env::observation::Observation;
use crate::scenario::{Action, LoadedScenario};
use crate::train::TrainConfig;
use crate::backend::BackendKind;
use crate::config::Override;
use crate::env::{JunctionEnv, Player};
use crate::metrics::{EpisodeRecord, Rates, RunLabels, write_episodes};
use crate::progress::Progress;
use crate::scenario::Scenario;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[arg(long, value_name = "FILE")]
    pub scenario: PathBuf,
    /// A policy that needs no training.
    #[arg(long, value_enum, required_unless_present = "checkpoint", conflicts_with = "checkpoint")]
    pub policy: Option<Baseline>,
    /// A trained agent: a `.safetensors` checkpoint of `cosim train`. DQN variants act
    /// greedily; A2C and PPO sample their policy, as the study tested them.
    #[arg(long, value_name = "FILE")]
    pub checkpoint: Option<PathBuf>,
    /// A2C and PPO take their most likely action instead of sampling it.
    #[arg(long, requires = "checkpoint")]
    pub greedy: bool,
    /// Episodes per trial.
    #[arg(long, default_value_t = 100)]
    pub episodes: u64,
    #[arg(long, default_value_t = 1)]
    pub trials: u32,
    /// The run's seed: episode seeds (and so the traffic) follow from it.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The output folder (episodes.parquet goes there).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    #[arg(long, value_enum, default_value_t = BackendKind::Libsumo)]
    pub backend: BackendKind,
    /// Override a scenario key, e.g. --set traffic.density=1.5 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<Override>,
}

/// The seed of test episode `episode` of trial `trial`: a fixed list for every policy (so all
/// see the same traffic), disjoint from training seeds, which count up from the run seed.
pub fn test_seed(seed: u64, trial: u32, episodes_per_trial: u64, episode: u64) -> u64 {
    (1 << 40) + seed.wrapping_mul(1 << 24) + u64::from(trial) * episodes_per_trial + episode
}

/// How often the table is rewritten during a long evaluation (a crash loses at most these).
const FLUSH_EVERY: usize = 100;

/// What chooses the actions.
pub enum Policy {
    Baseline(Baseline),
    /// `sampled`: actions drawn from the policy (A2C, PPO by default), else the greedy ones.
    Trained { learner: Box<Learner>, algo: Algo, sampled: bool },
}

/// A policy playing one episode, with the episode's random numbers.
struct Playing<'a> {
    policy: &'a mut Policy,
    actions: &'a [Action],
    rng: rand_chacha::ChaCha8Rng,
    decisions: &'a mut u64,
}

impl Player for Playing<'_> {
    fn choose(&mut self, obs: &Observation) -> usize {
        *self.decisions += 1;
        self.policy.act(self.actions, obs, &mut self.rng)
    }
}

impl Policy {
    /// The ego's attention per head over the observation's rows (`[heads][rows]`), for
    /// attention agents.
    pub fn attention(&self, obs: &Observation) -> Option<Vec<Vec<f64>>> {
        let Policy::Trained { learner, .. } = self else { return None };
        let crate::agent::Learner::Dqn(dqn) = learner.as_ref() else { return None };
        let x = tch::Tensor::from_slice(&obs.values).view([1, obs.rows as i64, obs.features as i64]);
        let weights = tch::no_grad(|| dqn.network().attention_weights(&x))?.squeeze_dim(0).to_kind(tch::Kind::Double);
        let heads = weights.size()[0];
        Some((0..heads).map(|h| Vec::<f64>::try_from(weights.get(h)).unwrap_or_default()).collect())
    }

    pub fn name(&self) -> &'static str {
        match self {
            Policy::Baseline(b) => b.name(),
            Policy::Trained { algo, .. } => algo.name(),
        }
    }

    pub fn act(&mut self, actions: &[Action], obs: &Observation, rng: &mut impl rand::Rng) -> usize {
        match self {
            Policy::Baseline(b) => b.act(actions, rng),
            Policy::Trained { learner, sampled, .. } => {
                let obs = tch::Tensor::from_slice(&obs.values).view([obs.rows as i64, obs.features as i64]);
                (if *sampled { learner.sample(&obs, rng) } else { learner.greedy(&obs) }) as usize
            }
        }
    }

    /// The same policy taking its most likely action (`--greedy`).
    pub fn greedy(self) -> Policy {
        match self {
            Policy::Trained { learner, algo, .. } => Policy::Trained { learner, algo, sampled: false },
            baseline => baseline,
        }
    }
}

/// The trained agent of `weights`, refused unless it fits the scenario. Its architecture
/// comes from the run's `config.toml` when the checkpoint sits in a run folder.
pub fn trained(weights: &Path, scenario: &LoadedScenario) -> anyhow::Result<Policy> {
    let meta = checkpoint::read_meta(weights)?;
    let algo = Algo::from_name(&meta.algo)
        .with_context(|| format!("{}: unknown algorithm {:?}", checkpoint::sidecar(weights).display(), meta.algo))?;
    let run_config = weights.parent().and_then(Path::parent).map(|run| run.join("config.toml"));
    let agent = match run_config.filter(|p| p.is_file()) {
        Some(path) => {
            let text = std::fs::read_to_string(&path)?;
            toml::from_str::<TrainConfig>(&text).with_context(|| format!("reading {}", path.display()))?.agent
        }
        None => AgentConfig::default(),
    };
    let o = &scenario.scenario.observation;
    let shape = [o.vehicles as i64, o.features.len() as i64];
    let actions = scenario.scenario.actions.set.len() as i64;
    let mut learner = Learner::new(algo, &agent, shape, actions, 0, 0)?;
    learner.load(weights, algo, shape, actions)?;
    let sampled = matches!(algo, Algo::A2c | Algo::Ppo);
    Ok(Policy::Trained { learner: Box::new(learner), algo, sampled })
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let scenario = Scenario::load(&args.scenario, &args.overrides)?;
    let name = scenario.scenario.name.clone();
    let actions = scenario.scenario.actions.set.clone();
    let mut policy = match (&args.checkpoint, args.policy) {
        (Some(weights), _) if args.greedy => trained(weights, &scenario)?.greedy(),
        (Some(weights), _) => trained(weights, &scenario)?,
        (None, Some(baseline)) => Policy::Baseline(baseline),
        (None, None) => unreachable!("clap requires --policy or --checkpoint"),
    };
    let sumo_version = crate::sumo::binary::find("sumo")
        .and_then(|p| crate::sumo::binary::version(&p))
        .unwrap_or_else(|_| "unknown".into());
    let program = std::env::current_exe().context("locating the cosim binary for worker processes")?;
    let mut env = JunctionEnv::prefetching(scenario, args.backend, &program)?;
    if matches!(policy, Policy::Baseline(Baseline::Sumo)) {
        env = env.with_sumo_driver();
    }
    let total = args.episodes * u64::from(args.trials);
    let bar = Progress::new(total, "eval", "episodes", "{msg} [{bar:30}] {pos}/{len} episodes, {per_sec}, eta {eta}");
    bar.set_message(format!("eval {} on {name}", policy.name()));
    let path = args.out.join("episodes.parquet");
    let labels = RunLabels {
        run_id: format!("eval-{}-{name}-s{}", policy.name(), args.seed),
        scenario: name.clone(),
        algo: policy.name().to_owned(),
        backend: format!("{:?}", args.backend).to_lowercase(),
        phase: "test".into(),
        sumo_version,
    };
    let mut records: Vec<EpisodeRecord> = Vec::new();
    let mut global_step = 0;
    crate::manifest::write(&args.out)?;
    let played = (|| -> anyhow::Result<()> {
        'trials: for trial in 0..args.trials {
            for episode in 0..args.episodes {
                if crate::interrupt::requested() {
                    tracing::warn!("interrupted: the {} finished episodes are written", records.len());
                    break 'trials;
                }
                let seed = test_seed(args.seed, trial, args.episodes, episode);
                let started = Instant::now();
                let mut player = Playing {
                    policy: &mut policy,
                    actions: &actions,
                    rng: rand_chacha::ChaCha8Rng::seed_from_u64(seed),
                    decisions: &mut global_step,
                };
                let next = match (episode + 1 < args.episodes, trial + 1 < args.trials) {
                    (true, _) => Some(test_seed(args.seed, trial, args.episodes, episode + 1)),
                    (false, true) => Some(test_seed(args.seed, trial + 1, args.episodes, 0)),
                    (false, false) => None,
                };
                let sumo_seed = env
                    .play_then(seed, next, &mut player)
                    .with_context(|| format!("episode {episode} of trial {trial} (seed {seed})"))?;
                let summary = env.summary().cloned().unwrap_or_default();
                let wall = started.elapsed().as_secs_f64();
                records.push(EpisodeRecord::new(&labels, seed, sumo_seed, trial, episode, global_step, wall, &summary));
                if records.len().is_multiple_of(FLUSH_EVERY) {
                    write_episodes(&path, &records)?;
                }
                bar.inc(1);
            }
        }
        bar.finish_and_clear();
        Ok(())
    })();
    // Whatever stopped the run, every finished episode is written first.
    write_episodes(&path, &records)?;
    played?;
    env.close()?;
    print_summary(&args, policy.name(), &name, &records);
    println!("episodes written to {}", path.display());
    Ok(())
}

/// The study's table row: each rate as mean (std) over trials, in percent.
fn print_summary(args: &Args, policy: &str, scenario: &str, records: &[EpisodeRecord]) {
    let trials: Vec<Rates> = (0..args.trials)
        .map(|t| Rates::of(&records.iter().filter(|r| r.trial == t).cloned().collect::<Vec<_>>()))
        .collect();
    let all = Rates::of(records);
    let stat = |f: fn(&Rates) -> f64| {
        let values: Vec<f64> = trials.iter().map(f).collect();
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let var = if values.len() > 1 {
            values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (values.len() - 1) as f64
        } else {
            0.0
        };
        format!("{mean:.2} ({:.2})", var.sqrt())
    };
    println!(
        "{policy} on {scenario}, {} trial(s) × {} episodes, {:?} backend; rates in % as mean (std) over trials",
        args.trials,
        args.episodes,
        args.backend
    );
    println!("  collision {:>16}", stat(|r| r.collision));
    println!("  success   {:>16}", stat(|r| r.success));
    println!("  freezing  {:>16}   (blocked {:.2} of all)", stat(|r| r.freezing), all.blocked);
    println!("  reward    {:>16}", stat(|r| r.mean_reward));
    println!("  no_start  {:>16}", all.no_starts);
    println!("  sim_error {:>16}", all.sim_errors);
}
