//! The environment ↔ learner loop: episodes of `JunctionEnv` (one, or several for A2C and
//! PPO) fed to a [`Learner`], every episode recorded, checkpoints written as the run goes
//! (`last`, `best` by the rolling mean total reward, and every K episodes), resumable from
//! its folder.
//!
//! A run folder: `scenario.toml` (the resolved scenario, absolute paths), `config.toml`
//! (the run and agent settings), `manifest.toml` (versions, git revision, command line),
//! `episodes.parquet` (phase `train`), `monitor.csv` (the same, streamed), `checkpoints/`.
//! Ctrl-C stops after the current episode and writes everything finished.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use serde::{Deserialize, Serialize};
use tch::Tensor;

use crate::agent::checkpoint::CheckpointMeta;
use crate::agent::dqn::Dqn;
use crate::agent::{AgentConfig, Algo, Learner};
use crate::atomic_file::write_atomically;
use crate::backend::BackendKind;
use crate::env::observation::Observation;
use crate::env::outcome::Outcome;
use crate::env::{EnvError, EpisodeSummary, JunctionEnv, Player, ResetInfo, Step};
use crate::metrics::{EpisodeRecord, RunLabels, read_episodes, write_episodes};
use crate::pool::Pool;
use crate::progress::Progress;
use crate::scenario::{LoadedScenario, Scenario};

/// How a run trains; written to `config.toml` with the agent's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    pub algo: Algo,
    pub episodes: u64,
    pub seed: u64,
    pub backend: BackendKind,
    /// Episodes between numbered checkpoints (`last` and `best` are kept up to date anyway).
    pub checkpoint_every: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    pub run: RunConfig,
    pub agent: AgentConfig,
}

/// The window of the rolling rates shown while training.
pub const ROLLING: usize = 100;
/// The window of the rolling mean total reward that chooses `best` (rl-agents' rule).
pub const BEST_WINDOW: usize = 50;

/// The seed of training episode `episode`: counts up from the run seed, disjoint from the
/// test seeds (`cli::eval::test_seed`, from 2^40 up) for run seeds below 2^20.
pub fn train_seed(seed: u64, episode: u64) -> u64 {
    seed.wrapping_mul(1 << 20) + episode
}

fn tensor(obs: &Observation) -> Tensor {
    Tensor::from_slice(&obs.values).view([obs.rows as i64, obs.features as i64])
}

/// The environments of a run: DQN's one on this thread (its player is the learner itself),
/// or A2C's and PPO's several, each on a thread of its own, stepped at once.
enum Envs {
    One(Box<JunctionEnv>),
    Pool(Pool<JunctionEnv>),
}

/// What an environment of a pool is playing: its episode, the episode's seed and SUMO seed,
/// when it started and the current observation.
struct Slot {
    episode: u64,
    seed: u64,
    sumo_seed: u64,
    clock: Instant,
    obs: Observation,
}

/// How a reset went: started, or an episode that ended before its first decision, with its
/// summary.
enum Reset {
    Started(Observation, ResetInfo),
    Unstarted(EpisodeSummary),
}

/// Work for one environment of a pool.
type EnvJob<R> = Box<dyn FnOnce(&mut JunctionEnv) -> Result<R, EnvError> + Send>;

/// Runs `jobs` on the pool's environments at once; each answer with the member's failure
/// folded in.
fn on_each<R: Send + 'static>(pool: &mut Pool<JunctionEnv>, jobs: Vec<Option<EnvJob<R>>>) -> Vec<Option<anyhow::Result<R>>> {
    let jobs = jobs.into_iter().map(|job| job.map(|job| Box::new(job) as Box<dyn FnOnce(&mut JunctionEnv) -> Result<R, EnvError> + Send>)).collect();
    pool.call(jobs).into_iter().map(|answer| answer.map(|a| Ok(a??))).collect()
}

/// A DQN learner playing: ε-greedy actions, one transition (and gradient step) a decision,
/// terminal as the agent's configuration says.
struct Exploring<'a>(&'a mut Dqn, &'a AgentConfig);

