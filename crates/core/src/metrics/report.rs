//! The report of `cosim report` and `cosim run`: every `episodes.parquet` under some folders
//! read, their summary ([`super::summary`]) written as `summary.parquet` and `summary.md`,
//! and the pictures drawn ([`super::plots`]).

use std::path::{Path, PathBuf};

use polars::prelude::*;

use super::stats::Welch;
use super::summary::{KindCount, SCORECARD, SummaryRow, summarize};
use super::{EpisodeRecord, EpisodesTable, MetricsError, read_table};
use crate::atomic_file::write_atomically;

/// Every `episodes.parquet` under `roots` (files or folders, searched recursively), sorted.
pub fn find_tables(roots: &[PathBuf]) -> Vec<PathBuf> {
    fn walk(path: &Path, found: &mut Vec<PathBuf>) {
        if path.is_file() && path.file_name().is_some_and(|n| n == "episodes.parquet") {
            found.push(path.to_owned());
        } else if let Ok(entries) = std::fs::read_dir(path) {
            for e in entries.flatten() {
                walk(&e.path(), found);
            }
        }
    }
    let mut found = Vec::new();
    for root in roots {
        walk(root, &mut found);
    }
    found.sort();
    found.dedup();
    found
}

/// Every table of `tables`, read whole (each error names its file).
pub fn read_tables(tables: &[PathBuf]) -> Result<Vec<(PathBuf, EpisodesTable)>, MetricsError> {
    tables.iter().map(|p| Ok((p.clone(), read_table(p)?))).collect()
}

/// The summary as a table with the columns of docs/design.md, "The report's columns", then
/// `no_start_count`, the within- and between-run spreads, and the scorecard's columns.
pub fn summary_frame(rows: &[SummaryRow]) -> PolarsResult<DataFrame> {
    let mut frame = rates_frame(rows)?;
    for (i, line) in SCORECARD.iter().enumerate() {
        let stat = |g: fn((f64, f64)) -> f64| {
            rows.iter().map(|r| r.scorecard[i].map(g)).collect::<Vec<Option<f64>>>()
        };
        let vs = |g: fn(&Welch) -> f64| {
            rows.iter().map(|r| r.scorecard_vs_dqn[i].as_ref().map(g)).collect::<Vec<Option<f64>>>()
        };
        let stem = line.column;
        let columns = [
            Column::new(format!("{stem}_mean").into(), stat(|s| s.0)),
            Column::new(format!("{stem}_std").into(), stat(|s| s.1)),
            Column::new(format!("{stem}_vs_dqn_diff").into(), vs(|w| w.difference)),
            Column::new(format!("{stem}_vs_dqn_p").into(), vs(|w| w.p)),
        ];
        for column in columns {
            frame.with_column(column)?;
        }
    }
    Ok(frame)
}

