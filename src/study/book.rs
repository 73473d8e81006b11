//! The record of a training run as it goes: its episodes (numbered in the order they end),
//! the rolling windows of outcomes and rewards, the episode budget, the progress shown, and
//! the checkpoint rule: `last` with the episodes table every K episodes and at the end,
//! `episode-N` every K, `best` whenever the run's [`BestRule`](crate::agent::best::BestRule) says.

use super::error::StudyError;
use std::collections::VecDeque;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::progress::Progress;

use super::folder::{RunFolder, TrainConfig};
use crate::agent::best::BestTracker;
use crate::agent::checkpoint::CheckpointMeta;
use crate::agent::snapshot::Snapshot;
use crate::agent::{Algo, Checkpointable};
use crate::env::EpisodeSummary;
use crate::env::outcome::Outcome;
use crate::metrics::{EpisodeRecord, Place, Rates, RunLabels};

/// The window of the rolling rates shown while training.
pub const ROLLING: usize = 100;

/// An environment's episode under way when a resumable state was written: its number, its
/// seed and the actions played so far. A resumed run plays them again (an episode is its seed
/// and its actions) and goes on from there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct Underway {
    pub(super) episode: u64,
    pub(super) seed: u64,
    pub(super) actions: Vec<usize>,
}

/// The run's part of a resumable state, beside the learner's: how many of the episodes
/// table's rows it had (later rows are trained again), the `best` rule's state, the episodes
/// under way.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct RunState {
    pub(super) config_hash: String,
    pub(super) records: u64,
    pub(super) best: BestTracker,
    pub(super) underway: Vec<Underway>,
}

/// The record of a run as it goes: its episodes, the rolling windows, the budget, and the
/// checkpoints they call for.
pub(super) struct Book {
    pub(super) folder: RunFolder,
    pub(super) config: TrainConfig,
    /// The sidecar of every checkpoint but its counters.
    pub(super) meta: CheckpointMeta,
    pub(super) labels: RunLabels,
    pub(super) records: Vec<EpisodeRecord>,
    pub(super) rolling: VecDeque<Outcome>,
    /// The `best` rule's state over the episodes that count in rates.
    pub(super) best: BestTracker,
    /// Episodes the first environment has finished (A2C's budget, as the study counted it).
    pub(super) first_env_episodes: u64,
    pub(super) progress: Progress,
    pub(super) started: Instant,
    pub(super) steps_before: u64,
    /// When the last resumable state was written (or the run started).
    pub(super) last_state: Instant,
}

impl Book {
    /// Records the episode that just ended (its `summary`) and writes the checkpoints it calls
    /// for; `first_env`: it was the first environment's. Episodes are numbered in the order they end (with several environments that is
    /// not the order they started in; each keeps the seed it started with).
    pub(super) fn finish_episode(
        &mut self,
        learner: &dyn Checkpointable,
        summary: &EpisodeSummary,
        seed: u64,
        sumo_seed: u64,
        clock: Instant,
        first_env: bool,
    ) -> Result<(), StudyError> {
        self.first_env_episodes += u64::from(first_env);
        let episode = self.records.len() as u64;
        let at = Place { seed, sumo_seed, trial: 0, episode, global_step: learner.env_steps() };
        let record = EpisodeRecord::new(&self.labels, at, clock.elapsed().as_secs_f64(), summary)?;
        let outcome = record.outcome;
        self.folder.monitor(&record)?;
        self.records.push(record);
        self.rolling.push_back(outcome);
        if self.rolling.len() > ROLLING {
            self.rolling.pop_front();
        }
        let done = self.records.len() as u64;
        if outcome.counts_in_rates()
            && self.best.observe(episode, summary.reward, learner.has_learned())
        {
            self.save(learner, "best")?;
        }
        if done.is_multiple_of(self.config.run.checkpoint_every.max(1)) {
            self.save(learner, &format!("episode-{done}"))?;
            self.checkpoint(learner)?;
        }
        self.show_progress(learner);
        Ok(())
    }

    /// The progress bar's message (speed, rolling rates) and position.
    fn show_progress(&self, learner: &dyn Checkpointable) {
        let rate = (learner.env_steps() - self.steps_before) as f64
            / self.started.elapsed().as_secs_f64().max(1e-9);
        let rolling = Rates::of_outcomes(self.rolling.iter().map(|&o| (o, 0.0)));
        self.progress.set_message(format!(
            "{} {:.0} steps/s, last {}: collision {:.0}% success {:.0}%",
            self.config.run.algo.name(),
            rate,
            self.rolling.len(),
            rolling.percent(Outcome::Collision),
            rolling.percent(Outcome::Success)
        ));
        self.progress.set_position(self.budget_used());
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

    /// Whether the run has episodes left to train (a run stopped on request has).
    pub(super) fn budget_left(&self) -> bool {
        self.budget_used() < self.config.run.episodes
    }

    pub(super) fn save(&self, learner: &dyn Checkpointable, name: &str) -> Result<(), StudyError> {
        let meta = CheckpointMeta {
            episodes: self.records.len() as u64,
            env_steps: learner.env_steps(),
            ..self.meta.clone()
        };
        Ok(learner.save(&self.folder.checkpoint(name), &meta)?)
    }

    /// A point where the learner's state is whole (between DQN's episodes, at an on-policy
    /// rollout's boundary), with the episodes `underway`. On a stop request, writes everything
    /// finished and the resumable state, and returns true: stop here. Otherwise writes them
    /// when a state is due.
    pub(super) fn safe_point(
        &mut self,
        learner: &dyn Checkpointable,
        underway: &[Underway],
    ) -> Result<bool, StudyError> {
        let stop = crate::interrupt::requested();
        if stop || self.last_state.elapsed() >= Duration::from_secs(self.config.run.state_every_s) {
            // The table first: a state never counts more episodes than the table holds.
            self.checkpoint(learner)?;
            let mut snapshot = Snapshot::default();
            learner.snapshot(&mut snapshot)?;
            let run = RunState {
                config_hash: self.meta.config_hash.clone(),
                records: self.records.len() as u64,
                best: self.best.clone(),
                underway: underway.to_vec(),
            };
            snapshot.set("run", run);
            snapshot.write(&self.folder.state())?;
            self.last_state = Instant::now();
        }
        Ok(stop)
    }

    /// The episodes table and `last`, together: the table first, so that whatever fails
    /// (a checkpoint that cannot be written) the finished episodes are on disk. A resumed run
    /// keeps only the episodes `last` has learned from.
    pub(super) fn checkpoint(&self, learner: &dyn Checkpointable) -> Result<(), StudyError> {
        let table = self.folder.write_episodes(&self.records);
        let last = self.save(learner, "last");
        table.and(last)
    }
}
