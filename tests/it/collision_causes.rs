//! Every collision with its cause: SUMO's record of each ego collision in the episodes table
//! (kind, lane, junction, who was the collider, both speeds) on both shipped scenarios, read
//! back by `cosim report` into its breakdown by kind; and tables written before these
//! columns existed still read.

use std::path::Path;
use std::process::Command as Process;

use cosim::env::outcome::Outcome;
use cosim::metrics::{episodes_frame, read_table};
use polars::prelude::*;

use crate::support::root;

/// The columns added for collision causes, in the table's order.
const CAUSE_COLUMNS: [&str; 8] = [
    "collision_kind",
    "collision_lane",
    "collision_junction",
    "ego_collider",
    "collision_ego_speed_mps",
    "collision_partner_speed_mps",
    "blocked_by",
    "blocked_after_s",
];

fn cosim(args: &[&str], paths: &[&Path]) -> String {
    let mut command = Process::new(assert_cmd::cargo::cargo_bin("cosim"));
    command.args(args);
    for p in paths {
        command.arg(p);
    }
    let out = command.output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{args:?}: {stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    stdout
}

#[test]
fn scripted_crashes_on_both_scenarios_carry_their_cause_into_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let mut collisions = 0;
    for scenario in ["intersection", "roundabout"] {
        let out = dir.path().join(scenario);
        let file = root().join(format!("scenarios/{scenario}.toml"));
        let args =
            ["-q", "eval", "--policy", "faster", "--episodes", "24", "--seed", "3", "--scenario"];
        cosim(&args, &[&file, Path::new("--out"), &out]);
        let table = read_table(&out.join("episodes.parquet")).unwrap();
        assert!(table.missing.is_empty(), "{:?}", table.missing);
        let crashed: Vec<_> =
            table.records.iter().filter(|r| r.outcome == Outcome::Collision).collect();
        assert!(crashed.len() >= 2, "{scenario}: FASTER collides in some of 24 episodes");
        for r in &crashed {
            let cause = r.summary.cause.as_ref().unwrap_or_else(|| {
                panic!("{scenario} seed {}: a collision without its record", r.at.seed)
            });
            assert!(["collision", "junction"].contains(&cause.kind.as_str()), "{cause:?}");
            assert!(cause.ego_collider, "FASTER drives into others: {cause:?}");
            assert!(cause.ego_speed_mps > 1.0 && cause.partner_speed_mps >= 0.0, "{cause:?}");
            assert_eq!(cause.junction().is_some(), cause.lane.starts_with(':'), "{cause:?}");
        }
        for r in table.records.iter().filter(|r| r.outcome != Outcome::Collision) {
            assert!(r.summary.cause.is_none(), "{scenario} seed {}: {r:?}", r.at.seed);
        }
        collisions += crashed.len();
    }
    let report = dir.path().join("report");
    let stdout = cosim(
        &["report"],
        &[
            &dir.path().join("intersection"),
            &dir.path().join("roundabout"),
            Path::new("--out"),
            &report,
        ],
    );
    assert!(stdout.contains("collision_kinds.parquet"), "{stdout}");
    let md = std::fs::read_to_string(report.join("summary.md")).unwrap();
    for scenario in ["intersection", "roundabout"] {
        assert!(md.contains(&format!("### {scenario}: collisions by kind")), "{md}");
    }
    assert!(
        md.contains("ego without right of way") || md.contains("ego hit the vehicle ahead"),
        "{md}"
    );
    let file = std::fs::File::open(report.join("collision_kinds.parquet")).unwrap();
    let kinds = ParquetReader::new(file).finish().unwrap();
    let names: Vec<&str> = kinds.get_column_names().iter().map(|n| n.as_str()).collect();
    assert_eq!(names, ["scenario", "algo", "kind", "collisions", "share_pct", "ego_stopped"]);
    let counted: u64 = kinds.column("collisions").unwrap().u64().unwrap().iter().flatten().sum();
    assert_eq!(counted as usize, collisions, "every test collision is in one kind");
    assert!(!kinds.column("kind").unwrap().str().unwrap().iter().any(|k| k == Some("unrecorded")));
}

#[test]
fn a_table_written_before_the_cause_columns_still_reads() {
    let dir = tempfile::tempdir().unwrap();
    let mut summary = crate::support::summary(Outcome::Collision, -5.0, 1.0);
    summary.collision_with = Some("east.1".into());
    let labels = cosim::metrics::RunLabels {
        run_id: "old".into(),
        scenario: "intersection".into(),
        algo: "dqn".into(),
        backend: "traci".into(),
        phase: "test".into(),
        sumo_version: "1.28.0".into(),
    };
    let record =
        cosim::metrics::EpisodeRecord::new(&labels, Default::default(), 1.0, &summary).unwrap();
    let mut df = episodes_frame(&[record]).unwrap().drop_many(CAUSE_COLUMNS);
    let path = dir.path().join("old/episodes.parquet");
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    ParquetWriter::new(std::fs::File::create(&path).unwrap()).finish(&mut df).unwrap();
    let table = read_table(&path).unwrap();
    assert_eq!(table.missing, CAUSE_COLUMNS);
    let r = &table.records[0];
    assert_eq!(
        (r.outcome, r.summary.collision_with.as_deref()),
        (Outcome::Collision, Some("east.1"))
    );
    assert!(r.summary.cause.is_none() && r.summary.blockage.is_none(), "{r:?}");
    // The report counts its collision as unrecorded.
    let report = dir.path().join("report");
    cosim(&["report"], &[path.parent().unwrap(), Path::new("--out"), &report]);
    let md = std::fs::read_to_string(report.join("summary.md")).unwrap();
    assert!(md.contains("| unrecorded | 1 (100%) |"), "{md}");
}
