//! What runs measure, as data: one [`EpisodeRecord`] per episode, written to
//! `episodes.parquet` (docs/design.md, "Files": columns may be added, never renamed) with polars,
//! atomically; read back from cosim's tables and other tools' ([`read_table`]); the study's
//! rates of a set of episodes ([`Rates`]).

pub mod plots;
pub mod report;
pub mod stats;
pub mod summary;

use std::path::{Path, PathBuf};

use polars::prelude::*;

use crate::atomic_file::{WriteError, write_atomically};
use crate::env::EpisodeSummary;
use crate::env::cause::{Blockage, CollisionCause};
use crate::env::outcome::Outcome;
use crate::env::safety::{Exposure, SsmExtremes};

/// The phase of a training episode, in `episodes.parquet`'s `phase` column.
pub const TRAIN: &str = "train";
/// The phase of a test episode.
pub const TEST: &str = "test";

/// One row of `episodes.parquet`. Read from a table that lacks a column, its label is ""
/// (backend, cosim_version, sumo_version) and its figure NaN or `None` (see `summary`).
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRecord {
    pub run_id: String,
    pub scenario: String,
    pub algo: String,
    pub backend: String,
    /// [`TRAIN`] or [`TEST`].
    pub phase: String,
    pub at: Place,
    /// NaN where the table has no wall time (a table of another tool, or one written before
    /// the column was added).
    pub wall_time_s: f64,
    /// The row's outcome: the summary's, or sim_error for an episode that has none.
    pub outcome: Outcome,
    /// The episode's figures as the environment summed them up. Read from a table, its
    /// outcome is the row's, and a figure whose column the table lacks is NaN (a float) or
    /// `None` (an optional one).
    pub summary: EpisodeSummary,
    pub cosim_version: String,
    pub sumo_version: String,
}

/// Where an episode stands in its run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Place {
    pub seed: u64,
    pub sumo_seed: u64,
    pub trial: u32,
    pub episode: u64,
    /// Environment steps (decisions) of the run before this episode ended.
    pub global_step: u64,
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
    /// The row of one episode that ended: its run's labels, where it stands in the run, and
    /// its summary, which has its outcome (a lost simulation's is sim_error); one without is
    /// refused, never recorded as some outcome.
    pub fn new(
        labels: &RunLabels,
        at: Place,
        wall_time_s: f64,
        summary: &EpisodeSummary,
    ) -> Result<EpisodeRecord, MetricsError> {
        let outcome = summary.outcome.ok_or(MetricsError::NoOutcome { seed: at.seed })?;
        Ok(EpisodeRecord {
            run_id: labels.run_id.clone(),
            scenario: labels.scenario.clone(),
            algo: labels.algo.clone(),
            backend: labels.backend.clone(),
            phase: labels.phase.clone(),
            at,
            wall_time_s,
            outcome,
            summary: summary.clone(),
            cosim_version: env!("CARGO_PKG_VERSION").into(),
            sumo_version: labels.sumo_version.clone(),
        })
    }
}

