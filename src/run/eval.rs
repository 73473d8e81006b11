//! The study's test protocol: T trials × N episodes of a policy on the fixed test seeds
//! ([`super::seeds::test_seed`]), each episode's start prefetched, every finished episode
//! written to `OUT/episodes.parquet` (also when the run stops early), and the table row of
//! the study: each rate as mean (std) over trials.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;

use super::seeds::test_seed;
use crate::agent::baseline::Baseline;
use crate::agent::policy::Policy;
use crate::backend::BackendKind;
use crate::env::JunctionEnv;
use crate::metrics::{EpisodeRecord, Place, Rates, RunLabels, stats, write_episodes};
use crate::progress::Progress;
use crate::scenario::LoadedScenario;

/// How often the table is rewritten during a long evaluation (a crash loses at most these).
const FLUSH_EVERY: usize = 100;

/// A test protocol.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Protocol {
    pub trials: u32,
    pub episodes_per_trial: u64,
    /// The run's seed: the test seeds (and so the traffic) follow from it.
    pub seed: u64,
}

#[derive(Debug, thiserror::Error)]
pub enum ProtocolError {
    #[error("{what} is {value}: a test protocol needs at least one trial of at least one episode")]
    Empty { what: &'static str, value: u64 },
    #[error(
        "{trials} trials × {episodes} episodes do not fit the test seeds (at most 2^24 episodes per run seed)"
    )]
    TooMany { trials: u32, episodes: u64 },
}

impl Protocol {
    /// A protocol, refused unless it has episodes to play and its seeds stay the run's own.
    pub fn new(trials: u32, episodes_per_trial: u64, seed: u64) -> Result<Protocol, ProtocolError> {
        if trials == 0 {
            return Err(ProtocolError::Empty { what: "the number of trials", value: 0 });
        }
        if episodes_per_trial == 0 {
            return Err(ProtocolError::Empty {
                what: "the number of episodes per trial",
                value: 0,
            });
        }
        if u64::from(trials).checked_mul(episodes_per_trial).is_none_or(|n| n > 1 << 24) {
            return Err(ProtocolError::TooMany { trials, episodes: episodes_per_trial });
        }
        Ok(Protocol { trials, episodes_per_trial, seed })
    }

    /// The seeds in the order they are played: (trial, episode, seed).
    pub fn seeds(&self) -> impl Iterator<Item = (u32, u64, u64)> + '_ {
        (0..self.trials).flat_map(move |t| {
            (0..self.episodes_per_trial)
                .map(move |e| (t, e, test_seed(self.seed, t, self.episodes_per_trial, e)))
        })
    }
}

/// What an evaluation wrote.
#[derive(Debug)]
pub struct Evaluation {
    pub records: Vec<EpisodeRecord>,
    pub table: PathBuf,
}

/// Plays `protocol` with `policy` on `scenario` (backend `backend`, worker processes started
/// from `program`) and writes `out/episodes.parquet` and `out/manifest.toml`.
pub fn evaluate(
    scenario: LoadedScenario,
    policy: &mut Policy,
    protocol: &Protocol,
    backend: BackendKind,
    out: &Path,
    program: &Path,
) -> anyhow::Result<Evaluation> {
    let name = scenario.scenario.name.clone();
    let actions = scenario.scenario.actions.set.clone();
    let mut env = JunctionEnv::prefetching(scenario, backend, program)?;
    if policy.is_sumo_driver() {
        env = env.with_sumo_driver();
    }
    let total = protocol.episodes_per_trial * u64::from(protocol.trials);
    let bar = Progress::new(
        total,
        "eval",
        "episodes",
        "{msg} [{bar:30}] {pos}/{len} episodes, {per_sec}, eta {eta}",
    );
    bar.set_message(format!("eval {} on {name}", policy.name()));
    let table = out.join("episodes.parquet");
    let labels = RunLabels {
        run_id: format!("eval-{}-{name}-s{}", policy.name(), protocol.seed),
        scenario: name,
        algo: policy.name().to_owned(),
        backend: format!("{backend:?}").to_lowercase(),
        phase: "test".into(),
        sumo_version: crate::sumo::binary::sumo_version(),
    };
    let mut records: Vec<EpisodeRecord> = Vec::new();
    let mut global_step = 0;
    super::manifest::write(out)?;
    let seeds: Vec<(u32, u64, u64)> = protocol.seeds().collect();
    let played = (|| -> anyhow::Result<()> {
        for (k, &(trial, episode, seed)) in seeds.iter().enumerate() {
            if crate::interrupt::requested() {
                tracing::warn!("interrupted: the {} finished episodes are written", records.len());
                break;
            }
            let started = Instant::now();
            let next = seeds.get(k + 1).map(|s| s.2);
            let mut player = policy.playing(&actions, seed);
            let played = env
                .play_then(seed, next, &mut player)
                .with_context(|| format!("episode {episode} of trial {trial} (seed {seed})"))?;
            global_step += player.decisions;
            let wall = started.elapsed().as_secs_f64();
            let at = Place { seed, sumo_seed: played.sumo_seed, trial, episode, global_step };
            records.push(EpisodeRecord::new(&labels, at, wall, &played.summary)?);
            if records.len().is_multiple_of(FLUSH_EVERY) {
                write_episodes(&table, &records)?;
            }
            bar.inc(1);
        }
        bar.finish_and_clear();
        Ok(())
    })();
    // Whatever stopped the run, every finished episode is written first.
    write_episodes(&table, &records)?;
    played?;
    env.close()?;
    Ok(Evaluation { records, table })
}

/// The policy `cosim eval` names: a baseline, or a checkpoint (with the agent settings of its
/// run folder; `greedy` for A2C and PPO to take their most likely action).
pub fn policy(
    baseline: Option<Baseline>,
    checkpoint: Option<&Path>,
    greedy: bool,
    scenario: &LoadedScenario,
) -> anyhow::Result<Policy> {
    Ok(match (checkpoint, baseline) {
        (Some(weights), _) => {
            let policy =
                Policy::trained(weights, &super::folder::agent_config_of(weights)?, scenario)?;
            if greedy { policy.greedy() } else { policy }
        }
        (None, Some(baseline)) => Policy::Baseline(baseline),
        (None, None) => anyhow::bail!("name a policy (--policy) or a checkpoint (--checkpoint)"),
    })
}

/// The study's table row: each rate as mean (std) over trials, in percent.
pub fn summary(
    policy: &str,
    scenario: &str,
    protocol: &Protocol,
    backend: BackendKind,
    records: &[EpisodeRecord],
) -> String {
    let trials: Vec<Rates> = (0..protocol.trials)
        .map(|t| Rates::of(records.iter().filter(|r| r.at.trial == t)))
        .collect();
    let all = Rates::of(records);
    let stat = |f: fn(&Rates) -> f64| {
        let values: Vec<f64> = trials.iter().map(f).collect();
        format!("{:.2} ({:.2})", stats::mean(&values), stats::std(&values))
    };
    [
        format!(
            "{policy} on {scenario}, {} trial(s) × {} episodes, {backend:?} backend; rates in % as mean (std) over trials",
            protocol.trials, protocol.episodes_per_trial
        ),
        format!("  collision {:>16}", stat(|r| r.collision)),
        format!("  success   {:>16}", stat(|r| r.success)),
        format!("  freezing  {:>16}   (blocked {:.2} of all)", stat(|r| r.freezing), all.blocked),
        format!("  reward    {:>16}", stat(|r| r.mean_reward)),
        format!("  no_start  {:>16}", all.no_starts),
        format!("  sim_error {:>16}", all.sim_errors),
    ]
    .join("\n")
}