fn rates_frame(rows: &[SummaryRow]) -> PolarsResult<DataFrame> {
    let f = |g: fn(&SummaryRow) -> f64| rows.iter().map(g).collect::<Vec<_>>();
    let n = |g: fn(&SummaryRow) -> usize| rows.iter().map(|r| g(r) as u64).collect::<Vec<_>>();
    let vs = |g: fn(&Welch) -> f64| {
        rows.iter().map(|r| r.collision_vs_dqn.as_ref().map(g)).collect::<Vec<Option<f64>>>()
    };
    df!(
        "scenario" => rows.iter().map(|r| r.scenario.clone()).collect::<Vec<_>>(),
        "algo" => rows.iter().map(|r| r.algo.clone()).collect::<Vec<_>>(),
        "n_runs" => n(|r| r.n_runs),
        "n_trials" => n(|r| r.n_trials),
        "n_episodes" => n(|r| r.n_episodes),
        "collision_mean" => f(|r| r.collision.0),
        "collision_std" => f(|r| r.collision.1),
        "success_mean" => f(|r| r.success.0),
        "success_std" => f(|r| r.success.1),
        "freezing_mean" => f(|r| r.freezing.0),
        "freezing_std" => f(|r| r.freezing.1),
        "blocked_count" => n(|r| r.blocked_count),
        "sim_error_count" => n(|r| r.sim_error_count),
        "reward_mean" => f(|r| r.reward.0),
        "reward_std" => f(|r| r.reward.1),
        "min_ttc_median_s" => f(|r| r.min_ttc_median_s),
        "min_pet_median_s" => f(|r| r.min_pet_median_s),
        "collision_vs_dqn_diff" => vs(|w| w.difference),
        "collision_vs_dqn_ci_low" => vs(|w| w.ci_low),
        "collision_vs_dqn_ci_high" => vs(|w| w.ci_high),
        "collision_vs_dqn_p" => vs(|w| w.p),
        "no_start_count" => n(|r| r.no_start_count),
        "collision_within_run_std" => f(|r| r.spread.within_run[0]),
        "success_within_run_std" => f(|r| r.spread.within_run[1]),
        "freezing_within_run_std" => f(|r| r.spread.within_run[2]),
        "collision_between_run_std" => f(|r| r.spread.between_run[0]),
        "success_between_run_std" => f(|r| r.spread.between_run[1]),
        "freezing_between_run_std" => f(|r| r.spread.between_run[2]),
    )
}

/// The collisions of each row by kind, one line per (scenario, algorithm, kind): its count,
/// its share of the row's collisions (%), and how many of them hit a standing ego.
pub fn collision_kinds_frame(rows: &[SummaryRow]) -> PolarsResult<DataFrame> {
    let lines: Vec<(&SummaryRow, &KindCount)> =
        rows.iter().flat_map(|r| r.collision_kinds.iter().map(move |k| (r, k))).collect();
    let total = |r: &SummaryRow| r.collision_kinds.iter().map(|k| k.collisions).sum::<usize>();
    df!(
        "scenario" => lines.iter().map(|(r, _)| r.scenario.clone()).collect::<Vec<_>>(),
        "algo" => lines.iter().map(|(r, _)| r.algo.clone()).collect::<Vec<_>>(),
        "kind" => lines.iter().map(|(_, k)| k.label.clone()).collect::<Vec<_>>(),
        "collisions" => lines.iter().map(|(_, k)| k.collisions as u64).collect::<Vec<_>>(),
        "share_pct" => lines.iter().map(|(r, k)| 100.0 * k.collisions as f64 / total(r) as f64).collect::<Vec<_>>(),
        "ego_stopped" => lines.iter().map(|(_, k)| k.ego_stopped as u64).collect::<Vec<_>>(),
    )
}

/// Per scenario, one line per kind of collision and one column per algorithm: "count
/// (share of its collisions %)", and how many hit a standing ego.
fn collision_kinds_markdown(scenario: &str, here: &[&SummaryRow]) -> String {
    let labels: std::collections::BTreeSet<&str> =
        here.iter().flat_map(|r| r.collision_kinds.iter().map(|k| k.label.as_str())).collect();
    if labels.is_empty() {
        return String::new();
    }
    let mut out = format!(
        "\n### {scenario}: collisions by kind\n\nSUMO's record of each test collision of the ego: the kind, and who SUMO held more responsible (the collider: the follower of a rear-end, the one without right of way on a junction). Count (share of the algorithm's collisions); *stood*: the ego was standing when hit.\n\n| kind | {} |\n|---|{}\n",
        here.iter().map(|r| r.algo.as_str()).collect::<Vec<_>>().join(" | "),
        "---|".repeat(here.len())
    );
    for label in labels {
        let cells = here.iter().map(|r| {
            let total: usize = r.collision_kinds.iter().map(|k| k.collisions).sum();
            match r.collision_kinds.iter().find(|k| k.label == label) {
                Some(k) => format!(
                    "{} ({:.0}%){}",
                    k.collisions,
                    100.0 * k.collisions as f64 / total as f64,
                    if k.ego_stopped > 0 {
                        format!(", {} stood", k.ego_stopped)
                    } else {
                        String::new()
                    }
                ),
                None => "–".into(),
            }
        });
        out += &format!("| {label} | {} |\n", cells.collect::<Vec<_>>().join(" | "));
    }
    out
}

