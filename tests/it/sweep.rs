//! Sweeps end to end: the grid's cells, a kill in the middle, and a resume that runs only
//! what was unfinished, a stopped training going on exactly where it stopped.

use std::process::Command as Process;
use std::time::{Duration, Instant};

use cosim::metrics::read_episodes;
use cosim::study::sweep::{Shard, load};

use crate::support::root;

/// A sweep file `dir/<name>` over the intersection (TraCI, one test trial): the `[sweep]`
/// keys given in `keys`, then the rest.
fn intersection_sweep(
    dir: &std::path::Path,
    name: &str,
    keys: &str,
    rest: &str,
) -> std::path::PathBuf {
    let path = dir.join(name);
    let scenario = root().join("scenarios/intersection.toml");
    std::fs::write(
        &path,
        format!(
            "[sweep]\nscenarios = [\"{}\"]\n{keys}test_trials = 1\nbackend = \"traci\"\n{rest}",
            scenario.display()
        ),
    )
    .unwrap();
    path
}

fn sweep_file(dir: &std::path::Path) -> std::path::PathBuf {
    let keys = "algos = [\"dqn\", \"ppo\"]\nseeds = [1, 2]\nepisodes = 3\ntest_episodes = 4\n";
    intersection_sweep(dir, "tiny.toml", keys, "[sweep.grid]\n\"traffic.density\" = [1.0]\n")
}

#[test]
fn the_grid_expands_and_shards_deterministically() {
    let dir = tempfile::tempdir().unwrap();
    let (spec, cells) = load(&sweep_file(dir.path())).unwrap();
    assert_eq!(spec.episodes, 3);
    let ids: Vec<_> = cells.iter().map(|c| c.id.as_str()).collect();
    assert_eq!(
        ids,
        [
            "intersection-dqn-s1-traffic.density_1.0",
            "intersection-dqn-s2-traffic.density_1.0",
            "intersection-ppo-s1-traffic.density_1.0",
            "intersection-ppo-s2-traffic.density_1.0"
        ]
    );
    assert_eq!(cells[0].overrides, ["traffic.density=1.0"]);
    let shards: Vec<Shard> = ["0/2", "1/2"].iter().map(|s| s.parse().unwrap()).collect();
    let share = |s: &Shard| (0..cells.len()).filter(|i| s.contains(*i)).collect::<Vec<_>>();
    assert_eq!((share(&shards[0]), share(&shards[1])), (vec![0, 2], vec![1, 3]));
    assert!("2/2".parse::<Shard>().is_err() && "x".parse::<Shard>().is_err());
}

#[test]
fn the_papers_sweep_sets_each_cell_as_the_studys_scripts_did() {
    let (spec, paper) = load(&root().join("scenarios/paper.toml")).unwrap();
    assert_eq!(paper.len(), 2 * 6 * 5, "2 scenarios × (3 SB2 + 3 rl-agents learners) × 5 seeds");
    assert_eq!(spec.checkpoint, None, "each algorithm tests the checkpoint the study tested");
    let cell = |id: &str| paper.iter().find(|c| c.id == id).unwrap_or_else(|| panic!("{id}"));
    let sorted = "observation.order=\"sorted\"";
    let a2c = cell("intersection-a2c-s1");
    assert_eq!(
        (a2c.overrides.as_slice(), a2c.test_overrides.len()),
        ([sorted.to_owned()].as_slice(), 0)
    );
    for id in ["intersection-ppo-s2", "intersection-sb2-dqn-s3"] {
        assert_eq!(cell(id).test_overrides, [sorted], "{id}: trained shuffled, tested sorted");
    }
    assert_eq!(cell("intersection-sb2-dqn-s1").overrides, ["agent.sb2_dqn.exploration.end=0.0"]);
    let hole = "episode.goal=\"study_exit_lanes\"";
    for id in ["roundabout-sb2-dqn-s1", "roundabout-a2c-s1", "roundabout-attn-dqn-s4"] {
        let c = cell(id);
        assert!(c.overrides == [hole] && c.test_overrides.is_empty(), "{id}: {c:?}");
    }
    let c = cell("intersection-attn-dqn-s1");
    assert!(c.overrides.is_empty() && c.test_overrides.is_empty(), "{c:?}");
    // Every override parses against the settings it names.
    for c in &paper {
        let dir = tempfile::tempdir().unwrap();
        let job = cosim::study::sweep::cell_job(&spec, c, dir.path()).unwrap();
        cosim::study::job::agent_config(&job.overrides).unwrap();
    }
}

