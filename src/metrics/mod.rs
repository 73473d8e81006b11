//! What runs measure, as data: one [`EpisodeRecord`] per episode, written to
//! `episodes.parquet` (DESIGN.md §7: columns may be added, never renamed) with polars,
//! atomically.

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

#[derive(Debug, thiserror::Error)]
pub enum MetricsError {
    #[error("building the episodes table: {0}")]
    Table(#[from] PolarsError),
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

/// Outcome rates of a set of episodes, sim_error excluded from the denominator.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Rates {
    pub episodes: usize,
    pub sim_errors: usize,
    /// Percent of the episodes that are not sim_error.
    pub collision: f64,
    pub success: f64,
    /// Frozen including blocked: the study's freezing rate.
    pub freezing: f64,
    pub blocked: f64,
    pub mean_reward: f64,
}

impl Rates {
    pub fn of(records: &[EpisodeRecord]) -> Rates {
        let valid: Vec<_> = records.iter().filter(|r| r.outcome != Outcome::SimError).collect();
        let n = valid.len().max(1) as f64;
        let pct = |f: &dyn Fn(Outcome) -> bool| 100.0 * valid.iter().filter(|r| f(r.outcome)).count() as f64 / n;
        Rates {
            episodes: records.len(),
            sim_errors: records.len() - valid.len(),
            collision: pct(&|o| o == Outcome::Collision),
            success: pct(&|o| o == Outcome::Success),
            freezing: pct(&|o| matches!(o, Outcome::Frozen | Outcome::Blocked)),
            blocked: pct(&|o| o == Outcome::Blocked),
            mean_reward: valid.iter().map(|r| r.reward).sum::<f64>() / n,
        }
    }
}