impl Player for Exploring<'_> {
    fn choose(&mut self, obs: &Observation) -> usize {
        self.0.act(&tensor(obs), true) as usize
    }

    fn learn(&mut self, obs: &Observation, action: usize, step: &Step) {
        self.0.observe(&tensor(obs), action as i64, step.reward, &tensor(&step.obs), self.1.terminal(step));
    }
}

/// A training run in `out`.
pub struct Trainer {
    out: PathBuf,
    config: TrainConfig,
    config_hash: String,
    scenario: LoadedScenario,
    learner: Learner,
    envs: Envs,
    records: Vec<EpisodeRecord>,
    rolling: VecDeque<Outcome>,
    /// The total rewards of the last [`BEST_WINDOW`] episodes that count in rates.
    rewards: VecDeque<f64>,
    best_reward: f64,
    /// Episodes the first environment has finished (A2C's budget, as the study counted it).
    first_env_episodes: u64,
    labels: RunLabels,
    started_unix: f64,
}

/// The streaming episode log of a run folder.
pub const MONITOR: &str = "monitor.csv";

impl Trainer {
    /// A new run: writes the resolved scenario and configuration to `out`.
    pub fn create(scenario: LoadedScenario, config: TrainConfig, out: &Path, program: &Path) -> anyhow::Result<Trainer> {
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        write_atomically(&out.join("scenario.toml"), |w| w.write_all(absolute_scenario(&scenario)?.as_bytes()))?;
        let text = toml::to_string(&config).context("serialising the run configuration")?;
        write_atomically(&out.join("config.toml"), |w| w.write_all(text.as_bytes()))?;
        crate::manifest::write(out)?;
        // A new run starts a new monitor (an old one belongs to a run this one replaces).
        let _ = std::fs::remove_file(out.join(MONITOR));
        Trainer::open(scenario, config, out, program, Vec::new())
    }

    /// Continues the run in `out` from its last checkpoint and its episodes table. The
    /// replay buffer is not part of a checkpoint: a resumed DQN refills it from new episodes
    /// (its exploration rate continues from the saved step count).
    pub fn resume(out: &Path, program: &Path) -> anyhow::Result<Trainer> {
        let text = std::fs::read_to_string(out.join("config.toml"))
            .with_context(|| format!("{} is not a training run folder (no config.toml)", out.display()))?;
        let config: TrainConfig = toml::from_str(&text).with_context(|| format!("reading {}/config.toml", out.display()))?;
        let scenario = Scenario::load(&out.join("scenario.toml"), &[])?;
        let table = out.join("episodes.parquet");
        let records = if table.is_file() { read_episodes(&table)? } else { Vec::new() };
        let mut trainer = Trainer::open(scenario, config, out, program, records)?;
        let last = trainer.checkpoint_path("last");
        if last.is_file() {
            let shape = trainer.shape();
            let meta = trainer.learner.load(&last, trainer.config.run.algo, shape, trainer.actions())?;
            // Episodes after the last checkpoint are not in the network: train them again.
            trainer.records.retain(|r| r.episode < meta.episodes);
        } else {
            trainer.records.clear();
        }
        trainer.rolling = trainer.records.iter().rev().take(ROLLING).rev().map(|r| r.outcome).collect();
        let counted: Vec<f64> = trainer.records.iter().filter(|r| r.outcome.counts_in_rates()).map(|r| r.reward).collect();
        trainer.rewards = counted[counted.len().saturating_sub(BEST_WINDOW)..].iter().copied().collect();
        // Environment i of n plays the episodes i, i + n, ... counted from the run's first seed.
        let n = trainer.config.agent.envs(trainer.config.run.algo) as u64;
        let first_seed = train_seed(trainer.config.run.seed, 0);
        trainer.first_env_episodes = trainer.records.iter().filter(|r| r.seed.wrapping_sub(first_seed) % n == 0).count() as u64;
        Ok(trainer)
    }

