//! The environment ↔ learner loop: episodes of `JunctionEnv` (one, or several for A2C and
//! PPO) fed to a learner, every episode recorded, checkpoints written as the run goes
//! (`last`, `best` by rl-agents' rule or another [`BestRule`](crate::agent::best::BestRule), and every
//! K episodes), resumable from its folder ([`super::folder`]).
//!
//! A stop request (Ctrl-C, SIGTERM, SIGUSR1) ends the training at its next safe point —
//! after DQN's current episode, at the end of an on-policy rollout — where it writes
//! everything finished and a resumable state: the learner's whole state, the `best` rule's,
//! and the episodes under way with their actions. A run resumed from it gives the same
//! episodes and the same weights as a run never stopped. A state is also written every
//! `state_every_s` seconds, so a SIGKILL loses at most that.

use super::error::{Doing, StudyError, ensure};
use std::path::Path;
use std::time::Instant;

use tch::Tensor;

pub use super::book::ROLLING;
use super::book::{Book, RunState, Underway};
use super::folder::{RunFolder, TrainConfig, checkpoint_of, read_config, state_of};
use super::seeds::train_seed;
use crate::agent::actor_critic::OnPolicy;
use crate::agent::best::BestTracker;
use crate::agent::checkpoint::{CheckpointMeta, read_meta};
use crate::agent::dqn::Dqn;
use crate::agent::snapshot::Snapshot;
use crate::agent::{AgentConfig, Checkpointable, Learner, shape_of, tensor_of};
use crate::env::observation::Observation;
use crate::env::vector::{Done, Reset, VecEnv, Work};
use crate::env::{EnvError, JunctionEnv, Player, Step};
use crate::metrics::{EpisodeRecord, Rates, RunLabels};
use crate::progress::Progress;
use crate::scenario::LoadedScenario;

/// A learner with the environments it learns from: DQN's one on this thread (its player is
/// the learner itself), or A2C's and PPO's several, each on a thread of its own, stepped at
/// once.
enum LearnerAndEnvs {
    Dqn { dqn: Box<Dqn>, env: Box<JunctionEnv> },
    OnPolicy { learner: Box<OnPolicy>, envs: Box<VecEnv> },
}

impl LearnerAndEnvs {
    fn checkpointable(&self) -> &dyn Checkpointable {
        match self {
            LearnerAndEnvs::Dqn { dqn, .. } => dqn.as_ref(),
            LearnerAndEnvs::OnPolicy { learner, .. } => learner.as_ref(),
        }
    }
}

/// What an environment of a pool is playing: its episode, the episode's seed and SUMO seed,
/// when it started, the current observation and the actions played so far.
struct Slot {
    episode: u64,
    seed: u64,
    sumo_seed: u64,
    clock: Instant,
    obs: Observation,
    actions: Vec<usize>,
}

impl Slot {
    fn underway(&self) -> Underway {
        Underway { episode: self.episode, seed: self.seed, actions: self.actions.clone() }
    }
}

/// A DQN learner playing: ε-greedy actions, one transition (and gradient step) a decision,
/// terminal as the agent's configuration says.
struct Exploring<'a>(&'a mut Dqn, &'a AgentConfig);

impl Player for Exploring<'_> {
    fn choose(&mut self, obs: &Observation) -> Result<usize, EnvError> {
        Ok(self.0.act(&tensor_of(obs), true) as usize)
    }

    fn learn(&mut self, obs: &Observation, action: usize, step: &Step) {
        self.0.observe(
            &tensor_of(obs),
            action as i64,
            step.reward,
            &tensor_of(&step.obs),
            self.1.terminal(step),
        );
    }
}

/// A training run in its folder.
pub struct Trainer {
    book: Book,
    learning: LearnerAndEnvs,
    /// The on-policy episodes a resumed run picks up where its state left them.
    underway: Vec<Underway>,
}

