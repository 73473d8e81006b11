//! The report's numbers (docs/design.md, "The report's columns") from episode records alone:
//! the study's table per (scenario, algorithm) — collision, success and freezing rates as
//! mean (std) % over trials, blocked and sim_error counts, total reward, surrogate-safety
//! medians — and each algorithm against DQN over runs (difference of mean run collision rates,
//! its 95% CI and Welch's p-value); the safety scorecard ([`SCORECARD`]) with the same
//! statistics; and each row's collisions by kind.

use std::collections::BTreeMap;

use super::stats::{Welch, mean, median, std, welch};
use super::{EpisodeRecord, Rates};
use crate::env::cause::CollisionCause;
use crate::env::outcome::Outcome;
use crate::env::safety::{CONFLICT_TTC_S, Exposure, SERIOUS_TTC_S, SsmExtremes};

/// One line of the safety scorecard: a figure of each trial's test episodes, `None` where
/// its episodes do not hold it (the per-step measures without `safety.per_step`).
#[derive(Debug, Clone, Copy)]
pub struct ScoreLine {
    /// The summary table's column stem (`<stem>_mean`, `<stem>_std`, `<stem>_vs_dqn_*`).
    pub column: &'static str,
    /// The report's line.
    pub label: &'static str,
    pub of_trial: fn(&[&EpisodeRecord]) -> Option<f64>,
}

/// A post-encroachment time below which two vehicles passed the same point too close, seconds.
pub const NEAR_MISS_PET_S: f64 = 1.0;
/// SUMO SSM's default (M)DRAC threshold of a conflict, m/s² (MDRAC's; DRAC's is 3.0).
pub const NEAR_MISS_DRAC_MPS2: f64 = 3.4;

/// The scorecard: near misses (percent of the episodes counting in rates that did not
/// collide but came this close, from the SSM extremes), then the per-step measures' means
/// per counted episode that did not collide.
pub const SCORECARD: [ScoreLine; 11] = [
    line("near_miss_ttc_1_5", "near miss: min TTC < 1.5 s (%)", |e| {
        Some(near_miss_pct(e, |s| s.min_ttc_s.is_some_and(|t| t < SERIOUS_TTC_S)))
    }),
    line("near_miss_ttc_3", "near miss: min TTC < 3 s (%)", |e| {
        Some(near_miss_pct(e, |s| s.min_ttc_s.is_some_and(|t| t < CONFLICT_TTC_S)))
    }),
    line("near_miss_pet_1", "near miss: min PET < 1 s (%)", |e| {
        Some(near_miss_pct(e, |s| s.min_pet_s.is_some_and(|t| t < NEAR_MISS_PET_S)))
    }),
    line("near_miss_drac_3_4", "near miss: max DRAC > 3.4 m/s² (%)", |e| {
        Some(near_miss_pct(e, |s| s.max_drac_mps2.is_some_and(|d| d > NEAR_MISS_DRAC_MPS2)))
    }),
    line("tet", "TET, TTC below safety.conflict_ttc_s (s)", |e| exposure_mean(e, |x| x.tet_s)),
    line("tit", "TIT, TTC below safety.conflict_ttc_s (s²)", |e| exposure_mean(e, |x| x.tit_s2)),
    line("tet_serious", "TET, TTC below safety.serious_ttc_s (s)", |e| {
        exposure_mean(e, |x| x.tet_serious_s)
    }),
    line("serious_conflicts", "vehicles within safety.serious_ttc_s per episode", |e| {
        exposure_mean(e, |x| f64::from(x.serious_conflicts))
    }),
    line("rms_jerk", "RMS jerk (m/s³)", |e| exposure_mean(e, |x| x.rms_jerk_mps3)),
    line("max_decel", "max deceleration (m/s²)", |e| exposure_mean(e, |x| x.max_decel_mps2)),
    line("hard_brakings", "hard brakings per episode", |e| {
        exposure_mean(e, |x| f64::from(x.hard_brakings))
    }),
];

const fn line(
    column: &'static str,
    label: &'static str,
    of_trial: fn(&[&EpisodeRecord]) -> Option<f64>,
) -> ScoreLine {
    ScoreLine { column, label, of_trial }
}

/// The percent of `episodes` counting in rates that did not collide and `came_close`.
fn near_miss_pct(episodes: &[&EpisodeRecord], came_close: fn(&SsmExtremes) -> bool) -> f64 {
    let counted: Vec<&&EpisodeRecord> =
        episodes.iter().filter(|r| r.outcome.counts_in_rates()).collect();
    let close = counted
        .iter()
        .filter(|r| r.outcome != Outcome::Collision && came_close(&r.summary.ssm))
        .count();
    100.0 * close as f64 / counted.len().max(1) as f64
}