    fn open(scenario: LoadedScenario, config: TrainConfig, out: &Path, program: &Path, records: Vec<EpisodeRecord>) -> anyhow::Result<Trainer> {
        let text = toml::to_string(&config)?;
        let config_hash = format!("{:016x}", text.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)));
        let n = config.agent.envs(config.run.algo);
        // One environment (DQN) prefetches its next episode on a standby simulation.
        let envs = match config.run.algo {
            Algo::A2c | Algo::Ppo => Envs::Pool(JunctionEnv::pool(&scenario, config.run.backend, n, program)?),
            _ => Envs::One(Box::new(JunctionEnv::prefetching(scenario.clone(), config.run.backend, program)?)),
        };
        let o = &scenario.scenario.observation;
        let shape = [o.vehicles as i64, o.features.len() as i64];
        let actions = scenario.scenario.actions.set.len() as i64;
        // PPO's decay runs over the planned steps: at most one per decision of every episode.
        let per_episode = (scenario.scenario.episode.time_limit_s / scenario.scenario.episode.decision_period_s).ceil() as u64;
        let learner = Learner::new(config.run.algo, &config.agent, shape, actions, config.run.episodes * per_episode, config.run.seed)?;
        let labels = RunLabels {
            run_id: run_id(out),
            scenario: scenario.scenario.name.clone(),
            algo: config.run.algo.name().into(),
            backend: format!("{:?}", config.run.backend).to_lowercase(),
            phase: "train".into(),
            sumo_version: crate::sumo::binary::find("sumo")
                .and_then(|p| crate::sumo::binary::version(&p))
                .unwrap_or_else(|_| "unknown".into()),
        };
        Ok(Trainer {
            out: out.to_owned(),
            config,
            config_hash,
            scenario,
            learner,
            envs,
            records,
            rolling: VecDeque::new(),
            rewards: VecDeque::new(),
            best_reward: f64::NEG_INFINITY,
            first_env_episodes: 0,
            labels,
            started_unix: std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64()),
        })
    }

    fn shape(&self) -> [i64; 2] {
        let o = &self.scenario.scenario.observation;
        [o.vehicles as i64, o.features.len() as i64]
    }

    fn actions(&self) -> i64 {
        self.scenario.scenario.actions.set.len() as i64
    }

    pub fn checkpoint_path(&self, name: &str) -> PathBuf {
        self.out.join("checkpoints").join(format!("{name}.safetensors"))
    }

    pub fn records(&self) -> &[EpisodeRecord] {
        &self.records
    }

    /// Trains until the run has its configured number of episodes.
    pub fn run(&mut self) -> anyhow::Result<()> {
        let total = self.config.run.episodes;
        let bar = Progress::new(total, "train", "episodes", "{msg} [{bar:25}] {pos}/{len} episodes, eta {eta}");
        bar.set_position(self.records.len() as u64);
        let started = Instant::now();
        let steps_before = self.learner.env_steps();
        let trained = match &self.learner {
            Learner::Dqn(_) => self.run_dqn(&bar, started, steps_before),
            Learner::OnPolicy(_) => self.run_on_policy(&bar, started, steps_before),
        };
        bar.finish_and_clear();
        if let Err(e) = trained {
            // Whatever stopped the run, every finished episode is written first.
            if let Err(flush) = self.checkpoint() {
                tracing::error!("writing the finished episodes after the error failed too: {flush:#}");
            }
            return Err(e);
        }
        if crate::interrupt::requested() {
            tracing::warn!("interrupted: {} episodes finished are kept; `cosim train --resume {}` continues", self.records.len(), self.out.display());
        }
        self.checkpoint()?;
        if !self.checkpoint_path("best").is_file() {
            // Too short a run for a full window of a network that learned: the last is all
            // there is, and later steps (cosim run, sweeps) test `best`.
            tracing::warn!("no checkpoint qualified as best (a full {BEST_WINDOW}-episode window after learning began): best is the last");
            self.save("best")?;
        }
        match &mut self.envs {
            Envs::One(env) => env.close()?,
            Envs::Pool(pool) => {
                let jobs = (0..pool.len()).map(|_| Some(Box::new(|env: &mut JunctionEnv| env.close()) as EnvJob<()>)).collect();
                for closed in on_each(pool, jobs).into_iter().flatten() {
                    closed?;
                }
            }
        }
        Ok(())
    }

    fn run_dqn(&mut self, bar: &Progress, started: Instant, steps_before: u64) -> anyhow::Result<()> {
        while (self.records.len() as u64) < self.config.run.episodes && !crate::interrupt::requested() {
            let episode = self.records.len() as u64;
            let seed = train_seed(self.config.run.seed, episode);
            let clock = Instant::now();
            let Learner::Dqn(dqn) = &mut self.learner else { unreachable!("a DQN run") };
            let next = (episode + 1 < self.config.run.episodes).then(|| train_seed(self.config.run.seed, episode + 1));
            let Envs::One(env) = &mut self.envs else { unreachable!("a DQN run has one environment") };
            let sumo_seed =
                env.play_then(seed, next, &mut Exploring(dqn, &self.config.agent)).with_context(|| format!("training episode {episode} (seed {seed})"))?;
            let summary = env.summary().cloned().unwrap_or_default();
            self.finish_episode(&summary, seed, sumo_seed, clock)?;
            self.report(bar, started, steps_before);
        }
        Ok(())
    }

    fn pool(&mut self) -> &mut Pool<JunctionEnv> {
        match &mut self.envs {
            Envs::Pool(pool) => pool,
            Envs::One(_) => unreachable!("an on-policy run has a pool of environments"),
        }
    }

    /// Starts episode `episodes[i]` in environment `i` where one is given, all at once, and
    /// has each prefetch its next one (environment `i` of `n` plays episodes `i`, `i + n`, …);
    /// the other environments keep running.
    fn reset_some(&mut self, episodes: &[Option<u64>]) -> Vec<Option<anyhow::Result<Reset>>> {
        let (run_seed, n) = (self.config.run.seed, episodes.len() as u64);
        let jobs = episodes
            .iter()
            .map(|episode| {
                episode.map(|episode| {
                    Box::new(move |env: &mut JunctionEnv| {
                        let reset = match env.reset(train_seed(run_seed, episode)) {
                            Ok((obs, info)) => Ok(Reset::Started(obs, info)),
                            Err(e) if e.ends_before_start() => {
                                tracing::warn!("training episode {episode} ended before its start: {e}");
                                Ok(Reset::Unstarted(env.summary().cloned().unwrap_or_default()))
                            }
                            Err(e) => Err(e),
                        };
                        env.prefetch(train_seed(run_seed, episode + n));
                        reset
                    }) as EnvJob<_>
                })
            })
            .collect();
        on_each(self.pool(), jobs)
    }

    /// Starts episode `starts[i]` in environment `i` where one is given. An episode that ends
    /// before its start (no_start, or a simulation lost while resetting) is recorded and that
    /// environment's next one (`+ n`) started instead, until each has started or the run has
    /// all its episodes.
    fn start_episodes(&mut self, slots: &mut [Option<Slot>], mut starts: Vec<Option<u64>>, progress: (&Progress, Instant, u64)) -> anyhow::Result<()> {
        let n = slots.len() as u64;
        while starts.iter().any(Option::is_some) && self.budget_left() {
            let resets = self.reset_some(&starts);
            for (i, reset) in resets.into_iter().enumerate() {
                let (Some(reset), Some(episode)) = (reset, starts[i].take()) else { continue };
                let seed = train_seed(self.config.run.seed, episode);
                match reset.with_context(|| format!("training episode {episode}"))? {
                    Reset::Started(obs, info) => slots[i] = Some(Slot { episode, seed, sumo_seed: info.sumo_seed, clock: Instant::now(), obs }),
                    Reset::Unstarted(summary) => {
                        if self.budget_left() {
                            self.finish_episode(&summary, seed, crate::env::sumo_seed(seed), Instant::now())?;
                            self.first_env_episodes += u64::from(i == 0);
                            self.report(progress.0, progress.1, progress.2);
                        }
                        starts[i] = Some(episode + n);
                    }
                }
            }
        }
        Ok(())
    }

    fn run_on_policy(&mut self, bar: &Progress, started: Instant, steps_before: u64) -> anyhow::Result<()> {
        let n = self.pool().len();
        let first = self.records.len() as u64;
        let mut slots: Vec<Option<Slot>> = (0..n).map(|_| None).collect();
        self.start_episodes(&mut slots, (first..first + n as u64).map(Some).collect(), (bar, started, steps_before))?;
        while self.budget_left() && !crate::interrupt::requested() {
            let running: Vec<&Slot> = slots.iter().map(|s| s.as_ref().expect("every environment has started an episode")).collect();
            let batch = Tensor::stack(&running.iter().map(|r| tensor(&r.obs)).collect::<Vec<_>>(), 0);
            let Learner::OnPolicy(learner) = &mut self.learner else { unreachable!("an on-policy run") };
            let actions = learner.act(&batch, true);
            let jobs = actions
                .iter()
                .map(|&action| {
                    Some(Box::new(move |env: &mut JunctionEnv| {
                        let step = env.step(action as usize)?;
                        Ok((step, env.summary().cloned().unwrap_or_default()))
                    }) as EnvJob<_>)
                })
                .collect();
            let mut steps: Vec<Step> = Vec::with_capacity(n);
            let mut summaries = Vec::with_capacity(n);
            for answer in on_each(self.pool(), jobs) {
                let (step, summary) = answer.expect("a step for every environment")?;
                steps.push(step);
                summaries.push(summary);
            }
            let mut finals = Vec::with_capacity(n);
            let mut starts = vec![None; n];
            for i in 0..n {
                let done = steps[i].terminated || steps[i].truncated;
                finals.push(done.then(|| tensor(&steps[i].obs)));
                let slot = slots[i].as_mut().expect("running");
                if done {
                    let (seed, sumo_seed, clock) = (slot.seed, slot.sumo_seed, slot.clock);
                    starts[i] = Some(slot.episode + n as u64);
                    // Several environments may end episodes in the same step: keep only as
                    // many as the run asks for.
                    if self.budget_left() {
                        self.finish_episode(&summaries[i], seed, sumo_seed, clock)?;
                        self.first_env_episodes += u64::from(i == 0);
                        self.report(bar, started, steps_before);
                    }
                } else {
                    slot.obs = steps[i].obs.clone();
                }
            }
            self.start_episodes(&mut slots, starts, (bar, started, steps_before))?;
            if !self.budget_left() {
                break;
            }
            let next: Vec<Tensor> = slots.iter().map(|s| tensor(&s.as_ref().expect("running").obs)).collect();
            let rewards: Vec<f64> = steps.iter().map(|s| s.reward).collect();
            let terminated: Vec<bool> = steps.iter().map(|s| self.config.agent.terminal(s)).collect();
            let truncated: Vec<bool> = steps.iter().map(|s| s.truncated).collect();
            let Learner::OnPolicy(learner) = &mut self.learner else { unreachable!("an on-policy run") };
            learner.observe(&rewards, &terminated, &truncated, &Tensor::stack(&next, 0), &finals);
        }
        Ok(())
    }

    /// Records the episode that just ended (its `summary`). Episodes are numbered in the
    /// order they end (with several environments that is not the order they started in;
    /// each keeps the seed it started with).
    fn finish_episode(&mut self, summary: &EpisodeSummary, seed: u64, sumo_seed: u64, clock: Instant) -> anyhow::Result<()> {
        let episode = self.records.len() as u64;
        let record = EpisodeRecord::new(&self.labels, seed, sumo_seed, 0, episode, self.learner.env_steps(), clock.elapsed().as_secs_f64(), summary);
        let outcome = record.outcome;
        self.monitor(&record)?;
        self.records.push(record);
        self.rolling.push_back(outcome);
        if self.rolling.len() > ROLLING {
            self.rolling.pop_front();
        }
        let done = self.records.len() as u64;
        if outcome.counts_in_rates() {
            self.rewards.push_back(summary.reward);
            if self.rewards.len() > BEST_WINDOW {
                self.rewards.pop_front();
            }
            // `best`: the highest rolling mean total reward over a full window, of a network
            // that has learned (never the untrained one).
            let mean = self.rewards.iter().sum::<f64>() / self.rewards.len() as f64;
            let full = self.rewards.len() >= BEST_WINDOW.min((self.config.run.episodes as usize / 2).max(1));
            if full && self.learner.has_learned() && mean > self.best_reward {
                self.best_reward = mean;
                self.save("best")?;
            }
        }
        if done.is_multiple_of(self.config.run.checkpoint_every.max(1)) {
            self.save(&format!("episode-{done}"))?;
            self.checkpoint()?;
        }
        Ok(())
    }

    /// Appends the episode to `monitor.csv` (stable-baselines3's monitor format, plus the
    /// outcome), line by line, so that a crash loses nothing already finished.
    fn monitor(&self, r: &EpisodeRecord) -> anyhow::Result<()> {
        use std::io::Write as _;
        let path = self.out.join(MONITOR);
        let new = !path.exists();
        let mut file = std::fs::OpenOptions::new().create(true).append(true).open(&path)?;
        if new {
            writeln!(file, "#{{\"t_start\": {:.3}, \"env_id\": \"cosim-{}\"}}", self.started_unix, r.scenario)?;
            writeln!(file, "r,l,t,outcome,episode,seed")?;
        }
        let t = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64()) - self.started_unix;
        writeln!(file, "{},{},{t:.3},{},{},{}", r.reward, r.steps, r.outcome.as_str(), r.episode, r.seed)?;
        Ok(())
    }

    fn rate(&self, outcome: Outcome) -> f64 {
        let valid: Vec<_> = self.rolling.iter().filter(|o| o.counts_in_rates()).collect();
        let hits = valid.iter().filter(|o| match outcome {
            Outcome::Frozen => matches!(o, Outcome::Frozen | Outcome::Blocked),
            other => ***o == other,
        });
        100.0 * hits.count() as f64 / valid.len().max(1) as f64
    }

    fn report(&self, bar: &Progress, started: Instant, steps_before: u64) {
        let rate = (self.learner.env_steps() - steps_before) as f64 / started.elapsed().as_secs_f64().max(1e-9);
        bar.set_message(format!(
            "{} {:.0} steps/s, last {}: collision {:.0}% success {:.0}%",
            self.config.run.algo.name(),
            rate,
            self.rolling.len(),
            self.rate(Outcome::Collision),
            self.rate(Outcome::Success)
        ));
        bar.set_position(self.budget_used());
    }

    /// The episodes counted against the run's budget: the first environment's where the
    /// learner counts so (A2C, as the study did), else every episode.
    fn budget_used(&self) -> u64 {
        let first_env_only = match self.config.run.algo {
            Algo::A2c => self.config.agent.a2c.budget_first_env,
            Algo::Ppo => self.config.agent.ppo.budget_first_env,
            _ => false,
        };
        if first_env_only { self.first_env_episodes } else { self.records.len() as u64 }
    }

    fn budget_left(&self) -> bool {
        self.budget_used() < self.config.run.episodes
    }

    fn save(&self, name: &str) -> anyhow::Result<()> {
        let o = &self.scenario.scenario.observation;
        let meta = CheckpointMeta {
            algo: self.config.run.algo.name().into(),
            rows: o.vehicles as i64,
            features: o.features.len() as i64,
            actions: self.actions(),
            scenario: self.scenario.scenario.name.clone(),
            episodes: self.records.len() as u64,
            env_steps: self.learner.env_steps(),
            seed: self.config.run.seed,
            config_hash: self.config_hash.clone(),
            cosim_version: env!("CARGO_PKG_VERSION").into(),
        };
        Ok(self.learner.save(&self.checkpoint_path(name), &meta)?)
    }

    /// `last` and the episodes table, together.
    fn checkpoint(&self) -> anyhow::Result<()> {
        self.save("last")?;
        write_episodes(&self.out.join("episodes.parquet"), &self.records)?;
        Ok(())
    }
}

fn run_id(out: &Path) -> String {
    out.file_name().and_then(|n| n.to_str()).unwrap_or("run").to_owned()
}

/// The scenario as a file of its own, with absolute paths, so the run folder replays it.
fn absolute_scenario(scenario: &LoadedScenario) -> std::io::Result<String> {
    let mut s = scenario.scenario.clone();
    let absolute = |p: &Path| std::fs::canonicalize(p);
    s.sumo.net = absolute(&s.sumo.net)?;
    s.sumo.routes = s.sumo.routes.iter().map(|p| absolute(p)).collect::<Result<_, _>>()?;
    s.sumo.additional = s.sumo.additional.iter().map(|p| absolute(p)).collect::<Result<_, _>>()?;
    toml::to_string(&s).map_err(std::io::Error::other)
}