/// Whether the run folder `dir` holds a training that can go on: a resumable state, or a
/// training that finished (its test is what is left).
pub fn resumable(dir: &Path) -> bool {
    let finished = || -> Option<bool> {
        let config = read_config(dir).ok()??;
        let meta = read_meta(&checkpoint_of(dir, "last")).ok()?;
        Some(meta.episodes >= config.run.episodes)
    };
    state_of(dir).is_file() || finished().unwrap_or(false)
}

impl Trainer {
    /// A new run in `out`: writes the resolved scenario and configuration there.
    pub fn create(
        scenario: LoadedScenario,
        config: TrainConfig,
        out: &Path,
        program: &Path,
    ) -> Result<Trainer, StudyError> {
        let folder = RunFolder::create(out, &scenario, &config)?;
        let learner = new_learner(&scenario, &config)?;
        Trainer::open(folder, scenario, config, learner, Vec::new(), None, program)
    }

    /// The run in `out` if it is this scenario's and configuration's and can go on
    /// ([`resumable`]), resumed; else a new run there.
    pub fn create_or_resume(
        scenario: LoadedScenario,
        config: TrainConfig,
        out: &Path,
        program: &Path,
    ) -> Result<Trainer, StudyError> {
        let same_scenario = || -> Option<bool> {
            let written = std::fs::read_to_string(out.join("scenario.toml")).ok()?;
            Some(written == super::folder::absolute_scenario(&scenario).ok()?)
        };
        let same = read_config(out).ok().flatten().as_ref() == Some(&config)
            && same_scenario().unwrap_or(false);
        if same && resumable(out) {
            tracing::info!("{}: resuming its unfinished training", out.display());
            Trainer::resume(out, program)
        } else {
            Trainer::create(scenario, config, out, program)
        }
    }

    /// Continues the run in `out` where it stopped: from its resumable state exactly, else
    /// (a folder without one, or one of another configuration) from its last checkpoint and
    /// its episodes table, which is not exact: the replay buffer, the optimiser's moments and
    /// the generators start afresh.
    pub fn resume(out: &Path, program: &Path) -> Result<Trainer, StudyError> {
        let (folder, config, scenario, mut records) = RunFolder::open(out)?;
        let mut learner = new_learner(&scenario, &config)?;
        let exact = restore_state(&folder, &config, &mut learner, &mut records)?;
        if exact.is_none() {
            restore_last(&folder, &scenario, &config, &mut learner, &mut records)?;
        }
        Trainer::open(folder, scenario, config, learner, records, exact, program)
    }

