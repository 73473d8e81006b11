//! Helpers shared by the test modules.

use std::path::{Path, PathBuf};

use cosim::scenario::{LoadedScenario, Scenario};

/// The repository root.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

pub fn scenario_path(name: &str) -> PathBuf {
    root().join("scenarios").join(format!("{name}.toml"))
}

pub fn load(name: &str) -> LoadedScenario {
    Scenario::load(&scenario_path(name), &[]).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// A copy of scenario `name` edited by `edit`, written to a temporary directory; its paths
/// still point at the repository's sumo_nets/.
pub fn variant(name: &str, edit: impl FnOnce(String) -> String) -> (tempfile::TempDir, PathBuf) {
    let text = std::fs::read_to_string(scenario_path(name)).unwrap();
    let nets = format!("{}/", root().join("sumo_nets").display());
    let text = edit(text.replace("../sumo_nets/", &nets));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    (dir, path)
}

/// The error text of loading `path`, which must fail.
pub fn load_error(path: &Path, overrides: &[&str]) -> String {
    let overrides: Vec<_> = overrides.iter().map(|o| o.parse().unwrap()).collect();
    match Scenario::load(path, &overrides) {
        Ok(_) => panic!("{} loaded, but an error was expected", path.display()),
        Err(e) => e.to_string(),
    }
}

/// Asserts that `text` contains every one of `parts`.
#[track_caller]
pub fn assert_mentions(text: &str, parts: &[&str]) {
    for part in parts {
        assert!(text.contains(part), "expected {part:?} in:\n{text}");
    }
}

/// The direct children of this process whose command name is `name`.
pub fn children_named(name: &str) -> Vec<u32> {
    children_of_named(std::process::id(), name)
}

/// The direct children of process `pid` (of any of its threads) whose command name is `name`.
pub fn children_of_named(pid: u32, name: &str) -> Vec<u32> {
    let mut pids = Vec::new();
    for task in std::fs::read_dir(format!("/proc/{pid}/task")).unwrap().flatten() {
        let children = std::fs::read_to_string(task.path().join("children")).unwrap_or_default();
        for pid in children.split_whitespace().filter_map(|p| p.parse::<u32>().ok()) {
            let comm = std::fs::read_to_string(format!("/proc/{pid}/comm")).unwrap_or_default();
            if comm.trim() == name {
                pids.push(pid);
            }
        }
    }
    pids
}

/// A test episode's summary: 10 decisions over 10 s at 5 m/s, 50 m driven, with `outcome`,
/// `reward` and a minimum TTC of `min_ttc_s`.
pub fn summary(
    outcome: cosim::env::outcome::Outcome,
    reward: f64,
    min_ttc_s: f64,
) -> cosim::env::EpisodeSummary {
    cosim::env::EpisodeSummary {
        steps: 10,
        sim_time_s: 10.0,
        reward,
        outcome: Some(outcome),
        mean_speed_mps: 5.0,
        distance_m: 50.0,
        ssm: cosim::env::safety::SsmExtremes { min_ttc_s: Some(min_ttc_s), ..Default::default() },
        ..Default::default()
    }
}
