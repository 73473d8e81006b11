//! What runs measure, as data: one [`EpisodeRecord`] per episode, written to
//! `episodes.parquet` (DESIGN.md §7: columns may be added, never renamed) with polars,
//! atomically.

pub mod plots;
pub mod report;
pub mod stats;

use std::path::Path;

use polars::prelude::*;

use crate::atomic_file::{WriteError, write_atomically};
use crate::env::outcome::Outcome;

/// One row of `episodes.parquet`.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRecord {
    pub run_id: String,
    pub scenario: String,
    pub algo: String,
    pub backend: String,
    pub seed: u64,
    pub sumo_seed: u64,
    /// `train` or `test`.
    pub phase: String,
    pub trial: u32,
    pub episode: u64,
    /// Environment steps (decisions) of the run before this episode ended.
    pub global_step: u64,
    pub steps: u32,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    pub reward: f64,
    pub outcome: Outcome,
    pub collision_with: Option<String>,
    pub mean_speed_mps: f64,
    pub distance_m: f64,
    pub min_ttc_s: Option<f64>,
    pub min_pet_s: Option<f64>,
    pub max_drac_mps2: Option<f64>,
    pub cosim_version: String,
    pub sumo_version: String,
}

/// What every row of a run shares.
#[derive(Debug, Clone, PartialEq)]
pub struct RunLabels {
    pub run_id: String,
    pub scenario: String,
    pub algo: String,
    pub backend: String,
    pub phase: String,
    pub sumo_version: String,
}