    fn open(
        folder: RunFolder,
        scenario: LoadedScenario,
        config: TrainConfig,
        learner: Learner,
        records: Vec<EpisodeRecord>,
        resumed: Option<RunState>,
        program: &Path,
    ) -> Result<Trainer, StudyError> {
        let run = &config.run;
        let learning = match learner {
            // One environment prefetches its next episode on a standby simulation.
            Learner::Dqn(dqn) => LearnerAndEnvs::Dqn {
                dqn,
                env: Box::new(JunctionEnv::prefetching(scenario.clone(), run.backend, program)?),
            },
            Learner::OnPolicy(learner) => LearnerAndEnvs::OnPolicy {
                learner,
                envs: Box::new(VecEnv::new(
                    &scenario,
                    run.backend,
                    config.agent.envs(run.algo),
                    program,
                )?),
            },
        };
        let (shape, actions) = shape_of(&scenario);
        let meta = CheckpointMeta {
            algo: run.algo.name().into(),
            rows: shape[0],
            features: shape[1],
            actions,
            scenario: scenario.scenario.name.clone(),
            episodes: 0,
            env_steps: 0,
            seed: run.seed,
            config_hash: config.hash(),
            cosim_version: env!("CARGO_PKG_VERSION").into(),
        };
        let labels = RunLabels {
            run_id: folder.run_id(),
            scenario: scenario.scenario.name.clone(),
            algo: run.algo.name().into(),
            backend: run.backend.name().into(),
            phase: crate::metrics::TRAIN.into(),
            sumo_version: crate::sumo::binary::sumo_version(),
        };
        let rolling = records.iter().rev().take(ROLLING).rev().map(|r| r.outcome).collect();
        // The `best` rule's state: as saved, else replayed over the episodes so far (taking
        // their networks as learned).
        let (best, underway) = match resumed {
            Some(state) => (state.best, state.underway),
            None => {
                let mut best = BestTracker::new(config.agent.best_rule, run.episodes);
                for r in records.iter().filter(|r| r.outcome.counts_in_rates()) {
                    best.observe(r.at.episode, r.summary.reward, true);
                }
                (best, Vec::new())
            }
        };
        // Environment i of n plays the episodes i, i + n, ... counted from the run's first seed.
        let n = config.agent.envs(run.algo) as u64;
        let first_seed = train_seed(run.seed, 0);
        let first_env_episodes =
            records.iter().filter(|r| r.at.seed.wrapping_sub(first_seed) % n == 0).count() as u64;
        let progress = Progress::new(
            run.episodes,
            "train",
            "episodes",
            "{msg} [{bar:25}] {pos}/{len} episodes, eta {eta}",
        );
        let book = Book {
            folder,
            config,
            meta,
            labels,
            records,
            rolling,
            best,
            first_env_episodes,
            progress,
            started: Instant::now(),
            steps_before: 0,
            last_state: Instant::now(),
        };
        Ok(Trainer { book, learning, underway })
    }

    pub fn checkpoint_path(&self, name: &str) -> std::path::PathBuf {
        self.book.folder.checkpoint(name)
    }

    pub fn records(&self) -> &[EpisodeRecord] {
        &self.book.records
    }

    /// The outcome rates of the last [`ROLLING`] episodes.
    pub fn rolling_rates(&self) -> Rates {
        let records = &self.book.records;
        Rates::of(&records[records.len().saturating_sub(ROLLING)..])
    }

    /// Trains until the run has its configured number of episodes.
    pub fn run(&mut self) -> Result<(), StudyError> {
        let book = &mut self.book;
        book.progress.set_position(book.records.len() as u64);
        book.started = Instant::now();
        book.steps_before = self.learning.checkpointable().env_steps();
        let underway = std::mem::take(&mut self.underway);
        let trained = match &mut self.learning {
            LearnerAndEnvs::Dqn { dqn, env } => train_dqn(dqn, env, book),
            LearnerAndEnvs::OnPolicy { learner, envs } => {
                train_on_policy(learner, envs, book, underway)
            }
        };
        book.progress.finish_and_clear();
        let trained_net = self.learning.checkpointable();
        if let Err(e) = trained {
            // Whatever stopped the run, every finished episode is written first.
            if let Err(flush) = book.checkpoint(trained_net) {
                tracing::error!(
                    "writing the finished episodes after the error failed too: {flush:#}"
                );
            }
            return Err(e);
        }
        if book.budget_left() {
            // Stopped on request at a safe point, which wrote the resumable state.
            tracing::warn!(
                "stopped: {} episodes finished and the training's state are kept; rerunning the \
                 command (or `cosim train --resume {}`) continues exactly",
                book.records.len(),
                book.folder.dir.display()
            );
            return self.close();
        }
        book.checkpoint(trained_net)?;
        if !book.folder.checkpoint("best").is_file() {
            // Too short a run for a full window of a network that learned: the last is all
            // there is, and later steps (cosim run, sweeps) test `best`.
            tracing::warn!(
                "no checkpoint qualified as best ({}): best is the last",
                book.best.requirement()
            );
            book.save(trained_net, "best")?;
        }
        // Finished: nothing is left to resume (and a state can be large).
        let state = book.folder.state();
        if state.is_file() {
            std::fs::remove_file(&state)
                .doing(|| format!("removing the finished run's {}", state.display()))?;
        }
        self.close()
    }