#[test]
fn the_small_papers_sweep_is_the_papers_at_a_smaller_size() {
    let (spec, small) = load(&root().join("scenarios/paper-small.toml")).unwrap();
    let (_, paper) = load(&root().join("scenarios/paper.toml")).unwrap();
    assert_eq!(small.len(), 2 * 6);
    for cell in &small {
        let twin =
            paper.iter().find(|c| c.scenario == cell.scenario && c.algo == cell.algo).unwrap();
        // The same settings, but SB2's exploration scaled to the run.
        let scaled: Vec<&String> =
            cell.overrides.iter().filter(|o| !o.contains("exploration.steps")).collect();
        assert_eq!(scaled, twin.overrides.iter().collect::<Vec<_>>(), "{}", cell.id);
        assert_eq!(cell.test_overrides, twin.test_overrides, "{}", cell.id);
        let dir = tempfile::tempdir().unwrap();
        let job = cosim::study::sweep::cell_job(&spec, cell, dir.path()).unwrap();
        cosim::study::job::agent_config(&job.overrides).unwrap();
    }
}

#[test]
fn a_sweep_override_naming_an_unknown_scenario_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = sweep_file(dir.path());
    let text = std::fs::read_to_string(&path).unwrap()
        + "[[sweep.override]]\nscenarios = [\"nowhere.toml\"]\nset = [\"traffic.density=2\"]\n";
    std::fs::write(&path, text).unwrap();
    let message = format!("{:#}", load(&path).unwrap_err());
    assert!(message.contains("nowhere.toml") && message.contains("sweep.scenarios"), "{message}");
}

#[test]
fn a_killed_sweep_resumes_with_only_the_unfinished_cells() {
    let dir = tempfile::tempdir().unwrap();
    let file = sweep_file(dir.path());
    let out = dir.path().join("out");
    let cosim = assert_cmd::cargo::cargo_bin("cosim");
    let mut first = Process::new(&cosim)
        .arg("-q")
        .arg("sweep")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .spawn()
        .unwrap();
    // Kill it as soon as the first cell is complete (a second is then under way).
    let started = Instant::now();
    while !out.join("cells/intersection-dqn-s1-traffic.density_1.0/done").is_file() {
        assert!(started.elapsed() < Duration::from_secs(120), "the first cell never finished");
        std::thread::sleep(Duration::from_millis(50));
    }
    first.kill().unwrap();
    first.wait().unwrap();
    let done_before = std::fs::read_dir(out.join("cells"))
        .unwrap()
        .flatten()
        .filter(|e| e.path().join("done").is_file())
        .count();
    let out_text = Process::new(&cosim)
        .arg("-q")
        .arg("sweep")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .args(["--jobs", "2"])
        .output()
        .unwrap();
    assert!(out_text.status.success(), "{}", String::from_utf8_lossy(&out_text.stderr));
    let stdout = String::from_utf8_lossy(&out_text.stdout);
    assert!(
        stdout.contains(&format!("{} cells run now, 4 of 4 done", 4 - done_before)),
        "{stdout} ({done_before} done before)"
    );
    for cell in std::fs::read_dir(out.join("cells")).unwrap().flatten() {
        let train = read_episodes(&cell.path().join("episodes.parquet")).unwrap();
        let test = read_episodes(&cell.path().join("test/episodes.parquet")).unwrap();
        assert_eq!((train.len(), test.len()), (3, 4), "{}", cell.path().display());
        assert!(test.iter().all(|r| r.phase == "test"));
    }
    let report = Process::new(&cosim).arg("report").arg(&out).output().unwrap();
    let text = String::from_utf8_lossy(&report.stdout);
    assert!(report.status.success() && text.contains("16 test episodes from 8 tables"), "{text}");
}