/// The mean of `of` over the episodes counting in rates that did not collide (a crash is
/// the collision rate's, not a braking or an exposure) and hold the per-step measures.
fn exposure_mean(episodes: &[&EpisodeRecord], of: fn(&Exposure) -> f64) -> Option<f64> {
    let values: Vec<f64> = episodes
        .iter()
        .filter(|r| r.outcome.counts_in_rates() && r.outcome != Outcome::Collision)
        .filter_map(|r| r.summary.exposure.as_ref().map(of))
        .filter(|v| v.is_finite())
        .collect();
    (!values.is_empty()).then(|| mean(&values))
}

/// One row of `summary.parquet`.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    pub scenario: String,
    pub algo: String,
    pub n_runs: usize,
    pub n_trials: usize,
    pub n_episodes: usize,
    pub collision: (f64, f64),
    pub success: (f64, f64),
    pub freezing: (f64, f64),
    pub blocked_count: usize,
    pub no_start_count: usize,
    pub sim_error_count: usize,
    pub reward: (f64, f64),
    pub min_ttc_median_s: f64,
    pub min_pet_median_s: f64,
    /// This algorithm's collision rate against DQN's, over runs.
    pub collision_vs_dqn: Option<Welch>,
    /// The scorecard, as [`SCORECARD`]: mean (std) over the trials that hold the line, and
    /// against DQN over runs; `None` where no trial holds it.
    pub scorecard: Vec<Option<(f64, f64)>>,
    pub scorecard_vs_dqn: Vec<Option<Welch>>,
    /// How the collision, success and freezing rates vary within and between runs.
    pub spread: Spread,
    /// The test collisions by kind ([`CollisionCause::label`]), the most frequent first.
    pub collision_kinds: Vec<KindCount>,
}

/// How many of a row's collisions were of one kind, and in how many of them the ego stood.
#[derive(Debug, Clone, PartialEq)]
pub struct KindCount {
    /// [`CollisionCause::label`], or [`UNRECORDED`].
    pub label: String,
    pub collisions: usize,
    pub ego_stopped: usize,
}

/// The kind of a collision without SUMO's record (a table written before the record was kept).
pub const UNRECORDED: &str = "unrecorded";

/// The collisions among `episodes` by kind, the most frequent first (ties by label).
pub fn collision_kinds(episodes: &[&EpisodeRecord]) -> Vec<KindCount> {
    let mut kinds: BTreeMap<String, KindCount> = BTreeMap::new();
    for r in episodes.iter().filter(|r| r.outcome == Outcome::Collision) {
        let cause = r.summary.cause.as_ref();
        let label = cause.map_or_else(|| UNRECORDED.to_owned(), CollisionCause::label);
        let kind = kinds.entry(label.clone()).or_insert(KindCount {
            label,
            collisions: 0,
            ego_stopped: 0,
        });
        kind.collisions += 1;
        kind.ego_stopped += usize::from(cause.is_some_and(CollisionCause::ego_stopped));
    }
    let mut kinds: Vec<KindCount> = kinds.into_values().collect();
    kinds.sort_by(|a, b| b.collisions.cmp(&a.collisions).then_with(|| a.label.cmp(&b.label)));
    kinds
}

/// The two spreads of a rate, in percentage points, for [collision, success, freezing]: the
/// std over the trials of one run (the study's ±, one model tested in 100 trials), averaged
/// over runs; and the std of the runs' mean rates (how much training seeds differ; NaN with
/// one run). The rows' pooled `(mean, std)` mixes both.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    pub within_run: [f64; 3],
    pub between_run: [f64; 3],
}

impl Spread {
    fn of(trials: &[Trial]) -> Spread {
        let mut runs: BTreeMap<&str, Vec<&Rates>> = BTreeMap::new();
        for t in trials {
            runs.entry(t.run.as_str()).or_default().push(&t.rates);
        }
        let rate = |i: usize, r: &Rates| [r.collision, r.success, r.freezing][i];
        let per_run = |i: usize, f: fn(&[f64]) -> f64| -> Vec<f64> {
            runs.values().map(|rs| f(&rs.iter().map(|r| rate(i, r)).collect::<Vec<_>>())).collect()
        };
        let between = |i: usize| {
            let means = per_run(i, mean);
            if means.len() < 2 { f64::NAN } else { std(&means) }
        };
        Spread {
            within_run: [0, 1, 2].map(|i| mean(&per_run(i, std))),
            between_run: [0, 1, 2].map(between),
        }
    }
}