    fn close(&mut self) -> Result<(), StudyError> {
        match &mut self.learning {
            LearnerAndEnvs::Dqn { env, .. } => env.close()?,
            LearnerAndEnvs::OnPolicy { envs, .. } => envs.close()?,
        }
        Ok(())
    }
}

/// Restores the learner from the folder's resumable state, where it has one that fits
/// ([`read_state`]), and keeps the episodes it counts; returns the run's part of it.
fn restore_state(
    folder: &RunFolder,
    config: &TrainConfig,
    learner: &mut Learner,
    records: &mut Vec<EpisodeRecord>,
) -> Result<Option<RunState>, StudyError> {
    let state = folder.state();
    if !state.is_file() {
        return Ok(None);
    }
    match read_state(&state, config, records.len()) {
        Ok((snapshot, run)) => {
            learner.restore(&snapshot).doing(|| format!("resuming from {}", state.display()))?;
            records.truncate(run.records as usize);
            Ok(Some(run))
        }
        Err(why) => {
            tracing::warn!("{}: {why}; resuming from the last checkpoint", state.display());
            Ok(None)
        }
    }
}

/// Loads the learner's weights from the folder's `last` checkpoint and keeps the episodes it
/// learned from (not exact: what a checkpoint does not hold starts afresh).
fn restore_last(
    folder: &RunFolder,
    scenario: &LoadedScenario,
    config: &TrainConfig,
    learner: &mut Learner,
    records: &mut Vec<EpisodeRecord>,
) -> Result<(), StudyError> {
    let last = folder.checkpoint("last");
    if !last.is_file() {
        records.clear();
        return Ok(());
    }
    let (shape, actions) = shape_of(scenario);
    let meta = learner.load(&last, config.run.algo, shape, actions)?;
    // Episodes after the last checkpoint are not in the network: train them again.
    records.retain(|r| r.at.episode < meta.episodes);
    if meta.episodes < config.run.episodes {
        tracing::warn!(
            "resuming from the last checkpoint (episode {}): not exactly the run it continues \
             (no resumable state)",
            meta.episodes
        );
    }
    Ok(())
}

/// The resumable state at `path`, if it is whole, of this configuration, and counts no more
/// episodes than the episodes table holds (`rows`); else why not.
fn read_state(
    path: &Path,
    config: &TrainConfig,
    rows: usize,
) -> Result<(Snapshot, RunState), String> {
    let snapshot = Snapshot::read(path).map_err(|e| e.to_string())?;
    let run: RunState = snapshot.part("run").map_err(|e| e.to_string())?;
    if run.config_hash != config.hash() {
        return Err("it was written by another configuration of the run".into());
    }
    if run.records as usize > rows {
        return Err(format!(
            "it counts {} episodes where the episodes table holds {rows}",
            run.records
        ));
    }
    Ok((snapshot, run))
}

/// A fresh learner for the run's algorithm on the scenario's shapes. PPO's decay runs over
/// the planned steps: at most one per decision of every episode.
fn new_learner(scenario: &LoadedScenario, config: &TrainConfig) -> Result<Learner, StudyError> {
    let (shape, actions) = shape_of(scenario);
    let e = &scenario.scenario.episode;
    let per_episode = (e.time_limit_s / e.decision_period_s).ceil() as u64;
    Ok(Learner::new(
        config.run.algo,
        &config.agent,
        shape,
        actions,
        config.run.episodes * per_episode,
        config.run.seed,
    )?)
}