impl EpisodeRecord {
    /// The row of one episode: its run's labels, where it stands in the run, and its summary
    /// (an episode without an outcome is a sim_error).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        labels: &RunLabels,
        seed: u64,
        sumo_seed: u64,
        trial: u32,
        episode: u64,
        global_step: u64,
        wall_time_s: f64,
        summary: &crate::env::EpisodeSummary,
    ) -> EpisodeRecord {
        EpisodeRecord {
            run_id: labels.run_id.clone(),
            scenario: labels.scenario.clone(),
            algo: labels.algo.clone(),
            backend: labels.backend.clone(),
            seed,
            sumo_seed,
            phase: labels.phase.clone(),
            trial,
            episode,
            global_step,
            steps: summary.steps,
            sim_time_s: summary.sim_time_s,
            wall_time_s,
            reward: summary.reward,
            outcome: summary.outcome.unwrap_or(Outcome::SimError),
            collision_with: summary.collision_with.clone(),
            mean_speed_mps: summary.mean_speed_mps,
            distance_m: summary.distance_m,
            min_ttc_s: summary.min_ttc_s,
            min_pet_s: summary.min_pet_s,
            max_drac_mps2: summary.max_drac_mps2,
            cosim_version: env!("CARGO_PKG_VERSION").into(),
            sumo_version: labels.sumo_version.clone(),
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum MetricsError {
    #[error("building the episodes table: {0}")]
    Table(#[from] PolarsError),
    #[error("cannot read {}: {source}", path.display())]
    Read { path: std::path::PathBuf, source: std::io::Error },
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// The records as a table with the documented column names.
pub fn episodes_frame(records: &[EpisodeRecord]) -> PolarsResult<DataFrame> {
    let col = |f: fn(&EpisodeRecord) -> String| records.iter().map(f).collect::<Vec<_>>();
    let num = |f: fn(&EpisodeRecord) -> f64| records.iter().map(f).collect::<Vec<_>>();
    let opt = |f: fn(&EpisodeRecord) -> Option<f64>| records.iter().map(f).collect::<Vec<_>>();
    let int = |f: fn(&EpisodeRecord) -> u64| records.iter().map(f).collect::<Vec<_>>();
    df!(
        "run_id" => col(|r| r.run_id.clone()),
        "scenario" => col(|r| r.scenario.clone()),
        "algo" => col(|r| r.algo.clone()),
        "backend" => col(|r| r.backend.clone()),
        "seed" => int(|r| r.seed),
        "sumo_seed" => int(|r| r.sumo_seed),
        "phase" => col(|r| r.phase.clone()),
        "trial" => records.iter().map(|r| r.trial).collect::<Vec<_>>(),
        "episode" => int(|r| r.episode),
        "global_step" => int(|r| r.global_step),
        "steps" => records.iter().map(|r| r.steps).collect::<Vec<_>>(),
        "sim_time_s" => num(|r| r.sim_time_s),
        "wall_time_s" => num(|r| r.wall_time_s),
        "reward" => num(|r| r.reward),
        "outcome" => col(|r| r.outcome.as_str().to_owned()),
        "collision_with" => records.iter().map(|r| r.collision_with.clone()).collect::<Vec<_>>(),
        "mean_speed_mps" => num(|r| r.mean_speed_mps),
        "distance_m" => num(|r| r.distance_m),
        "min_ttc_s" => opt(|r| r.min_ttc_s),
        "min_pet_s" => opt(|r| r.min_pet_s),
        "max_drac_mps2" => opt(|r| r.max_drac_mps2),
        "cosim_version" => col(|r| r.cosim_version.clone()),
        "sumo_version" => col(|r| r.sumo_version.clone()),
    )
}

/// Writes `records` to `path` as parquet, whole or not at all.
pub fn write_episodes(path: &Path, records: &[EpisodeRecord]) -> Result<(), MetricsError> {
    let mut bytes = Vec::new();
    ParquetWriter::new(&mut bytes).finish(&mut episodes_frame(records)?)?;
    write_atomically(path, |w| w.write_all(&bytes))?;
    Ok(())
}

/// Outcome rates of a set of episodes, no_start and sim_error excluded from the denominator.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Rates {
    pub episodes: usize,
    pub no_starts: usize,
    pub sim_errors: usize,
    /// Percent of the episodes that count in rates (not no_start, not sim_error).
    pub collision: f64,
    pub success: f64,
    /// Frozen including blocked: the study's freezing rate.
    pub freezing: f64,
    pub blocked: f64,
    pub mean_reward: f64,
}

impl Rates {
    pub fn of(records: &[EpisodeRecord]) -> Rates {
        let valid: Vec<_> = records.iter().filter(|r| r.outcome.counts_in_rates()).collect();
        let n = valid.len().max(1) as f64;
        let pct = |f: &dyn Fn(Outcome) -> bool| 100.0 * valid.iter().filter(|r| f(r.outcome)).count() as f64 / n;
        Rates {
            episodes: records.len(),
            no_starts: records.iter().filter(|r| r.outcome == Outcome::NoStart).count(),
            sim_errors: records.iter().filter(|r| r.outcome == Outcome::SimError).count(),
            collision: pct(&|o| o == Outcome::Collision),
            success: pct(&|o| o == Outcome::Success),
            freezing: pct(&|o| matches!(o, Outcome::Frozen | Outcome::Blocked)),
            blocked: pct(&|o| o == Outcome::Blocked),
            mean_reward: valid.iter().map(|r| r.reward).sum::<f64>() / n,
        }
    }
}

/// Reads an `episodes.parquet` written by [`write_episodes`] back into records.
pub fn read_episodes(path: &Path) -> Result<Vec<EpisodeRecord>, MetricsError> {
    let file = std::fs::File::open(path)
        .map_err(|source| MetricsError::Read { path: path.to_owned(), source })?;
    records_of(&ParquetReader::new(file).finish()?)
}

/// The records of an episodes table.
pub fn records_of(df: &DataFrame) -> Result<Vec<EpisodeRecord>, MetricsError> {
    let strings = |name: &str| -> PolarsResult<Vec<Option<String>>> {
        Ok(df.column(name)?.str()?.iter().map(|s| s.map(str::to_owned)).collect())
    };
    let floats = |name: &str| -> PolarsResult<Vec<Option<f64>>> { Ok(df.column(name)?.f64()?.iter().collect()) };
    let u64s = |name: &str| -> PolarsResult<Vec<u64>> { Ok(df.column(name)?.u64()?.iter().map(Option::unwrap_or_default).collect()) };
    let u32s = |name: &str| -> PolarsResult<Vec<u32>> { Ok(df.column(name)?.u32()?.iter().map(Option::unwrap_or_default).collect()) };
    let (run_id, scenario, algo, backend, phase, outcome, collision_with, cosim_version, sumo_version) = (
        strings("run_id")?,
        strings("scenario")?,
        strings("algo")?,
        strings("backend")?,
        strings("phase")?,
        strings("outcome")?,
        strings("collision_with")?,
        strings("cosim_version")?,
        strings("sumo_version")?,
    );
    let (seed, sumo_seed, episode, global_step) = (u64s("seed")?, u64s("sumo_seed")?, u64s("episode")?, u64s("global_step")?);
    let (trial, steps) = (u32s("trial")?, u32s("steps")?);
    let (sim_time, wall_time, reward, speed, distance) =
        (floats("sim_time_s")?, floats("wall_time_s")?, floats("reward")?, floats("mean_speed_mps")?, floats("distance_m")?);
    let (ttc, pet, drac) = (floats("min_ttc_s")?, floats("min_pet_s")?, floats("max_drac_mps2")?);
    let text = |v: &Option<String>| v.clone().unwrap_or_default();
    Ok((0..df.height())
        .map(|i| EpisodeRecord {
            run_id: text(&run_id[i]),
            scenario: text(&scenario[i]),
            algo: text(&algo[i]),
            backend: text(&backend[i]),
            seed: seed[i],
            sumo_seed: sumo_seed[i],
            phase: text(&phase[i]),
            trial: trial[i],
            episode: episode[i],
            global_step: global_step[i],
            steps: steps[i],
            sim_time_s: sim_time[i].unwrap_or_default(),
            wall_time_s: wall_time[i].unwrap_or_default(),
            reward: reward[i].unwrap_or_default(),
            outcome: Outcome::ALL.into_iter().find(|o| Some(o.as_str()) == outcome[i].as_deref()).unwrap_or(Outcome::SimError),
            collision_with: collision_with[i].clone(),
            mean_speed_mps: speed[i].unwrap_or_default(),
            distance_m: distance[i].unwrap_or_default(),
            min_ttc_s: ttc[i],
            min_pet_s: pet[i],
            max_drac_mps2: drac[i],
            cosim_version: text(&cosim_version[i]),
            sumo_version: text(&sumo_version[i]),
        })
        .collect())
}
