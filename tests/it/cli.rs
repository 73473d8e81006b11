//! The `cosim` binary as a user runs it.

use assert_cmd::Command;
use predicates::prelude::*;

use crate::support::{root, variant};

fn cosim() -> Command {
    let mut cmd = Command::cargo_bin("cosim").unwrap();
    cmd.current_dir(root());
    cmd
}

#[test]
fn check_reports_versions_and_validates_the_scenarios() {
    cosim()
        .args(["check", "--simulate", "30"])
        .assert()
        .success()
        .stdout(predicate::str::contains("sumo       1.28.0"))
        .stdout(predicate::str::contains("libsumo    1.28.0"))
        .stdout(predicate::str::contains("libtorch   2.15.0"))
        .stdout(predicate::str::contains("traci      API 22 (SUMO 1.28.0)"))
        .stdout(predicate::str::contains("scenarios/intersection.toml ok"))
        .stdout(predicate::str::contains("scenarios/roundabout.toml ok"))
        .stdout(predicate::str::contains("ego path   roundabout: "))
        .stdout(predicate::str::contains(
            "free-road time to the goal (limit 13 s): 0 m/s never, 8 m/s",
        ))
        .stdout(predicate::str::contains("intersection: 30 s simulated"))
        .stdout(predicate::str::contains("roundabout: 30 s simulated"));
}

#[test]
fn check_runs_without_any_environment_set_by_hand() {
    // The binary finds libtorch, libpython, the venv and SUMO by itself (rpaths, baked paths).
    let bin = assert_cmd::cargo::cargo_bin("cosim");
    let out = std::process::Command::new(bin)
        .arg("check")
        .current_dir(root())
        .env_clear()
        .env("PATH", "/usr/bin:/bin")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("libsumo    1.28.0"), "{stdout}");
}

#[test]
fn a_bad_scenario_fails_with_a_message_not_a_panic() {
    let (_dir, path) = variant("roundabout", |t| t.replace("vehicles = 15", "vehicles = 0"));
    cosim()
        .arg("check")
        .arg(&path)
        .assert()
        .failure()
        .stdout(predicate::str::contains("observation.vehicles"))
        .stderr(predicate::str::contains("error: 1 problem(s) found"))
        .stderr(predicate::str::contains("panicked").not());
}

