//! The study's test protocol, for any player: T trials × N episodes on the fixed test seeds
//! ([`crate::env::seeds::test_seed`]), each episode's start prefetched, every finished episode written to
//! `OUT/episodes.parquet` (also when the run stops early) beside `OUT/manifest.toml`, and the
//! table row of the study: each rate as mean (std) over trials. The CLI's `cosim eval` plays
//! it with its policies, the Python package's `cosim.evaluate` with a Python callable.

pub mod manifest;

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::backend::BackendKind;
use crate::env::seeds::test_seed;
use crate::env::{EnvError, JunctionEnv, Player};
use crate::metrics::{EpisodeRecord, MetricsError, Place, Rates, RunLabels, stats, write_episodes};
use crate::progress::Progress;
use crate::scenario::LoadedScenario;

/// How often the table is rewritten during a long evaluation (a crash loses at most these).
const FLUSH_EVERY: usize = 100;

/// Episodes in a trial of the study's test protocol.
pub const STUDY_EPISODES_PER_TRIAL: u64 = 100;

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

/// Why a test run stopped before its last episode (the episodes finished before are written).
#[derive(Debug, thiserror::Error)]
pub enum TestError {
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error("episode {episode} of trial {trial} (seed {seed}): {source}")]
    Episode { trial: u32, episode: u64, seed: u64, source: EnvError },
    #[error(transparent)]
    Metrics(#[from] MetricsError),
    #[error(transparent)]
    Write(#[from] crate::atomic_file::WriteError),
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

    /// How many episodes the protocol plays.
    pub fn episodes(&self) -> u64 {
        self.episodes_per_trial * u64::from(self.trials)
    }
}

/// What is tested: the name the tables give it, and whether SUMO's own driver drives the
/// ego (the `sumo` reference policy; its players' actions are then ignored).
#[derive(Debug, Clone)]
pub struct Tested {
    pub name: String,
    pub sumo_drives: bool,
}

/// Where a test run happens: the simulation backend, the folder it writes, the program that
/// worker processes run, and the libtorch version its manifest names.
#[derive(Debug, Clone)]
pub struct Setting<'a> {
    pub backend: BackendKind,
    pub out: &'a Path,
    pub program: &'a Path,
    pub libtorch_version: &'a str,
}

/// What an evaluation wrote.
#[derive(Debug)]
pub struct Evaluation {
    pub records: Vec<EpisodeRecord>,
    pub table: PathBuf,
}

/// Plays `protocol` on `scenario` with `player` (told each episode's seed as it begins), and
/// writes `out/episodes.parquet` and `out/manifest.toml`.
pub fn evaluate(
    scenario: LoadedScenario,
    tested: &Tested,
    protocol: &Protocol,
    setting: &Setting<'_>,
    player: &mut impl Player,
) -> Result<Evaluation, TestError> {
    let name = scenario.scenario.name.clone();
    let mut env = JunctionEnv::prefetching(scenario, setting.backend, setting.program)
        .map_err(EnvError::from)?;
    if tested.sumo_drives {
        env = env.with_sumo_driver();
    }
    let bar = Progress::new(
        protocol.episodes(),
        "eval",
        "episodes",
        "{msg} [{bar:30}] {pos}/{len} episodes, {per_sec}, eta {eta}",
    );
    bar.set_message(format!("eval {} on {name}", tested.name));
    let table = setting.out.join("episodes.parquet");
    let labels = RunLabels {
        run_id: format!("eval-{}-{name}-s{}", tested.name, protocol.seed),
        scenario: name,
        algo: tested.name.clone(),
        backend: setting.backend.name().to_owned(),
        phase: crate::metrics::TEST.into(),
        sumo_version: crate::sumo::binary::sumo_version(),
    };
    let mut records: Vec<EpisodeRecord> = Vec::new();
    let mut global_step = 0;
    manifest::write(setting.out, setting.libtorch_version)?;
    let seeds: Vec<(u32, u64, u64)> = protocol.seeds().collect();
    let played = (|| -> Result<(), TestError> {
        for (k, &(trial, episode, seed)) in seeds.iter().enumerate() {
            if crate::interrupt::requested() {
                tracing::warn!("interrupted: the {} finished episodes are written", records.len());
                break;
            }
            let started = Instant::now();
            let next = seeds.get(k + 1).map(|s| s.2);
            player.begin(seed);
            let played = env
                .play_then(seed, next, player)
                .map_err(|source| TestError::Episode { trial, episode, seed, source })?;
            global_step += u64::from(played.summary.steps);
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