#[test]
fn a_cell_tests_the_studys_checkpoint_with_its_test_only_settings() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("one.toml");
    std::fs::write(
        &file,
        format!(
            "[sweep]\nscenarios = [\"{}\"]\nalgos = [\"ppo\", \"dqn\"]\nseeds = [1]\nepisodes = 2\ntest_trials = 1\ntest_episodes = 2\nbackend = \"traci\"\n\
[[sweep.override]]\nalgos = [\"ppo\"]\ntest_set = [\"observation.order=\\\"sorted\\\"\"]\n",
            root().join("scenarios/intersection.toml").display()
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    let status = Process::new(assert_cmd::cargo::cargo_bin("cosim"))
        .args(["-q", "sweep"])
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let cell = |id: &str, file: &str| {
        std::fs::read_to_string(out.join("cells").join(id).join(file)).unwrap()
    };
    // PPO (stable-baselines 2): the final network, tested on sorted rows it was not trained on.
    let tested: toml::Table =
        toml::from_str(&cell("intersection-ppo-s1", "test/tested.toml")).unwrap();
    assert!(tested["checkpoint"].as_str().unwrap().ends_with("checkpoints/last.safetensors"));
    assert_eq!(tested["test_overrides"].as_array().unwrap().len(), 1);
    assert!(cell("intersection-ppo-s1", "test/scenario.toml").contains("order = \"sorted\""));
    assert!(cell("intersection-ppo-s1", "scenario.toml").contains("order = \"shuffled\""));
    // DQN (rl-agents): `best`.
    let tested: toml::Table =
        toml::from_str(&cell("intersection-dqn-s1", "test/tested.toml")).unwrap();
    assert!(tested["checkpoint"].as_str().unwrap().ends_with("checkpoints/best.safetensors"));
    assert!(cell("intersection-dqn-s1", "test/scenario.toml").contains("order = \"shuffled\""));
}

/// The shard of a Slurm array task `id` of `--array=MIN-MAX[:STEP]`, as Slurm sets it.
fn slurm_shard(id: usize, min: usize, step: usize, count: usize) -> Result<Option<Shard>, String> {
    let vars = [
        ("SLURM_ARRAY_TASK_ID", id),
        ("SLURM_ARRAY_TASK_MIN", min),
        ("SLURM_ARRAY_TASK_STEP", step),
        ("SLURM_ARRAY_TASK_COUNT", count),
    ];
    Shard::from_vars(|name| vars.iter().find(|(n, _)| *n == name).map(|(_, v)| v.to_string()))
        .map_err(|e| e.to_string())
}

#[test]
fn slurm_and_kubernetes_array_indices_give_every_shard_once() {
    // --array=0-49, 1-50, 0-98:2 and 5-9: every task a shard, every shard one task.
    for (min, max, step) in [(0, 49, 1), (1, 50, 1), (0, 98, 2), (5, 9, 1)] {
        let ids: Vec<usize> = (min..=max).step_by(step).collect();
        let count = ids.len();
        let mut indices: Vec<usize> = ids
            .iter()
            .map(|&id| {
                let shard = slurm_shard(id, min, step, count).unwrap().expect("a shard");
                assert_eq!(shard.count, count, "--array={min}-{max}:{step}");
                shard.index
            })
            .collect();
        indices.sort_unstable();
        assert_eq!(indices, (0..count).collect::<Vec<_>>(), "--array={min}-{max}:{step}");
    }
    // Kubernetes: the completion index of the count the template sets.
    let k8s = |index: &str, count: Option<&str>| {
        Shard::from_vars(|name| match name {
            "JOB_COMPLETION_INDEX" => Some(index.to_owned()),
            "COSIM_SHARD_COUNT" => count.map(str::to_owned),
            _ => None,
        })
        .map_err(|e| e.to_string())
    };
    assert_eq!(k8s("3", Some("60")), Ok(Some(Shard { index: 3, count: 60 })));
    // No variables: every cell.
    assert_eq!(Shard::from_vars(|_| None), Ok(None));

    // What names no shard is an error naming the variables and their values, never "all".
    let e = slurm_shard(50, 0, 1, 50).unwrap_err();
    assert!(e.contains("SLURM_ARRAY_TASK_ID=50") && e.contains("not below the count 50"), "{e}");
    let e = slurm_shard(3, 0, 2, 50).unwrap_err();
    assert!(e.contains("not MIN + k × STEP"), "{e}");
    let e = Shard::from_vars(|name| (name == "SLURM_ARRAY_TASK_ID").then(|| "7".to_owned()))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("SLURM_ARRAY_TASK_ID=7")
            && e.contains(
                "without SLURM_ARRAY_TASK_MIN, SLURM_ARRAY_TASK_STEP, SLURM_ARRAY_TASK_COUNT"
            ),
        "{e}"
    );
    let e = k8s("60", Some("60")).unwrap_err();
    assert!(e.contains("JOB_COMPLETION_INDEX=60") && e.contains("COSIM_SHARD_COUNT=60"), "{e}");
    let e = k8s("2", None).unwrap_err();
    assert!(e.contains("without COSIM_SHARD_COUNT"), "{e}");
    let e = k8s("x", Some("4")).unwrap_err();
    assert!(e.contains("JOB_COMPLETION_INDEX=x is not a whole number"), "{e}");
}