#[test]
fn a_bad_override_is_a_usage_error() {
    cosim()
        .args(["check", "--set", "nonsense"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("is not key=value"))
        .stderr(predicate::str::contains("panicked").not());
}

#[test]
fn run_trains_tests_and_reports_for_a_network() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    cosim()
        .args([
            "-q",
            "run",
            "--net",
            "sumo_nets/intersection.net.xml",
            "--episodes",
            "6",
            "--trials",
            "1",
            "--algo",
            "dqn",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success()
        .stdout(predicate::str::contains("| collision |"))
        .stdout(predicate::str::contains("report/summary.md"));
    // The report holds the run's training figure beside the test table.
    for f in [
        "episodes.parquet",
        "checkpoints/last.safetensors",
        "test/episodes.parquet",
        "report/summary.md",
        "report/summary.parquet",
        "report/plots/training-intersection.png",
        "report/plots/test-rates.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    cosim()
        .args(["run", "--net", "sumo_nets/intersection.nod.xml"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("sumo_nets/intersection.nod.xml"))
        .stderr(predicate::str::contains("not a SUMO network file"));
}

#[test]
fn bench_quick_produces_every_figure() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("bench.json");
    cosim()
        .args(["-q", "bench", "--quick", "--json"])
        .arg(&json)
        .assert()
        .success()
        .stdout(predicate::str::contains("raw_sumo"));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(report["machine"]["cpus"].as_u64().unwrap() >= 1);
    let figures = report["figures"].as_array().unwrap();
    let names: Vec<&str> = figures.iter().map(|f| f["name"].as_str().unwrap()).collect();
    for expected in [
        "raw_sumo",
        "traci_backend",
        "traci_backend_client",
        "libsumo_backend",
        "python_traci",
        "python_traci_client",
        "python_libsumo",
        "env_loop_traci",
        "env_loop_traci_prefetch",
        "env_loop_libsumo",
        "env_loop_libsumo_prefetch",
        "env_loop_traci_pool",
        "env_loop_native_prefetch_pool",
        "safety_env_loop_traci",
        "safety_env_loop_traci_per_step",
        "safety_env_loop_native_per_step",
        "reset_from_pool_traci",
        "reset_from_pool_native",
        "eval_idle_warmup",
        "eval_idle_pool",
        "vector_ceiling_n2",
        "vector_steps_traci_n1",
        "vector_steps_traci_n2",
        "vector_steps_libsumo_n1",
        "vector_steps_libsumo_n2",
        "vector_traci_n1",
        "vector_traci_n2",
        "vector_libsumo_n1",
        "vector_libsumo_n2",
        "dqn_step_mlp",
        "dqn_step_attention",
        "ppo_rollout_and_update",
        "train_loop_dqn",
        "train_loop_attn-dqn",
    ] {
        assert!(names.contains(&expected), "{expected} missing from {names:?}");
    }
    // Only that each figure was produced: never a timing assertion.
    for f in figures {
        assert!(f["median"].as_f64().is_some_and(|m| m > 0.0), "{f}");
    }
}

#[test]
fn view_without_a_display_says_so_and_points_at_render() {
    cosim()
        .args(["view", "--policy", "idle", "--scenario", "scenarios/intersection.toml"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .assert()
        .failure()
        .stderr(predicate::str::contains("needs a display"))
        .stderr(predicate::str::contains("cosim render"));
}

#[test]
fn an_error_quoting_its_cause_is_printed_once() {
    let dir = tempfile::tempdir().unwrap();
    let out = cosim().current_dir(dir.path()).args(["bench", "--quick"]).assert().failure();
    let stderr = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(stderr.contains("cannot read scenarios/intersection.toml"), "{stderr}");
    assert_eq!(stderr.matches("No such file or directory").count(), 1, "{stderr}");
}

#[test]
fn trace_connect_to_a_silent_server_fails_after_its_handshake_timeout() {
    // Accepts every connection and never answers.
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    std::thread::spawn(move || {
        let mut held = Vec::new();
        for stream in listener.incoming() {
            held.push(stream);
        }
    });
    let dir = tempfile::tempdir().unwrap();
    let out = cosim()
        .args(["trace", "--connect", &addr.to_string(), "--timeout", "1", "--steps", "5", "--out"])
        .arg(dir.path().join("trace.csv"))
        .timeout(std::time::Duration::from_secs(50))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    for part in [
        &addr.to_string(),
        "accepted the connection",
        "did not answer TraCI's version handshake within 1 s",
    ] {
        assert!(stderr.contains(part), "{part:?} in {stderr}");
    }
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!dir.path().join("trace.csv").exists());
}

/// `cosim eval` of the idle policy with stderr piped (not a terminal), the progress interval
/// from `every` (unset: the default); returns stderr.
fn eval_without_a_terminal(episodes: u64, every: Option<&str>) -> String {
    let dir = tempfile::tempdir().unwrap();
    let mut cmd = cosim();
    cmd.args(["eval", "--policy", "idle", "--episodes", &episodes.to_string()])
        .args(["--scenario", "scenarios/intersection.toml", "--out"])
        .arg(dir.path().join("eval"))
        .env_remove("RUST_LOG");
    match every {
        Some(every) => cmd.env(cosim::progress::EVERY_VAR, every),
        None => cmd.env_remove(cosim::progress::EVERY_VAR),
    };
    let out = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{}\n{stderr}", String::from_utf8_lossy(&out.stdout));
    stderr
}

#[test]
fn eval_without_a_terminal_logs_progress_lines() {
    let stderr = eval_without_a_terminal(30, Some("0"));
    for done in 1..=30 {
        let line = format!("eval: {done}/30 episodes, ");
        let logged = stderr
            .lines()
            .any(|l| l.contains(&line) && l.contains("episodes/") && l.contains("left"));
        assert!(logged, "{line:?} in {stderr}");
    }
    let last = stderr.lines().find(|l| l.contains("eval: finished 30/30 episodes in "));
    let last = last.unwrap_or_else(|| panic!("no last line in {stderr}"));
    assert!(last.contains("| eval idle on intersection"), "{last}");
}

#[test]
fn eval_without_a_terminal_logs_a_last_progress_line_by_default() {
    let stderr = eval_without_a_terminal(2, None);
    assert!(stderr.contains("eval: finished 2/2 episodes in "), "{stderr}");
}

/// cosim's log output when its stderr is a terminal (a pseudo-terminal from util-linux's
/// `script`), with `NO_COLOR` set or not.
fn logs_on_a_terminal(no_color: bool) -> String {
    let dir = tempfile::tempdir().unwrap();
    let command = format!(
        "{} -v trace --sumocfg {} --steps 5 --out {}",
        assert_cmd::cargo::cargo_bin("cosim").display(),
        root().join("sumo_nets/intersection.sumocfg").display(),
        dir.path().join("trace.csv").display()
    );
    let typescript = dir.path().join("typescript");
    let mut script = std::process::Command::new("script");
    script.args(["-qec", &command]).arg(&typescript).stdout(std::process::Stdio::null());
    if no_color {
        script.env("NO_COLOR", "1");
    } else {
        script.env_remove("NO_COLOR");
    }
    assert!(script.status().expect("util-linux's script runs").success());
    std::fs::read_to_string(&typescript).unwrap()
}

#[test]
fn logs_are_coloured_on_a_terminal_unless_no_color_is_set() {
    let coloured = logs_on_a_terminal(false);
    assert!(coloured.contains("started SUMO") && coloured.contains('\u{1b}'), "{coloured}");
    let plain = logs_on_a_terminal(true);
    assert!(plain.contains("started SUMO") && !plain.contains('\u{1b}'), "{plain}");
}