/// The summary as Markdown in the study's table shape: per scenario, one line per metric,
/// one column per algorithm, "mean (std)" in percent; then the comparisons with DQN.
pub fn summary_markdown(rows: &[SummaryRow]) -> String {
    let mut out = String::from(
        "# Test results\n\nRates in % of the test episodes that started and whose simulation was not lost (not no_start, not sim_error), as mean (std) over all trials of all runs. The spread lines split that std: *within run* is the std over the trials of one run, averaged over runs (the study's ±: one model, 100 trials); *between runs* is the std of the runs' mean rates (training seeds; – with one run).\n",
    );
    let scenarios: std::collections::BTreeSet<&str> =
        rows.iter().map(|r| r.scenario.as_str()).collect();
    let cell = |(m, s): (f64, f64)| format!("{m:.2} ({s:.2})");
    for scenario in scenarios {
        let mut here: Vec<&SummaryRow> = rows.iter().filter(|r| r.scenario == scenario).collect();
        here.sort_by_key(|r| (r.algo != "dqn", r.algo.clone()));
        out += &format!(
            "\n## {scenario}\n\n| metric | {} |\n|---|{}\n",
            here.iter().map(|r| r.algo.as_str()).collect::<Vec<_>>().join(" | "),
            "---|".repeat(here.len())
        );
        let line = |name: &str, f: &dyn Fn(&SummaryRow) -> String| {
            format!("| {name} | {} |\n", here.iter().map(|r| f(r)).collect::<Vec<_>>().join(" | "))
        };
        out += &line("collision", &|r| cell(r.collision));
        out += &line("success", &|r| cell(r.success));
        out += &line("freezing", &|r| cell(r.freezing));
        let spreads = |v: [f64; 3]| {
            let one = |x: f64| if x.is_finite() { format!("{x:.2}") } else { "–".into() };
            format!("{} / {} / {}", one(v[0]), one(v[1]), one(v[2]))
        };
        out += &line("std within run: collision / success / freezing", &|r| {
            spreads(r.spread.within_run)
        });
        out += &line("std between runs: collision / success / freezing", &|r| {
            spreads(r.spread.between_run)
        });
        out += &line("reward", &|r| format!("{:.3} ({:.3})", r.reward.0, r.reward.1));
        out += &line("blocked / no_start / sim_error", &|r| {
            format!("{} / {} / {}", r.blocked_count, r.no_start_count, r.sim_error_count)
        });
        out += &line("runs / trials / episodes", &|r| {
            format!("{} / {} / {}", r.n_runs, r.n_trials, r.n_episodes)
        });
        let seconds = |v: f64| if v.is_finite() { format!("{v:.2}") } else { "–".into() };
        out += &line("median min TTC / PET (s)", &|r| {
            format!("{} / {}", seconds(r.min_ttc_median_s), seconds(r.min_pet_median_s))
        });
        out += &line("collision vs DQN (95% CI, p)", &|r| match &r.collision_vs_dqn {
            Some(w) => format!(
                "{:+.2} [{:+.2}, {:+.2}], p = {:.3}",
                w.difference, w.ci_low, w.ci_high, w.p
            ),
            None => "–".into(),
        });
        out += &scorecard_markdown(scenario, &here);
        out += &collision_kinds_markdown(scenario, &here);
    }
    out
}