fn train_dqn(dqn: &mut Dqn, env: &mut JunctionEnv, book: &mut Book) -> Result<(), StudyError> {
    let run = book.config.run.clone();
    while (book.records.len() as u64) < run.episodes {
        if book.safe_point(&*dqn, &[])? {
            break;
        }
        let episode = book.records.len() as u64;
        let seed = train_seed(run.seed, episode);
        let clock = Instant::now();
        let next = (episode + 1 < run.episodes).then(|| train_seed(run.seed, episode + 1));
        let played = env
            .play_then(seed, next, &mut Exploring(dqn, &book.config.agent))
            .doing(|| format!("training episode {episode} (seed {seed})"))?;
        book.finish_episode(&*dqn, &played.summary, seed, played.sumo_seed, clock, true)?;
    }
    Ok(())
}

fn train_on_policy(
    learner: &mut OnPolicy,
    envs: &mut VecEnv,
    book: &mut Book,
    underway: Vec<Underway>,
) -> Result<(), StudyError> {
    let n = envs.len();
    let first = book.records.len() as u64;
    let mut slots: Vec<Option<Slot>> = (0..n).map(|_| None).collect();
    if underway.is_empty() {
        let starts = (first..first + n as u64).map(Some).collect();
        start_episodes(envs, learner, book, &mut slots, starts)?;
    } else {
        continue_episodes(envs, book, &mut slots, underway)?;
    }
    while book.budget_left() {
        if learner.at_rollout_boundary() {
            let underway: Vec<Underway> = slots.iter().flatten().map(Slot::underway).collect();
            if book.safe_point(&*learner, &underway)? {
                break;
            }
        }
        let running: Vec<&Slot> = slots
            .iter()
            .map(|s| s.as_ref().expect("every environment has started an episode"))
            .collect();
        let batch =
            Tensor::stack(&running.iter().map(|r| tensor_of(&r.obs)).collect::<Vec<_>>(), 0);
        let actions: Vec<usize> =
            learner.act(&batch, true).into_iter().map(|a| a as usize).collect();
        let mut steps: Vec<Step> = Vec::with_capacity(n);
        let mut summaries = Vec::with_capacity(n);
        for answer in envs.step(&actions) {
            let (step, summary) = answer?;
            steps.push(step);
            summaries.push(summary);
        }
        let mut finals = Vec::with_capacity(n);
        let mut starts = vec![None; n];
        for i in 0..n {
            finals.push(summaries[i].is_some().then(|| tensor_of(&steps[i].obs)));
            let slot = slots[i].as_mut().expect("running");
            match &summaries[i] {
                Some(summary) => {
                    let (seed, sumo_seed, clock) = (slot.seed, slot.sumo_seed, slot.clock);
                    starts[i] = Some(slot.episode + n as u64);
                    // Several environments may end episodes in the same step: keep only as many
                    // as the run asks for.
                    if book.budget_left() {
                        book.finish_episode(&*learner, summary, seed, sumo_seed, clock, i == 0)?;
                    }
                }
                None => {
                    slot.obs = steps[i].obs.clone();
                    slot.actions.push(actions[i]);
                }
            }
        }
        start_episodes(envs, learner, book, &mut slots, starts)?;
        if !book.budget_left() {
            break;
        }
        let next: Vec<Tensor> =
            slots.iter().map(|s| tensor_of(&s.as_ref().expect("running").obs)).collect();
        let rewards: Vec<f64> = steps.iter().map(|s| s.reward).collect();
        let terminated: Vec<bool> = steps.iter().map(|s| book.config.agent.terminal(s)).collect();
        let truncated: Vec<bool> = steps.iter().map(|s| s.truncated).collect();
        learner.observe(&rewards, &terminated, &truncated, &Tensor::stack(&next, 0), &finals);
    }
    Ok(())
}