#[test]
fn a_sweep_whose_array_index_names_no_shard_runs_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let file = sweep_file(dir.path());
    let out = dir.path().join("out");
    // Task 50 of --array=1-50 taken as a 0-based index was "every cell" before.
    let done = Process::new(assert_cmd::cargo::cargo_bin("cosim"))
        .args(["sweep"])
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .envs([
            ("SLURM_ARRAY_TASK_ID", "51"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_STEP", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "50"),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(!done.status.success(), "{stderr}");
    assert!(stderr.contains("SLURM_ARRAY_TASK_ID=51") && !stderr.contains("panicked"), "{stderr}");
    assert!(!out.join("cells").exists(), "no cell was started");
}

/// The pids of `pid`'s child processes.
fn children_of(pid: u32) -> Vec<u32> {
    std::fs::read_to_string(format!("/proc/{pid}/task/{pid}/children"))
        .unwrap_or_default()
        .split_whitespace()
        .filter_map(|p| p.parse().ok())
        .collect()
}

#[test]
fn a_sweep_of_four_cells_sent_sigterm_stops_its_cell_starts_no_other_and_a_rerun_finishes_them() {
    let dir = tempfile::tempdir().unwrap();
    let keys = "algos = [\"dqn\"]\nseeds = [1, 2, 3, 4]\nepisodes = 40\ntest_episodes = 2\n";
    let file = intersection_sweep(dir.path(), "four.toml", keys, "");
    let out = dir.path().join("out");
    let cosim = assert_cmd::cargo::cargo_bin("cosim");
    let mut sweep = Process::new(&cosim)
        .arg("-q")
        .arg("sweep")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // SIGTERM (as Slurm and Kubernetes send it) once the first cell has trained a few episodes.
    let first = out.join("cells/intersection-dqn-s1");
    wait_for_lines(&first.join("monitor.csv"), 4);
    let descendants = descendants_of(sweep.id());
    assert!(!descendants.is_empty(), "the sweep runs its cell in a process of its own");
    let signalled = Instant::now();
    assert!(
        Process::new("kill").args(["-TERM", &sweep.id().to_string()]).status().unwrap().success()
    );
    let status = sweep.wait().unwrap();
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut sweep.stderr.take().unwrap(), &mut stderr).unwrap();
    assert_eq!(status.code(), Some(75), "a stopped sweep exits 75: {stderr}");
    assert!(
        signalled.elapsed() < Duration::from_secs(30),
        "it stopped after the episode it was in"
    );
    assert!(
        stderr.contains("interrupted") && stderr.contains("run the same command again"),
        "{stderr}"
    );
    assert!(!first.join("done").exists(), "a cell stopped mid-training is not done");
    assert!(
        !out.join("cells/intersection-dqn-s2").exists(),
        "no cell is started after the request"
    );
    let trained = read_episodes(&first.join("episodes.parquet")).unwrap();
    assert!(
        !trained.is_empty() && trained.len() < 40,
        "the finished episodes are written: {}",
        trained.len()
    );
    assert!(!first.join("test/episodes.parquet").exists(), "a stopped training is not tested");
    assert_gone(&descendants, "the stopped sweep");
    // The same command again finishes both cells.
    let rerun = Process::new(&cosim)
        .arg("-q")
        .arg("sweep")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(rerun.status.success(), "{}", String::from_utf8_lossy(&rerun.stderr));
    for seed in [1, 2, 3, 4] {
        let cell = out.join(format!("cells/intersection-dqn-s{seed}"));
        assert!(cell.join("done").is_file(), "seed {seed}");
        assert_eq!(read_episodes(&cell.join("episodes.parquet")).unwrap().len(), 40, "seed {seed}");
    }
    // The stopped cell went on where it stopped: its training is the one a sweep never
    // stopped trains (the cell run alone, into another folder).
    let whole = dir.path().join("whole");
    let alone = Process::new(&cosim)
        .args(["-q", "sweep"])
        .arg(&file)
        .arg("--out")
        .arg(&whole)
        .args(["--cell", "intersection-dqn-s1"])
        .output()
        .unwrap();
    assert!(alone.status.success(), "{}", String::from_utf8_lossy(&alone.stderr));
    assert_eq!(training(&first), training(&whole.join("cells/intersection-dqn-s1")));
}

/// A cell's training episodes, their wall times blanked.
fn training(cell: &std::path::Path) -> Vec<cosim::metrics::EpisodeRecord> {
    let mut records = read_episodes(&cell.join("episodes.parquet")).unwrap();
    records.iter_mut().for_each(|r| r.wall_time_s = 0.0);
    records
}

/// Waits (at most two minutes) until `file` has `lines` lines.
fn wait_for_lines(file: &std::path::Path, lines: usize) {
    let started = Instant::now();
    while std::fs::read_to_string(file).unwrap_or_default().lines().count() < lines {
        assert!(started.elapsed() < Duration::from_secs(120), "{} never grew", file.display());
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// `pid`'s children and grandchildren.
fn descendants_of(pid: u32) -> Vec<u32> {
    let mut descendants = children_of(pid);
    descendants.extend(descendants.clone().iter().flat_map(|&c| children_of(c)));
    descendants
}

/// Asserts that every process of `pids` is gone (or a zombie) within two seconds.
fn assert_gone(pids: &[u32], after: &str) {
    for pid in pids {
        let gone = (0..100).any(|_| {
            std::thread::sleep(Duration::from_millis(20));
            !std::path::Path::new(&format!("/proc/{pid}")).exists()
                || std::fs::read_to_string(format!("/proc/{pid}/stat"))
                    .is_ok_and(|s| s.contains(") Z "))
        });
        assert!(gone, "process {pid} outlived {after}");
    }
}

/// `cosim -q sweep FILE --out OUT` as a child, its output captured.
fn sweep_process(file: &std::path::Path, out: &std::path::Path) -> std::process::Child {
    Process::new(assert_cmd::cargo::cargo_bin("cosim"))
        .arg("-q")
        .arg("sweep")
        .arg(file)
        .arg("--out")
        .arg(out)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

/// How many cells a finished sweep says it ran ("N cells run now, ...").
fn cells_ran(child: std::process::Child) -> usize {
    let done = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&done.stdout).into_owned();
    assert!(done.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&done.stderr));
    assert!(stdout.contains("4 of 4 done"), "{stdout}");
    stdout.split_whitespace().next().and_then(|n| n.parse().ok()).expect(&stdout)
}

#[test]
fn two_sweeps_on_one_folder_run_each_cell_once() {
    let dir = tempfile::tempdir().unwrap();
    let file = sweep_file(dir.path());
    let out = dir.path().join("out");
    let (a, b) = (sweep_process(&file, &out), sweep_process(&file, &out));
    let (ran_a, ran_b) = (cells_ran(a), cells_ran(b));
    assert_eq!(ran_a + ran_b, 4, "every cell ran once: {ran_a} + {ran_b}");
    for cell in std::fs::read_dir(out.join("cells")).unwrap().flatten() {
        if cell.path().is_dir() {
            assert!(cell.path().join("done").is_file(), "{}", cell.path().display());
            let test = read_episodes(&cell.path().join("test/episodes.parquet")).unwrap();
            assert_eq!(test.len(), 4, "{}", cell.path().display());
            // The cell's log says what it did.
            let log = std::fs::read_to_string(cell.path().join("log.txt")).unwrap();
            assert!(log.contains("finished") && log.contains("episodes"), "{log}");
        } else {
            panic!("a lease outlived its sweep: {}", cell.path().display());
        }
    }
}

#[test]
fn a_cell_whose_lease_is_held_is_left_alone_and_a_dead_holders_is_taken_over() {
    let dir = tempfile::tempdir().unwrap();
    let file = sweep_file(dir.path());
    let out = dir.path().join("out");
    let cells = out.join("cells");
    std::fs::create_dir_all(&cells).unwrap();
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap().trim().to_owned();
    let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_secs();
    let lease = |pid: u32| format!("host = {host:?}\npid = {pid}\nheartbeat_s = {now}\n");
    // One cell's lease left by a sweep that was SIGKILLed (its pid is dead), with the half
    // run it left; another's held by a live process (this test).
    let mut dead = Process::new("true").spawn().unwrap();
    let dead_pid = dead.id();
    dead.wait().unwrap();
    let (killed, held) =
        ("intersection-dqn-s1-traffic.density_1.0", "intersection-ppo-s2-traffic.density_1.0");
    std::fs::write(cells.join(format!("{killed}.lease")), lease(dead_pid)).unwrap();
    std::fs::create_dir_all(cells.join(killed)).unwrap();
    std::fs::write(cells.join(killed).join("episodes.parquet"), b"half").unwrap();
    std::fs::write(cells.join(format!("{held}.lease")), lease(std::process::id())).unwrap();
    let sweep = sweep_process(&file, &out);
    // The other three finish; the held one is neither cleared nor started.
    let started = Instant::now();
    while ["intersection-dqn-s1", "intersection-dqn-s2", "intersection-ppo-s1"]
        .iter()
        .any(|c| !cells.join(format!("{c}-traffic.density_1.0/done")).is_file())
    {
        assert!(started.elapsed() < Duration::from_secs(180), "the free cells never finished");
        std::thread::sleep(Duration::from_millis(100));
    }
    std::thread::sleep(Duration::from_secs(2));
    assert!(!cells.join(held).exists(), "a cell whose lease a live process holds was started");
    // Its holder gives it up unfinished: the waiting sweep takes it and finishes.
    std::fs::remove_file(cells.join(format!("{held}.lease"))).unwrap();
    assert_eq!(cells_ran(sweep), 4);
    assert!(read_episodes(&cells.join(killed).join("episodes.parquet")).is_ok(), "run afresh");
}

/// The slurm.conf of a Slurm this machine runs (CI starts one with
/// `deploy/slurm/single-node.sh` where it can), from `SLURM_CONF`.
fn running_slurm() -> Option<std::path::PathBuf> {
    let conf = std::path::PathBuf::from(std::env::var_os("SLURM_CONF")?);
    let up = Process::new("sinfo").args(["-h", "-o", "%T"]).output().ok()?;
    (conf.is_file() && up.status.success()).then_some(conf)
}

#[test]
fn the_slurm_template_runs_each_cell_once_as_an_array_on_a_real_slurm() {
    let Some(conf) = running_slurm() else {
        eprintln!(
            "SKIPPED: no Slurm runs here (SLURM_CONF unset, or sinfo fails); \
             deploy/slurm/single-node.sh starts one"
        );
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let keys = "algos = [\"dqn\"]\nseeds = [1, 2]\nepisodes = 3\ntest_episodes = 2\n";
    let file = intersection_sweep(dir.path(), "two.toml", keys, "");
    let out = dir.path().join("out");
    // The template runs COSIM_HOME's target/release/cosim: here, the binary under test.
    let home = dir.path().join("home");
    std::fs::create_dir_all(home.join("target/release")).unwrap();
    std::os::unix::fs::symlink(
        assert_cmd::cargo::cargo_bin("cosim"),
        home.join("target/release/cosim"),
    )
    .unwrap();
    // Task ids 1 and 2 (`--array=1-2`, not 0-based): shards 0/2 and 1/2.
    let submitted = Process::new("sbatch")
        .args(["--parsable", "--array=1-2", "--cpus-per-task=1", "--mem=1G"])
        .arg(format!("--output={}/task-%a.log", dir.path().display()))
        .env("SLURM_CONF", &conf)
        .env("COSIM_HOME", &home)
        .arg(root().join("deploy/slurm/sweep.sbatch"))
        .arg(&file)
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&submitted.stderr);
    assert!(submitted.status.success(), "sbatch: {stderr}");
    let job = String::from_utf8_lossy(&submitted.stdout).trim().to_owned();
    let started = Instant::now();
    loop {
        let queue = Process::new("squeue").args(["-h", "-j", &job]).output().unwrap();
        if String::from_utf8_lossy(&queue.stdout).trim().is_empty() {
            break;
        }
        if started.elapsed() > Duration::from_secs(600) {
            let _ = Process::new("scancel").arg(&job).status();
            panic!("the array job {job} did not finish in 10 minutes");
        }
        std::thread::sleep(Duration::from_millis(500));
    }
    let mut ran = 0;
    for task in [1, 2] {
        let log = std::fs::read_to_string(dir.path().join(format!("task-{task}.log"))).unwrap();
        assert!(log.contains("1 cells run now"), "task {task} ran one cell: {log}");
        ran += 1;
    }
    assert_eq!(ran, 2);
    for seed in [1, 2] {
        let cell = out.join(format!("cells/intersection-dqn-s{seed}"));
        assert!(cell.join("done").is_file(), "seed {seed} done");
        assert_eq!(read_episodes(&cell.join("episodes.parquet")).unwrap().len(), 3);
    }
}
