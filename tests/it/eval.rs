//! `cosim eval` end to end: the episodes table on disk, readable from Python with the
//! documented columns and types, and the printed summary.

use std::process::Command as Process;

use crate::support::root;

const COLUMNS: &str = "run_id,scenario,algo,backend,seed,sumo_seed,phase,trial,episode,global_step,steps,\
sim_time_s,wall_time_s,reward,outcome,collision_with,mean_speed_mps,distance_m,min_ttc_s,min_pet_s,\
max_drac_mps2,other_collisions,cosim_version,sumo_version,collision_kind,collision_lane,collision_junction,\
ego_collider,collision_ego_speed_mps,collision_partner_speed_mps,blocked_by,blocked_after_s,max_mdrac_mps2,\
tet_s,tit_s2,tet_serious_s,tit_serious_s2,max_jerk_mps3,rms_jerk_mps3,max_decel_mps2,min_ttc_box_s,conflicts,serious_conflicts,hard_brakings";

#[test]
fn eval_writes_an_episodes_table_python_can_read() {
    let dir = tempfile::tempdir().unwrap();
    let out = Process::new(assert_cmd::cargo::cargo_bin("cosim"))
        .args([
            "eval",
            "--policy",
            "random",
            "--episodes",
            "6",
            "--trials",
            "2",
            "--seed",
            "5",
            "--scenario",
        ])
        .arg(root().join("scenarios/roundabout.toml"))
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    for part in [
        "random on roundabout, 2 trial(s) × 6 episodes",
        "collision",
        "success",
        "freezing",
        "sim_error",
    ] {
        assert!(stdout.contains(part), "{part:?} in {stdout}");
    }
    let script = r#"
import sys, pyarrow.parquet as pq
t = pq.read_table(sys.argv[1])
print(",".join(t.column_names))
print(t.num_rows)
print(sorted(set(t.column("trial").to_pylist())))
print(set(t.column("phase").to_pylist()), set(t.column("algo").to_pylist()))
print(all(o in ("collision", "success", "frozen", "blocked", "no_start", "sim_error") for o in t.column("outcome").to_pylist()))
print(t.schema.field("reward").type, t.schema.field("steps").type, t.schema.field("seed").type)
print(len(set(t.column("seed").to_pylist())))
"#;
    let py = Process::new(root().join(".venv/bin/python"))
        .args(["-c", script])
        .arg(dir.path().join("episodes.parquet"))
        .output()
        .unwrap();
    assert!(py.status.success(), "{}", String::from_utf8_lossy(&py.stderr));
    let text = String::from_utf8(py.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], COLUMNS);
    assert_eq!(lines[1], "12");
    assert_eq!(lines[2], "[0, 1]");
    assert_eq!(lines[3], "{'test'} {'random'}");
    assert_eq!(lines[4], "True");
    assert_eq!(lines[5], "double uint32 uint64");
    assert_eq!(lines[6], "12", "every test episode has its own seed");
}

/// A route file whose 60 m long `blocker` stands still from the start of the run with its
/// front 25 m ahead of the ego's start (beyond the 20 m cleared around it), so that its body
/// covers the start for good.
fn blocked_start(dir: &std::path::Path) -> String {
    let scenario = crate::support::load("intersection");
    let front = scenario.start_lane_pos_m + 25.0;
    let routes = dir.join("blocker.rou.xml");
    std::fs::write(
        &routes,
        format!(
            r#"<routes>
    <vType id="long_t" length="60" sigma="0"/>
    <vehicle id="blocker" type="long_t" depart="0" departPos="{front}" departSpeed="0">
        <route edges="south_in west_out"/>
        <stop lane="south_in_0" endPos="{front}" duration="100000"/>
    </vehicle>
</routes>"#
        ),
    )
    .unwrap();
    format!("sumo.routes=[\"{}\"]", routes.display())
}

#[test]
fn a_start_that_stays_occupied_is_a_no_start_episode_and_the_run_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let set_routes = blocked_start(dir.path());
    // The environment: the reset fails with a clear error, and the episode's outcome is no_start.
    let mut env =
        crate::env::make_env("intersection", &[&set_routes], cosim::backend::BackendKind::Traci);
    let err = env.reset(1).unwrap_err();
    assert!(err.ends_before_start(), "{err}");
    assert!(err.to_string().contains("could not be inserted"), "{err}");
    assert_eq!(env.summary().and_then(|s| s.outcome), Some(cosim::env::outcome::Outcome::NoStart));
    // A run records such episodes, excludes them from the rates and finishes.
    let out = Process::new(assert_cmd::cargo::cargo_bin("cosim"))
        .args([
            "eval",
            "--policy",
            "idle",
            "--episodes",
            "2",
            "--seed",
            "5",
            "--set",
            &set_routes,
            "--scenario",
        ])
        .arg(root().join("scenarios/intersection.toml"))
        .arg("--out")
        .arg(dir.path().join("eval"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        stdout
            .lines()
            .any(|l| l.trim_start().starts_with("no_start") && l.trim_end().ends_with('2')),
        "{stdout}"
    );
    let records = cosim::metrics::read_episodes(&dir.path().join("eval/episodes.parquet")).unwrap();
    assert_eq!(
        records.iter().map(|r| r.outcome.as_str()).collect::<Vec<_>>(),
        ["no_start", "no_start"]
    );
}

/// Runs `cosim eval` on the intersection with `args` into `dir`, which must fail; its stderr.
fn eval_refused(args: &[&str], dir: &std::path::Path) -> String {
    let out = Process::new(assert_cmd::cargo::cargo_bin("cosim"))
        .arg("eval")
        .args(args)
        .arg("--scenario")
        .arg(root().join("scenarios/intersection.toml"))
        .arg("--out")
        .arg(dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "cosim eval {args:?} must fail: {stderr}");
    assert!(!dir.join("episodes.parquet").exists(), "nothing is written for {args:?}");
    stderr
}

#[test]
fn a_count_that_makes_no_protocol_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (flag, named) in [("--episodes", "episodes per trial"), ("--trials", "trials")] {
        let stderr = eval_refused(&["--policy", "idle", flag, "0"], dir.path());
        assert!(stderr.contains(named) && stderr.contains("at least one"), "{flag} 0: {stderr}");
    }
}

#[test]
fn greedy_is_refused_for_a_policy_that_needs_no_training() {
    let dir = tempfile::tempdir().unwrap();
    let stderr = eval_refused(&["--policy", "idle", "--greedy"], dir.path());
    assert!(
        stderr.contains("--greedy applies to a checkpoint") && stderr.contains("idle"),
        "{stderr}"
    );
}