/// Starts episode `starts[i]` in environment `i` where one is given (environment `i` of `n`
/// plays episodes `i`, `i + n`, …, each prefetching its next). An episode that ends before
/// its start (no_start, or a simulation lost while resetting) is recorded and that
/// environment's next one started instead, until each has started or the run has all its
/// episodes.
fn start_episodes(
    envs: &mut VecEnv,
    learner: &OnPolicy,
    book: &mut Book,
    slots: &mut [Option<Slot>],
    mut starts: Vec<Option<u64>>,
) -> Result<(), StudyError> {
    let n = slots.len() as u64;
    let run_seed = book.config.run.seed;
    while starts.iter().any(Option::is_some) && book.budget_left() {
        let seeds: Vec<Option<(u64, u64)>> = starts
            .iter()
            .map(|e| e.map(|e| (train_seed(run_seed, e), train_seed(run_seed, e + n))))
            .collect();
        let resets = envs.reset_some(&seeds);
        for (i, reset) in resets.into_iter().enumerate() {
            let (Some(reset), Some(episode)) = (reset, starts[i].take()) else { continue };
            let seed = train_seed(run_seed, episode);
            match reset.doing(|| format!("training episode {episode}"))? {
                Reset::Started(obs, info) => {
                    slots[i] = Some(Slot {
                        episode,
                        seed,
                        sumo_seed: info.sumo_seed,
                        clock: Instant::now(),
                        obs,
                        actions: Vec::new(),
                    })
                }
                Reset::Unstarted(summary) => {
                    if book.budget_left() {
                        book.finish_episode(
                            learner,
                            &summary,
                            seed,
                            crate::env::sumo_seed(seed),
                            Instant::now(),
                            i == 0,
                        )?;
                    }
                    starts[i] = Some(episode + n);
                }
            }
        }
    }
    Ok(())
}

/// Starts again the episodes a resumable state had under way, each played again to where the
/// run stopped (the same seed and actions give the same episode), each environment then
/// prefetching its next episode as it would have.
fn continue_episodes(
    envs: &mut VecEnv,
    book: &Book,
    slots: &mut [Option<Slot>],
    underway: Vec<Underway>,
) -> Result<(), StudyError> {
    ensure!(
        underway.len() == slots.len(),
        "the resumable state has {} episodes under way for {} environments",
        underway.len(),
        slots.len()
    );
    let (n, run_seed) = (slots.len() as u64, book.config.run.seed);
    let seeds: Vec<Option<(u64, u64)>> =
        underway.iter().map(|u| Some((u.seed, train_seed(run_seed, u.episode + n)))).collect();
    for (i, reset) in envs.reset_some(&seeds).into_iter().enumerate() {
        let u = &underway[i];
        let reset = reset.expect("reset_some answers every environment it was given a seed for");
        match reset.doing(|| format!("resuming training episode {}", u.episode))? {
            Reset::Started(obs, info) => {
                slots[i] = Some(Slot {
                    episode: u.episode,
                    seed: u.seed,
                    sumo_seed: info.sumo_seed,
                    clock: Instant::now(),
                    obs,
                    actions: Vec::new(),
                })
            }
            Reset::Unstarted(_) => {
                return Err(StudyError::NotRepeated(format!(
                    "training episode {} (seed {}) did not start again",
                    u.episode, u.seed
                )));
            }
        }
    }
    let longest = underway.iter().map(|u| u.actions.len()).max().unwrap_or(0);
    for k in 0..longest {
        let work: Vec<Option<Work>> =
            underway.iter().map(|u| u.actions.get(k).map(|&a| Work::Step(a))).collect();
        for (i, done) in envs.advance(&work).into_iter().enumerate() {
            let Some(done) = done else { continue };
            let u = &underway[i];
            let slot = slots[i].as_mut().expect("started above");
            match done.doing(|| format!("replaying training episode {}", u.episode))? {
                Done::Step((step, None)) => {
                    slot.obs = step.obs;
                    slot.actions.push(u.actions[k]);
                }
                _ => {
                    return Err(StudyError::NotRepeated(format!(
                        "training episode {} (seed {}) ended after {} of its {} replayed \
                         actions: the simulation did not repeat itself",
                        u.episode,
                        u.seed,
                        k + 1,
                        u.actions.len()
                    )));
                }
            }
        }
    }
    Ok(())
}