/// Per scenario, the safety scorecard: one line per [`SCORECARD`] line some algorithm holds,
/// "mean (std)" over trials, and each algorithm against DQN.
fn scorecard_markdown(scenario: &str, here: &[&SummaryRow]) -> String {
    let mut out = format!(
        "\n### {scenario}: safety scorecard\n\nNear misses in % of the episodes counting in rates that did *not* collide but came this close, from the extremes of SUMO's SSM device on the ego over the episode; with `safety.per_step`, the per-step exposure (TET, TIT) and comfort figures as means per episode that did not collide. Each as mean (std) over trials, then the difference from DQN over runs (Welch's p).\n\n| measure | {} |\n|---|{}\n",
        here.iter().map(|r| r.algo.as_str()).collect::<Vec<_>>().join(" | "),
        "---|".repeat(here.len())
    );
    for (i, line) in SCORECARD.iter().enumerate() {
        if here.iter().all(|r| r.scorecard[i].is_none()) {
            continue;
        }
        let cells = here.iter().map(|r| match (r.scorecard[i], &r.scorecard_vs_dqn[i]) {
            (Some((m, s)), Some(w)) => {
                format!("{m:.2} ({s:.2}); {:+.2}, p = {:.3}", w.difference, w.p)
            }
            (Some((m, s)), None) => format!("{m:.2} ({s:.2})"),
            (None, _) => "–".into(),
        });
        out += &format!("| {} | {} |\n", line.label, cells.collect::<Vec<_>>().join(" | "));
    }
    out
}

/// Writes `summary.parquet`, `collision_kinds.parquet` and `summary.md` into `out`.
pub fn write_summary(out: &Path, rows: &[SummaryRow]) -> Result<(), MetricsError> {
    let mut bytes = Vec::new();
    ParquetWriter::new(&mut bytes).finish(&mut summary_frame(rows)?)?;
    write_atomically(&out.join("summary.parquet"), |w| w.write_all(&bytes))?;
    let mut bytes = Vec::new();
    ParquetWriter::new(&mut bytes).finish(&mut collision_kinds_frame(rows)?)?;
    write_atomically(&out.join("collision_kinds.parquet"), |w| w.write_all(&bytes))?;
    let md = summary_markdown(rows);
    write_atomically(&out.join("summary.md"), |w| w.write_all(md.as_bytes()))?;
    Ok(())
}

#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(
        "no episodes.parquet under {inputs}: pass run folders of cosim train/eval or their sweeps"
    )]
    NoTables { inputs: String },
    #[error("{tables} episodes tables read, but none holds test episodes (phase test)")]
    NoTestEpisodes { tables: usize },
    #[error(transparent)]
    Metrics(#[from] MetricsError),
    #[error(transparent)]
    Plot(#[from] super::plots::PlotError),
}

/// What [`report`] made.
#[derive(Debug)]
pub struct Report {
    pub rows: Vec<SummaryRow>,
    /// The tables read, with the columns each lacked (read as empty).
    pub tables: Vec<(PathBuf, Vec<&'static str>)>,
    pub test_episodes: usize,
    pub pictures: Vec<PathBuf>,
    /// Where summary.md, summary.parquet and plots/ went.
    pub out: PathBuf,
}

/// The study's tables and pictures from every `episodes.parquet` under `inputs`, written to
/// `out` (default: `<first input>/report`).
pub fn report(inputs: &[PathBuf], out: Option<&Path>) -> Result<Report, ReportError> {
    let found = find_tables(inputs);
    if found.is_empty() {
        let inputs = inputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ");
        return Err(ReportError::NoTables { inputs });
    }
    let read = read_tables(&found)?;
    let tables = read.iter().map(|(path, t)| (path.clone(), t.missing.clone())).collect();
    // The training curves need the training episodes too: every table, whole.
    let all: Vec<EpisodeRecord> = read.into_iter().flat_map(|(_, t)| t.records).collect();
    let test_episodes = all.iter().filter(|r| r.phase == super::TEST).count();
    if test_episodes == 0 {
        return Err(ReportError::NoTestEpisodes { tables: found.len() });
    }
    let rows = summarize(&all);
    let out = out.map(Path::to_owned).unwrap_or_else(|| {
        let first = &inputs[0];
        if first.is_dir() { first.join("report") } else { first.with_file_name("report") }
    });
    write_summary(&out, &rows)?;
    let pictures = super::plots::draw_all(&out.join("plots"), &all, &rows)?;
    Ok(Report { rows, tables, test_episodes, pictures, out })
}
