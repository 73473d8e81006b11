//! Episodes tables written by other tools (and by cosim before a column was added): `cosim
//! report` reads what can be cast, with the same rates, and says which columns were missing;
//! a damaged table is refused with its file, row and column named.

use std::path::{Path, PathBuf};
use std::process::Command as Process;

use cosim::env::EpisodeSummary;
use cosim::env::outcome::Outcome;
use cosim::metrics::{
    EpisodeRecord, MetricsError, Place, Rates, RunLabels, episodes_frame, read_table,
    write_episodes,
};
use polars::prelude::*;

use crate::support::{assert_mentions, root};

/// Run `run` of DQN on the intersection: trial 0 with two collisions of four, trial 1 with one
/// (rates 50 and 25 %: collision 37.50 (17.68), success 62.50 (17.68) over trials), plus a
/// no_start episode that the rates leave out.
fn records(run: &str) -> Vec<EpisodeRecord> {
    let labels = RunLabels {
        run_id: run.into(),
        scenario: "intersection".into(),
        algo: "dqn".into(),
        backend: "libsumo".into(),
        phase: "test".into(),
        sumo_version: "1.28.0".into(),
    };
    let mut records: Vec<EpisodeRecord> = (0..8u64)
        .map(|episode| {
            let (trial, i) = ((episode / 4) as u32, episode % 4);
            let collision = i < 2 - u64::from(trial);
            let (outcome, reward) =
                if collision { (Outcome::Collision, -5.0) } else { (Outcome::Success, 1.0) };
            let summary = crate::support::summary(outcome, reward, 1.0 + episode as f64);
            let at = Place {
                seed: 100 + episode,
                sumo_seed: 7 + episode,
                trial,
                episode,
                global_step: 10 * episode,
            };
            EpisodeRecord::new(&labels, at, 0.01, &summary).unwrap()
        })
        .collect();
    let unstarted = EpisodeSummary { outcome: Some(Outcome::NoStart), ..EpisodeSummary::default() };
    records.push(
        EpisodeRecord::new(
            &labels,
            Place { seed: 200, sumo_seed: 9, trial: 1, episode: 8, global_step: 70 },
            0.0,
            &unstarted,
        )
        .unwrap(),
    );
    records
}

fn write_frame(path: &Path, df: &mut DataFrame) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    ParquetWriter::new(std::fs::File::create(path).unwrap()).finish(df).unwrap();
}