/// Why episodes could not be written, or a table could not be read as episodes. A table is
/// refused rather than read into rates it does not hold: every error names the file, and
/// where it is about one cell, its row (0-based, in the table) and column.
#[derive(Debug, thiserror::Error)]
pub enum MetricsError {
    #[error("building the episodes table: {0}")]
    Table(#[from] PolarsError),
    #[error("cannot read {}: {source}", path.display())]
    Read { path: PathBuf, source: std::io::Error },
    #[error("cannot read {} as a parquet table: {source}", path.display())]
    Parquet { path: PathBuf, source: PolarsError },
    #[error(
        "cannot read {}: it has no column {column}, without which its rates mean nothing (needed: {})",
        path.display(),
        REQUIRED.join(", ")
    )]
    MissingColumn { path: PathBuf, column: &'static str },
    #[error("cannot read {}: column {column} is of type {found}; accepted: {accepted}", path.display())]
    ColumnType { path: PathBuf, column: &'static str, found: String, accepted: &'static str },
    #[error("cannot read {}: row {row}, column {column} has no value (null); it needs one in every row", path.display())]
    NullValue { path: PathBuf, row: usize, column: &'static str },
    #[error("cannot read {}: row {row}, column outcome: unknown outcome {value:?}; accepted: {}", path.display(), outcomes())]
    UnknownOutcome { path: PathBuf, row: usize, value: String },
    #[error("cannot read {}: row {row}, column {column}: {value} is not {accepted}", path.display())]
    BadValue {
        path: PathBuf,
        row: usize,
        column: &'static str,
        value: String,
        accepted: &'static str,
    },
    #[error(transparent)]
    Write(#[from] WriteError),
    #[error("the episode of seed {seed} has no outcome: it has not ended, so it has no row")]
    NoOutcome { seed: u64 },
}

fn outcomes() -> String {
    Outcome::ALL.map(Outcome::as_str).join(", ")
}

/// A field of [`Exposure`], to read and to set.
pub type ExposureField<T> = fn(&mut Exposure) -> &mut T;

/// The per-step measures' columns ([`Exposure`], empty without `safety.per_step`), after the
/// others: these, then [`EXPOSURE_MIN_TTC`], then [`EXPOSURE_COUNTS`].
pub const EXPOSURE_COLUMNS: [(&str, ExposureField<f64>); 7] = [
    ("tet_s", |e| &mut e.tet_s),
    ("tit_s2", |e| &mut e.tit_s2),
    ("tet_serious_s", |e| &mut e.tet_serious_s),
    ("tit_serious_s2", |e| &mut e.tit_serious_s2),
    ("max_jerk_mps3", |e| &mut e.max_jerk_mps3),
    ("rms_jerk_mps3", |e| &mut e.rms_jerk_mps3),
    ("max_decel_mps2", |e| &mut e.max_decel_mps2),
];

/// The least per-step TTC's column ([`Exposure::min_ttc_s`]).
pub const EXPOSURE_MIN_TTC: &str = "min_ttc_box_s";

/// The per-step counts' columns.
pub const EXPOSURE_COUNTS: [(&str, ExposureField<u32>); 3] = [
    ("conflicts", |e| &mut e.conflicts),
    ("serious_conflicts", |e| &mut e.serious_conflicts),
    ("hard_brakings", |e| &mut e.hard_brakings),
];

/// The records as a table with the documented column names.
pub fn episodes_frame(records: &[EpisodeRecord]) -> PolarsResult<DataFrame> {
    let mut frame = main_frame(records)?;
    for (name, field) in EXPOSURE_COLUMNS {
        let values: Vec<Option<f64>> =
            records.iter().map(|r| r.summary.exposure.map(|mut e| *field(&mut e))).collect();
        frame.with_column(Column::new(name.into(), values))?;
    }
    let min_ttc: Vec<Option<f64>> =
        records.iter().map(|r| r.summary.exposure.and_then(|e| e.min_ttc_s)).collect();
    frame.with_column(Column::new(EXPOSURE_MIN_TTC.into(), min_ttc))?;
    for (name, field) in EXPOSURE_COUNTS {
        let values: Vec<Option<u32>> =
            records.iter().map(|r| r.summary.exposure.map(|mut e| *field(&mut e))).collect();
        frame.with_column(Column::new(name.into(), values))?;
    }
    Ok(frame)
}

fn main_frame(records: &[EpisodeRecord]) -> PolarsResult<DataFrame> {
    let col = |f: fn(&EpisodeRecord) -> String| records.iter().map(f).collect::<Vec<_>>();
    let num = |f: fn(&EpisodeRecord) -> f64| records.iter().map(f).collect::<Vec<_>>();
    let opt = |f: fn(&EpisodeRecord) -> Option<f64>| records.iter().map(f).collect::<Vec<_>>();
    let int = |f: fn(&EpisodeRecord) -> u64| records.iter().map(f).collect::<Vec<_>>();
    // NaN (a speed a table did not hold) is written as null.
    let cause_real = |f: fn(&CollisionCause) -> f64| {
        let value = |c: &CollisionCause| Some(f(c)).filter(|v| v.is_finite());
        records.iter().map(|r| r.summary.cause.as_ref().and_then(value)).collect::<Vec<_>>()
    };
    let cause_text = |f: fn(&CollisionCause) -> Option<&str>| {
        records
            .iter()
            .map(|r| r.summary.cause.as_ref().and_then(f).map(str::to_owned))
            .collect::<Vec<_>>()
    };
    df!(
        "run_id" => col(|r| r.run_id.clone()),
        "scenario" => col(|r| r.scenario.clone()),
        "algo" => col(|r| r.algo.clone()),
        "backend" => col(|r| r.backend.clone()),
        "seed" => int(|r| r.at.seed),
        "sumo_seed" => int(|r| r.at.sumo_seed),
        "phase" => col(|r| r.phase.clone()),
        "trial" => records.iter().map(|r| r.at.trial).collect::<Vec<_>>(),
        "episode" => int(|r| r.at.episode),
        "global_step" => int(|r| r.at.global_step),
        "steps" => records.iter().map(|r| r.summary.steps).collect::<Vec<_>>(),
        "sim_time_s" => num(|r| r.summary.sim_time_s),
        "wall_time_s" => num(|r| r.wall_time_s),
        "reward" => num(|r| r.summary.reward),
        "outcome" => col(|r| r.outcome.as_str().to_owned()),
        "collision_with" => records.iter().map(|r| r.summary.collision_with.clone()).collect::<Vec<_>>(),
        "mean_speed_mps" => num(|r| r.summary.mean_speed_mps),
        "distance_m" => num(|r| r.summary.distance_m),
        "min_ttc_s" => opt(|r| r.summary.ssm.min_ttc_s),
        "min_pet_s" => opt(|r| r.summary.ssm.min_pet_s),
        "max_drac_mps2" => opt(|r| r.summary.ssm.max_drac_mps2),
        "other_collisions" => records.iter().map(|r| r.summary.other_collisions).collect::<Vec<_>>(),
        "cosim_version" => col(|r| r.cosim_version.clone()),
        "sumo_version" => col(|r| r.sumo_version.clone()),
        "collision_kind" => cause_text(|c| Some(c.kind.as_str())),
        "collision_lane" => cause_text(|c| Some(c.lane.as_str())),
        "collision_junction" => cause_text(CollisionCause::junction),
        "ego_collider" => records.iter().map(|r| r.summary.cause.as_ref().map(|c| c.ego_collider)).collect::<Vec<_>>(),
        "collision_ego_speed_mps" => cause_real(|c| c.ego_speed_mps),
        "collision_partner_speed_mps" => cause_real(|c| c.partner_speed_mps),
        "blocked_by" => records.iter().map(|r| r.summary.blockage.as_ref().map(|b| b.by.clone())).collect::<Vec<_>>(),
        "blocked_after_s" => records.iter().map(|r| r.summary.blockage.as_ref().map(|b| b.after_s)).collect::<Vec<_>>(),
        "max_mdrac_mps2" => opt(|r| r.summary.ssm.max_mdrac_mps2),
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

/// Counts of outcomes and the reward they sum to, added one episode at a time, whose
/// [`Tally::rates`] are [`Rates::of_outcomes`] of the episodes added (a cumulative curve in
/// one pass).
#[derive(Debug, Clone, Default)]
pub struct Tally {
    counts: [usize; Outcome::ALL.len()],
    episodes: usize,
    reward: f64,
}

impl Tally {
    pub fn add(&mut self, outcome: Outcome, reward: f64) {
        self.episodes += 1;
        self.counts[outcome as usize] += 1;
        if outcome.counts_in_rates() {
            self.reward += reward;
        }
    }

    pub fn rates(&self) -> Rates {
        let count = |o: Outcome| self.counts[o as usize];
        let n = Outcome::ALL
            .into_iter()
            .filter(|o| o.counts_in_rates())
            .map(count)
            .sum::<usize>()
            .max(1) as f64;
        let pct = |hits: usize| 100.0 * hits as f64 / n;
        Rates {
            episodes: self.episodes,
            no_starts: count(Outcome::NoStart),
            sim_errors: count(Outcome::SimError),
            collision: pct(count(Outcome::Collision)),
            success: pct(count(Outcome::Success)),
            freezing: pct(count(Outcome::Frozen) + count(Outcome::Blocked)),
            blocked: pct(count(Outcome::Blocked)),
            mean_reward: self.reward / n,
        }
    }
}

impl Rates {
    /// The one rule of the study's rates, over (outcome, total reward) per episode: percent of
    /// the episodes that count in rates (not no_start, not sim_error), frozen including
    /// blocked; the mean reward over the same episodes. 0 when none counts.
    pub fn of_outcomes(episodes: impl IntoIterator<Item = (Outcome, f64)>) -> Rates {
        let mut tally = Tally::default();
        for (outcome, reward) in episodes {
            tally.add(outcome, reward);
        }
        tally.rates()
    }

    /// The rates of `records`.
    pub fn of<'a>(records: impl IntoIterator<Item = &'a EpisodeRecord>) -> Rates {
        Rates::of_outcomes(records.into_iter().map(|r| (r.outcome, r.summary.reward)))
    }

    /// The episodes that count in rates.
    pub fn counted(&self) -> usize {
        self.episodes - self.no_starts - self.sim_errors
    }

    /// The rate of `outcome` (frozen: the freezing rate, blocked included); 0 for the outcomes
    /// that do not count in rates.
    pub fn percent(&self, outcome: Outcome) -> f64 {
        match outcome {
            Outcome::Collision => self.collision,
            Outcome::Success => self.success,
            Outcome::Frozen => self.freezing,
            Outcome::Blocked => self.blocked,
            Outcome::NoStart | Outcome::SimError => 0.0,
        }
    }
}

/// The columns without which a table's rates mean nothing: who played (run, scenario,
/// algorithm, phase), where in the run (seeds, trial, episode, steps: counts that have no
/// honest empty value), and how it ended (outcome, reward). Refused when missing, and
/// when a row has no value in one of them.
pub const REQUIRED: [&str; 12] = [
    "run_id",
    "scenario",
    "algo",
    "phase",
    "seed",
    "sumo_seed",
    "trial",
    "episode",
    "global_step",
    "steps",
    "outcome",
    "reward",
];

/// The records of one episodes table, and the columns it did not have.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodesTable {
    pub records: Vec<EpisodeRecord>,
    /// Columns the table lacks (written before they were added, or by another tool), read as
    /// empty: NaN for a float figure, `None` for an optional one, "" for a label. In the
    /// order of `episodes.parquet`.
    pub missing: Vec<&'static str>,
}

/// Reads an `episodes.parquet` (of cosim or of another tool) back into records.
pub fn read_episodes(path: &Path) -> Result<Vec<EpisodeRecord>, MetricsError> {
    Ok(read_table(path)?.records)
}

/// Reads an episodes table: integer columns of any width and signedness (and floats holding
/// whole numbers), strings as String, large strings or Categorical, floats of any float or
/// integer type. Columns outside [`REQUIRED`] may be missing.
pub fn read_table(path: &Path) -> Result<EpisodesTable, MetricsError> {
    let file = std::fs::File::open(path)
        .map_err(|source| MetricsError::Read { path: path.to_owned(), source })?;
    let df = ParquetReader::new(file).finish();
    let df = df.map_err(|source| MetricsError::Parquet { path: path.to_owned(), source })?;
    records_of(&df, path)
}

/// The records of an episodes table read from `source` (named in errors).
pub fn records_of(df: &DataFrame, source: &Path) -> Result<EpisodesTable, MetricsError> {
    let mut t = Columns { df, path: source, missing: Vec::new() };
    let read = ReadColumns::read(&mut t)?;
    let records = (0..df.height()).map(|i| read.record(i)).collect();
    let columns = episodes_frame(&[])?;
    t.missing.sort_by_key(|c| columns.get_column_names().iter().position(|o| o.as_str() == *c));
    Ok(EpisodesTable { records, missing: t.missing })
}

/// An episodes table's columns as the records' field types (`None` where a row or an optional
/// column has no value).
struct ReadColumns {
    run_id: Vec<String>,
    scenario: Vec<String>,
    algo: Vec<String>,
    phase: Vec<String>,
    seed: Vec<u64>,
    sumo_seed: Vec<u64>,
    trial: Vec<u32>,
    episode: Vec<u64>,
    global_step: Vec<u64>,
    steps: Vec<u32>,
    outcome: Vec<Outcome>,
    reward: Vec<f64>,
    backend: Vec<Option<String>>,
    collision_with: Vec<Option<String>>,
    cosim_version: Vec<Option<String>>,
    sumo_version: Vec<Option<String>>,
    sim_time: Vec<Option<f64>>,
    wall_time: Vec<Option<f64>>,
    speed: Vec<Option<f64>>,
    distance: Vec<Option<f64>>,
    ttc: Vec<Option<f64>>,
    pet: Vec<Option<f64>>,
    drac: Vec<Option<f64>>,
    mdrac: Vec<Option<f64>>,
    other_collisions: Vec<Option<f64>>,
    kind: Vec<Option<String>>,
    lane: Vec<Option<String>>,
    ego_collider: Vec<Option<bool>>,
    ego_speed: Vec<Option<f64>>,
    partner_speed: Vec<Option<f64>>,
    blocked_by: Vec<Option<String>>,
    blocked_after: Vec<Option<f64>>,
    /// As [`EXPOSURE_COLUMNS`], [`EXPOSURE_MIN_TTC`], then [`EXPOSURE_COUNTS`].
    exposure: Vec<Vec<Option<f64>>>,
}

impl ReadColumns {
    fn read(t: &mut Columns<'_>) -> Result<ReadColumns, MetricsError> {
        let (run_id, scenario, algo, phase) = (
            t.text_req("run_id")?,
            t.text_req("scenario")?,
            t.text_req("algo")?,
            t.text_req("phase")?,
        );
        let (seed, sumo_seed) = (t.u64_req("seed")?, t.u64_req("sumo_seed")?);
        let (trial, episode) = (t.u32_req("trial")?, t.u64_req("episode")?);
        let (global_step, steps) = (t.u64_req("global_step")?, t.u32_req("steps")?);
        let outcome = outcomes_of(t.text_req("outcome")?, t.path)?;
        let reward = t.reals("reward", true)?;
        let reward = t.need("reward", reward)?;
        Ok(ReadColumns {
            run_id,
            scenario,
            algo,
            phase,
            seed,
            sumo_seed,
            trial,
            episode,
            global_step,
            steps,
            outcome,
            reward,
            backend: t.texts("backend", false)?,
            collision_with: t.texts("collision_with", false)?,
            cosim_version: t.texts("cosim_version", false)?,
            sumo_version: t.texts("sumo_version", false)?,
            sim_time: t.reals("sim_time_s", false)?,
            wall_time: t.reals("wall_time_s", false)?,
            speed: t.reals("mean_speed_mps", false)?,
            distance: t.reals("distance_m", false)?,
            ttc: t.reals("min_ttc_s", false)?,
            pet: t.reals("min_pet_s", false)?,
            drac: t.reals("max_drac_mps2", false)?,
            mdrac: t.reals("max_mdrac_mps2", false)?,
            other_collisions: t.reals("other_collisions", false)?,
            kind: t.texts("collision_kind", false)?,
            lane: t.texts("collision_lane", false)?,
            ego_collider: {
                t.texts("collision_junction", false)?; // derived from the lane
                t.bools("ego_collider", false)?
            },
            ego_speed: t.reals("collision_ego_speed_mps", false)?,
            partner_speed: t.reals("collision_partner_speed_mps", false)?,
            blocked_by: t.texts("blocked_by", false)?,
            blocked_after: t.reals("blocked_after_s", false)?,
            exposure: EXPOSURE_COLUMNS
                .iter()
                .map(|c| c.0)
                .chain([EXPOSURE_MIN_TTC])
                .chain(EXPOSURE_COUNTS.iter().map(|c| c.0))
                .map(|name| t.reals(name, false))
                .collect::<Result<_, _>>()?,
        })
    }

    /// Row `i`'s per-step measures, where any was written.
    fn exposure(&self, i: usize) -> Option<Exposure> {
        let values: Vec<Option<f64>> = self.exposure.iter().map(|c| c[i]).collect();
        if values.iter().all(Option::is_none) {
            return None;
        }
        let n = EXPOSURE_COLUMNS.len();
        let mut e = Exposure { min_ttc_s: values[n], ..Exposure::default() };
        for ((_, field), v) in EXPOSURE_COLUMNS.iter().zip(&values) {
            *field(&mut e) = v.unwrap_or(f64::NAN);
        }
        for ((_, field), v) in EXPOSURE_COUNTS.iter().zip(&values[n + 1..]) {
            *field(&mut e) = v.map_or(0, |n| n as u32);
        }
        Some(e)
    }

    /// Row `i` as a record.
    fn record(&self, i: usize) -> EpisodeRecord {
        let text = |v: &Option<String>| v.clone().unwrap_or_default();
        let real = |v: Option<f64>| v.unwrap_or(f64::NAN);
        EpisodeRecord {
            run_id: self.run_id[i].clone(),
            scenario: self.scenario[i].clone(),
            algo: self.algo[i].clone(),
            backend: text(&self.backend[i]),
            phase: self.phase[i].clone(),
            at: Place {
                seed: self.seed[i],
                sumo_seed: self.sumo_seed[i],
                trial: self.trial[i],
                episode: self.episode[i],
                global_step: self.global_step[i],
            },
            wall_time_s: real(self.wall_time[i]),
            outcome: self.outcome[i],
            summary: EpisodeSummary {
                steps: self.steps[i],
                sim_time_s: real(self.sim_time[i]),
                reward: self.reward[i],
                outcome: Some(self.outcome[i]),
                collision_with: self.collision_with[i].clone(),
                mean_speed_mps: real(self.speed[i]),
                distance_m: real(self.distance[i]),
                ssm: SsmExtremes {
                    min_ttc_s: self.ttc[i],
                    min_pet_s: self.pet[i],
                    max_drac_mps2: self.drac[i],
                    max_mdrac_mps2: self.mdrac[i],
                },
                exposure: self.exposure(i),
                other_collisions: self.other_collisions[i].map_or(0, |n| n as u32),
                cause: self.kind[i].clone().map(|kind| CollisionCause {
                    kind,
                    lane: text(&self.lane[i]),
                    ego_collider: self.ego_collider[i].unwrap_or(false),
                    ego_speed_mps: real(self.ego_speed[i]),
                    partner_speed_mps: real(self.partner_speed[i]),
                }),
                blockage: self.blocked_by[i]
                    .clone()
                    .map(|by| Blockage { by, after_s: real(self.blocked_after[i]) }),
            },
            cosim_version: text(&self.cosim_version[i]),
            sumo_version: text(&self.sumo_version[i]),
        }
    }
}

/// The outcome column's values as outcomes; an unknown name is an error naming its row.
fn outcomes_of(values: Vec<String>, source: &Path) -> Result<Vec<Outcome>, MetricsError> {
    let unknown = |row, value| MetricsError::UnknownOutcome { path: source.to_owned(), row, value };
    values
        .into_iter()
        .enumerate()
        .map(|(row, value)| {
            Outcome::ALL
                .into_iter()
                .find(|o| o.as_str() == value)
                .ok_or_else(|| unknown(row, value))
        })
        .collect()
}

/// The columns of a table being read, as the records' types; notes the missing ones.
struct Columns<'a> {
    df: &'a DataFrame,
    path: &'a Path,
    missing: Vec<&'static str>,
}

const TEXT: &str = "String, LargeString or Categorical";
const WHOLE: &str =
    "an integer type of any width and signedness, or a float type holding whole numbers";
const REAL: &str = "a float or integer type";
const BOOLEAN: &str = "Boolean";

impl Columns<'_> {
    /// The column `name`; `None` (noted as missing) when the table lacks an optional one.
    fn get(&mut self, name: &'static str, required: bool) -> Result<Option<&Column>, MetricsError> {
        match self.df.column(name) {
            Ok(c) => Ok(Some(c)),
            Err(_) if required => {
                Err(MetricsError::MissingColumn { path: self.path.to_owned(), column: name })
            }
            Err(_) => {
                self.missing.push(name);
                Ok(None)
            }
        }
    }

    fn wrong_type(&self, name: &'static str, c: &Column, accepted: &'static str) -> MetricsError {
        MetricsError::ColumnType {
            path: self.path.to_owned(),
            column: name,
            found: c.dtype().to_string(),
            accepted,
        }
    }

    fn cast(
        &self,
        name: &'static str,
        c: &Column,
        to: &DataType,
        accepted: &'static str,
    ) -> Result<Column, MetricsError> {
        c.cast(to).map_err(|_| self.wrong_type(name, c, accepted))
    }

    /// Every row's value; `None` where it is null.
    fn texts(
        &mut self,
        name: &'static str,
        required: bool,
    ) -> Result<Vec<Option<String>>, MetricsError> {
        let height = self.df.height();
        let Some(c) = self.get(name, required)? else { return Ok(vec![None; height]) };
        let c = c.clone();
        let c = match c.dtype() {
            DataType::String => c,
            DataType::Null | DataType::Categorical(..) | DataType::Enum(..) => {
                self.cast(name, &c, &DataType::String, TEXT)?
            }
            _ => return Err(self.wrong_type(name, &c, TEXT)),
        };
        Ok(c.str()
            .map_err(|_| self.wrong_type(name, &c, TEXT))?
            .iter()
            .map(|s| s.map(str::to_owned))
            .collect())
    }

    /// Every row's value; `None` where it is null.
    fn bools(
        &mut self,
        name: &'static str,
        required: bool,
    ) -> Result<Vec<Option<bool>>, MetricsError> {
        let height = self.df.height();
        let Some(c) = self.get(name, required)? else { return Ok(vec![None; height]) };
        let c = c.clone();
        let c = match c.dtype() {
            DataType::Boolean => c,
            DataType::Null => self.cast(name, &c, &DataType::Boolean, BOOLEAN)?,
            _ => return Err(self.wrong_type(name, &c, BOOLEAN)),
        };
        Ok(c.bool().map_err(|_| self.wrong_type(name, &c, BOOLEAN))?.iter().collect())
    }

    fn reals(
        &mut self,
        name: &'static str,
        required: bool,
    ) -> Result<Vec<Option<f64>>, MetricsError> {
        let height = self.df.height();
        let Some(c) = self.get(name, required)? else { return Ok(vec![None; height]) };
        let c = c.clone();
        if !(c.dtype().is_float() || c.dtype().is_integer() || c.dtype() == &DataType::Null) {
            return Err(self.wrong_type(name, &c, REAL));
        }
        let c = self.cast(name, &c, &DataType::Float64, REAL)?;
        Ok(c.f64().map_err(|_| self.wrong_type(name, &c, REAL))?.iter().collect())
    }

    /// Whole numbers ≥ 0 up to `max`; a float column's NaN is a missing value.
    fn wholes(
        &mut self,
        name: &'static str,
        required: bool,
        max: u64,
    ) -> Result<Vec<Option<u64>>, MetricsError> {
        let height = self.df.height();
        let Some(c) = self.get(name, required)? else { return Ok(vec![None; height]) };
        let c = c.clone();
        let accepted = if max == u64::from(u32::MAX) {
            "a whole number from 0 to 4294967295"
        } else {
            "a whole number ≥ 0"
        };
        let path = self.path;
        let bad = |row: usize, value: String| MetricsError::BadValue {
            path: path.to_owned(),
            row,
            column: name,
            value,
            accepted,
        };
        let dtype = c.dtype().clone();
        let values: Vec<Option<u64>> = if dtype.is_unsigned_integer() || dtype == DataType::Null {
            let c = self.cast(name, &c, &DataType::UInt64, WHOLE)?;
            c.u64().map_err(|_| self.wrong_type(name, &c, WHOLE))?.iter().collect()
        } else if dtype.is_signed_integer() {
            let c = self.cast(name, &c, &DataType::Int64, WHOLE)?;
            let ints = c.i64().map_err(|_| self.wrong_type(name, &c, WHOLE))?;
            let whole = |row: usize, v: i64| u64::try_from(v).map_err(|_| bad(row, v.to_string()));
            ints.iter()
                .enumerate()
                .map(|(row, v)| v.map(|v| whole(row, v)).transpose())
                .collect::<Result<_, _>>()?
        } else if dtype.is_float() {
            let c = self.cast(name, &c, &DataType::Float64, WHOLE)?;
            let floats = c.f64().map_err(|_| self.wrong_type(name, &c, WHOLE))?;
            let whole = |row: usize, v: f64| {
                if v.is_nan() {
                    Ok(None)
                } else if v >= 0.0 && v.fract() == 0.0 && v <= max as f64 {
                    Ok(Some(v as u64))
                } else {
                    Err(bad(row, v.to_string()))
                }
            };
            floats
                .iter()
                .enumerate()
                .map(|(row, v)| v.map_or(Ok(None), |v| whole(row, v)))
                .collect::<Result<_, _>>()?
        } else {
            return Err(self.wrong_type(name, &c, WHOLE));
        };
        match values.iter().position(|v| v.is_some_and(|v| v > max)) {
            Some(row) => Err(bad(row, values[row].unwrap_or_default().to_string())),
            None => Ok(values),
        }
    }

    /// The values of a column that needs one in every row.
    fn need<T>(&self, name: &'static str, values: Vec<Option<T>>) -> Result<Vec<T>, MetricsError> {
        values
            .into_iter()
            .enumerate()
            .map(|(row, v)| {
                v.ok_or(MetricsError::NullValue { path: self.path.to_owned(), row, column: name })
            })
            .collect()
    }

    fn text_req(&mut self, name: &'static str) -> Result<Vec<String>, MetricsError> {
        let v = self.texts(name, true)?;
        self.need(name, v)
    }

    fn u64_req(&mut self, name: &'static str) -> Result<Vec<u64>, MetricsError> {
        let v = self.wholes(name, true, u64::MAX)?;
        self.need(name, v)
    }

    fn u32_req(&mut self, name: &'static str) -> Result<Vec<u32>, MetricsError> {
        let v = self.wholes(name, true, u32::MAX.into())?;
        Ok(self.need(name, v)?.into_iter().map(|v| v as u32).collect())
    }
}