/// A trial's rates (percent of its episodes that count in rates: not no_start, not
/// sim_error) and mean reward.
struct Trial {
    run: String,
    rates: Rates,
    /// As [`SCORECARD`].
    scorecard: Vec<Option<f64>>,
}

fn trials(records: &[&EpisodeRecord]) -> Vec<Trial> {
    let mut groups: BTreeMap<(&str, u32), Vec<&EpisodeRecord>> = BTreeMap::new();
    for r in records {
        groups.entry((r.run_id.as_str(), r.at.trial)).or_default().push(r);
    }
    groups
        .into_iter()
        .map(|((run, _), episodes)| Trial {
            run: run.to_owned(),
            scorecard: SCORECARD.iter().map(|line| (line.of_trial)(&episodes)).collect(),
            rates: Rates::of(episodes),
        })
        .filter(|t| t.rates.counted() > 0)
        .collect()
}

/// Each run's mean over its trials of `of` (a rate), over the trials that hold it.
fn run_means(trials: &[Trial], of: &dyn Fn(&Trial) -> Option<f64>) -> Vec<f64> {
    let mut runs: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    for t in trials {
        if let Some(value) = of(t) {
            runs.entry(t.run.as_str()).or_default().push(value);
        }
    }
    runs.values().map(|v| mean(v)).collect()
}

/// The summary of test episodes, one row per (scenario, algorithm), sorted.
pub fn summarize(records: &[EpisodeRecord]) -> Vec<SummaryRow> {
    let mut groups: BTreeMap<(&str, &str), Vec<&EpisodeRecord>> = BTreeMap::new();
    for r in records.iter().filter(|r| r.phase == super::TEST) {
        groups.entry((r.scenario.as_str(), r.algo.as_str())).or_default().push(r);
    }
    let by_group: BTreeMap<(&str, &str), Vec<Trial>> =
        groups.iter().map(|(k, v)| (*k, trials(v))).collect();
    groups
        .iter()
        .map(|(&(scenario, algo), episodes)| {
            let t = &by_group[&(scenario, algo)];
            let stat = |f: fn(&Rates) -> f64| {
                let v: Vec<f64> = t.iter().map(|t| f(&t.rates)).collect();
                (mean(&v), std(&v))
            };
            let runs: std::collections::BTreeSet<&str> =
                episodes.iter().map(|r| r.run_id.as_str()).collect();
            let dqn = by_group.get(&(scenario, "dqn")).filter(|_| algo != "dqn");
            let vs_dqn = |of: &dyn Fn(&Trial) -> Option<f64>| {
                dqn.and_then(|dqn| welch(&run_means(t, of), &run_means(dqn, of)))
            };
            let over_trials = |i: usize| {
                let v: Vec<f64> = t.iter().filter_map(|t| t.scorecard[i]).collect();
                (!v.is_empty()).then(|| (mean(&v), std(&v)))
            };
            SummaryRow {
                scenario: scenario.to_owned(),
                algo: algo.to_owned(),
                n_runs: runs.len(),
                n_trials: t.len(),
                n_episodes: episodes.len(),
                collision: stat(|r| r.collision),
                success: stat(|r| r.success),
                freezing: stat(|r| r.freezing),
                blocked_count: episodes.iter().filter(|r| r.outcome == Outcome::Blocked).count(),
                no_start_count: episodes.iter().filter(|r| r.outcome == Outcome::NoStart).count(),
                sim_error_count: episodes.iter().filter(|r| r.outcome == Outcome::SimError).count(),
                reward: stat(|r| r.mean_reward),
                min_ttc_median_s: median(episodes.iter().filter_map(|r| r.summary.ssm.min_ttc_s)),
                min_pet_median_s: median(episodes.iter().filter_map(|r| r.summary.ssm.min_pet_s)),
                collision_vs_dqn: vs_dqn(&|t| Some(t.rates.collision)),
                scorecard: (0..SCORECARD.len()).map(over_trials).collect(),
                scorecard_vs_dqn: (0..SCORECARD.len())
                    .map(|i| vs_dqn(&|t| t.scorecard[i]))
                    .collect(),
                spread: Spread::of(t),
                collision_kinds: collision_kinds(episodes),
            }
        })
        .collect()
}