/// `cosim report` on `inputs`: (success, stdout, stderr).
fn report(inputs: &[PathBuf]) -> (bool, String, String) {
    let out = Process::new(assert_cmd::cargo::cargo_bin("cosim"))
        .arg("report")
        .args(inputs)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

const RATES: [&str; 3] = [
    "| collision | 37.50 (17.68) |",
    "| success | 62.50 (17.68) |",
    "| blocked / no_start / sim_error | 0 / 1 / 0 |",
];

/// The frame of `records` as another tool might write it: integers as i64 (and the trial as
/// i32), labels as Categorical, no distance_m and no SSM columns.
fn foreign_frame(records: &[EpisodeRecord]) -> DataFrame {
    let mut df = episodes_frame(records).unwrap();
    let categorical = DataType::from_categories(Categories::global());
    for (name, dtype) in [
        ("seed", DataType::Int64),
        ("sumo_seed", DataType::Int64),
        ("episode", DataType::Int64),
        ("global_step", DataType::Int64),
        ("steps", DataType::Int64),
        ("trial", DataType::Int32),
        ("reward", DataType::Float32),
        ("scenario", categorical.clone()),
        ("algo", categorical.clone()),
        ("phase", categorical.clone()),
        ("outcome", categorical.clone()),
    ] {
        let cast = df.column(name).unwrap().cast(&dtype).unwrap();
        df.with_column(cast).unwrap();
    }
    df.drop_many(["distance_m", "min_ttc_s", "min_pet_s", "max_drac_mps2"])
}

#[test]
fn report_reads_tables_of_other_tools_with_the_same_rates() {
    let dir = tempfile::tempdir().unwrap();
    // The reference: cosim's own table of the same episodes.
    let own = dir.path().join("own/episodes.parquet");
    write_episodes(&own, &records("A")).unwrap();
    let (ok, stdout, stderr) = report(std::slice::from_ref(&own));
    assert!(ok, "{stdout}{stderr}");
    assert_mentions(&stdout, &RATES);
    assert!(!stdout.contains("no column"), "cosim's own table lacks nothing: {stdout}");

    // Written by polars with other types and without the columns added later.
    let polars_table = dir.path().join("polars/episodes.parquet");
    write_frame(&polars_table, &mut foreign_frame(&records("A")));
    let (ok, stdout, stderr) = report(std::slice::from_ref(&polars_table));
    assert!(ok, "{stdout}{stderr}");
    assert_mentions(&stdout, &RATES);
    let line = format!(
        "{}: no column distance_m, min_ttc_s, min_pet_s, max_drac_mps2 (read as empty)",
        polars_table.display()
    );
    assert!(stdout.lines().any(|l| l == line), "expected the line {line:?} in:\n{stdout}");
    assert_mentions(&stdout, &["median min TTC / PET (s) | – / – |"]);
    let table = read_table(&polars_table).unwrap();
    let r = &table.records[0];
    assert_eq!((r.at.seed, r.at.sumo_seed, r.at.trial, r.outcome), (100, 7, 0, Outcome::Collision));
    assert!(
        r.summary.distance_m.is_nan() && r.summary.ssm.min_ttc_s.is_none(),
        "missing is empty, not 0: {r:?}"
    );
    assert_eq!(r.summary.mean_speed_mps, 5.0);

    // Written by pyarrow as pandas would: int64 and double, large strings, a dictionary column,
    // no cosim_version.
    let arrow_table = dir.path().join("arrow/episodes.parquet");
    std::fs::create_dir_all(arrow_table.parent().unwrap()).unwrap();
    let script = "import sys, pyarrow as pa, pyarrow.parquet as pq
t = pq.read_table(sys.argv[1]).drop(['cosim_version'])
for i, f in enumerate(t.schema):
    c = t.column(i)
    if pa.types.is_integer(f.type): c = c.cast(pa.int64())
    elif f.name == 'algo': c = c.cast(pa.string()).dictionary_encode()
    elif pa.types.is_string(f.type) or pa.types.is_string_view(f.type): c = c.cast(pa.large_string())
    t = t.set_column(i, f.name, c)
pq.write_table(t, sys.argv[2])";
    let py = Process::new(root().join(".venv/bin/python"))
        .args(["-c", script])
        .arg(&own)
        .arg(&arrow_table)
        .output()
        .unwrap();
    assert!(py.status.success(), "{}", String::from_utf8_lossy(&py.stderr));
    let (ok, stdout, stderr) = report(std::slice::from_ref(&arrow_table));
    assert!(ok, "{stdout}{stderr}");
    assert_mentions(&stdout, &RATES);
    assert_mentions(
        &stdout,
        &[&format!("{}: no column cosim_version (read as empty)", arrow_table.display())],
    );
    let arrow_records = read_table(&arrow_table).unwrap().records;
    let own_records = read_table(&own).unwrap().records;
    assert_eq!(arrow_records.len(), own_records.len());
    for (a, b) in arrow_records.iter().zip(&own_records) {
        assert_eq!(EpisodeRecord { cosim_version: b.cosim_version.clone(), ..a.clone() }, *b);
        assert_eq!(a.cosim_version, "", "a missing label is empty");
    }
}

/// A table of `records` with `column` replaced by `values`.
fn damaged(dir: &Path, name: &str, column: Column) -> PathBuf {
    let path = dir.join(name).join("episodes.parquet");
    let mut df = episodes_frame(&records("A")).unwrap();
    df.with_column(column).unwrap();
    write_frame(&path, &mut df);
    path
}

#[test]
fn report_refuses_damaged_tables_naming_file_row_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let texts = |name: &str, at: usize, value: Option<&str>| {
        let mut v: Vec<Option<String>> =
            records("A").iter().map(|r| Some(r.outcome.as_str().to_owned())).collect();
        v[at] = value.map(str::to_owned);
        Column::new(name.into(), v)
    };
    let rewards: Vec<Option<f64>> = (0..9).map(|i| if i == 3 { None } else { Some(1.0) }).collect();
    let seeds: Vec<i64> = (0..9).map(|i| if i == 5 { -1 } else { i }).collect();
    let cases = [
        (
            damaged(dir.path(), "crashed", texts("outcome", 2, Some("crashed"))),
            vec![
                "row 2, column outcome: unknown outcome \"crashed\"",
                "accepted: collision, success, frozen, blocked, no_start, sim_error",
            ],
        ),
        (
            damaged(dir.path(), "null-outcome", texts("outcome", 1, None)),
            vec!["row 1, column outcome has no value (null)"],
        ),
        (
            damaged(dir.path(), "null-reward", Column::new("reward".into(), rewards)),
            vec!["row 3, column reward has no value (null)"],
        ),
        (
            damaged(dir.path(), "negative-seed", Column::new("seed".into(), seeds)),
            vec!["row 5, column seed: -1 is not a whole number ≥ 0"],
        ),
        (
            damaged(dir.path(), "text-reward", texts("reward", 0, Some("high"))),
            vec!["column reward is of type str; accepted: a float or integer type"],
        ),
    ];
    for (path, expected) in &cases {
        let (ok, stdout, stderr) = report(std::slice::from_ref(path));
        assert!(!ok, "{} was read: {stdout}", path.display());
        assert_mentions(&stderr, &[&format!("cannot read {}", path.display())]);
        assert_mentions(&stderr, expected);
    }
    // Among good tables, one damaged table still stops the report.
    let good = dir.path().join("good/episodes.parquet");
    write_episodes(&good, &records("B")).unwrap();
    let (ok, _, stderr) = report(&[good, cases[0].0.clone()]);
    assert!(!ok);
    assert_mentions(&stderr, &["row 2, column outcome"]);

    // The typed errors.
    assert!(
        matches!(read_table(&cases[0].0), Err(MetricsError::UnknownOutcome { row: 2, ref value, .. }) if value == "crashed")
    );
    assert!(matches!(
        read_table(&cases[1].0),
        Err(MetricsError::NullValue { row: 1, column: "outcome", .. })
    ));
    assert!(matches!(
        read_table(&cases[2].0),
        Err(MetricsError::NullValue { row: 3, column: "reward", .. })
    ));
    assert!(matches!(
        read_table(&cases[3].0),
        Err(MetricsError::BadValue { row: 5, column: "seed", .. })
    ));

    // A table without a column the rates need, and a file that is not a table.
    let mut df = episodes_frame(&records("A")).unwrap().drop("trial").unwrap();
    let no_trial = dir.path().join("no-trial/episodes.parquet");
    write_frame(&no_trial, &mut df);
    let (ok, _, stderr) = report(std::slice::from_ref(&no_trial));
    assert!(!ok);
    assert_mentions(
        &stderr,
        &[&format!("cannot read {}: it has no column trial", no_trial.display())],
    );
    assert!(matches!(
        read_table(&no_trial),
        Err(MetricsError::MissingColumn { column: "trial", .. })
    ));
    let junk = dir.path().join("junk/episodes.parquet");
    std::fs::create_dir_all(junk.parent().unwrap()).unwrap();
    std::fs::write(&junk, "not parquet").unwrap();
    let (ok, _, stderr) = report(std::slice::from_ref(&junk));
    assert!(!ok && !stderr.contains("cannot write"), "{stderr}");
    assert_mentions(&stderr, &[&format!("cannot read {} as a parquet table", junk.display())]);
}

#[test]
fn one_rule_for_the_rates() {
    use Outcome::*;
    let rates = Rates::of_outcomes([
        (Collision, -5.0),
        (Success, 1.0),
        (Frozen, 0.0),
        (Blocked, 0.0),
        (NoStart, 9.0),
        (SimError, 9.0),
    ]);
    assert_eq!((rates.episodes, rates.no_starts, rates.sim_errors, rates.counted()), (6, 1, 1, 4));
    assert_eq!(
        (rates.collision, rates.success, rates.freezing, rates.blocked),
        (25.0, 25.0, 50.0, 25.0)
    );
    assert_eq!(rates.mean_reward, -1.0, "no_start and sim_error rewards left out");
    assert_eq!(
        (rates.percent(Frozen), rates.percent(NoStart)),
        (50.0, 0.0),
        "frozen counts blocked"
    );
    let none = Rates::of_outcomes([(NoStart, 0.0)]);
    assert_eq!((none.collision, none.counted()), (0.0, 0));
    let records = records("A");
    assert_eq!(
        Rates::of(&records),
        Rates::of_outcomes(records.iter().map(|r| (r.outcome, r.summary.reward)))
    );
}
