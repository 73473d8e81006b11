//! SUMO without cosim: raw `sumo` runs (the floor, and the machine's ceiling for running
//! several at once) and SUMO's own Python clients on the same decision loop.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use super::BenchOptions;
use super::decisions::Timing;
use crate::scenario::LoadedScenario;
use crate::sumo::binary;

/// Raw SUMO: `n` simulated seconds after the warm-up with no client, as the difference of
/// two runs so that loading the network cancels out (each the fastest of three, to keep the
/// processes' start-up noise out of the difference).
pub(super) fn raw_sumo(scenario: &LoadedScenario, n: u64) -> anyhow::Result<Duration> {
    let sumo = binary::find("sumo")?;
    let args = scenario.sumo_args(1);
    let warmup = scenario.scenario.traffic.warmup_s;
    let run = |end: f64| -> anyhow::Result<Duration> {
        let started = Instant::now();
        let status = Command::new(&sumo)
            .args(args.to_args())
            .args(["--end", &end.to_string()])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()?;
        anyhow::ensure!(status.success(), "sumo failed ({status})");
        Ok(started.elapsed())
    };
    let fastest = |end: f64| -> anyhow::Result<Duration> {
        Ok((0..3)
            .map(|_| run(end))
            .collect::<anyhow::Result<Vec<_>>>()?
            .into_iter()
            .min()
            .unwrap_or_default())
    };
    Ok(fastest(warmup + n as f64)?.saturating_sub(fastest(warmup)?))
}

/// How much faster `members` raw SUMO runs go at once (each started from a thread pinned to
/// a CPU of its own) than one alone: the machine's own ceiling for vectors of simulations
/// (shared caches, memory bandwidth, and virtual CPUs that share a core all show here).
pub(super) fn parallel_ceiling(
    scenario: &LoadedScenario,
    members: usize,
    n: u64,
) -> anyhow::Result<f64> {
    let sumo = binary::find("sumo")?;
    let args = scenario.sumo_args(1).to_args();
    let end = (scenario.scenario.traffic.warmup_s + n.max(300) as f64).to_string();
    let cores = crate::exec::cpu::cpu_count();
    let runs = |k: usize| -> anyhow::Result<Duration> {
        let started = Instant::now();
        std::thread::scope(|scope| {
            let handles: Vec<_> = (0..k)
                .map(|i| {
                    let (sumo, args, end) = (&sumo, &args, &end);
                    scope.spawn(move || -> anyhow::Result<()> {
                        let _ = crate::exec::cpu::pin_current_thread(i % cores);
                        let status = Command::new(sumo)
                            .args(args)
                            .args(["--end", end])
                            .stdout(Stdio::null())
                            .stderr(Stdio::null())
                            .status()?;
                        anyhow::ensure!(status.success(), "sumo failed ({status})");
                        Ok(())
                    })
                })
                .collect();
            handles.into_iter().try_for_each(|h| {
                h.join().map_err(|_| anyhow::anyhow!("a SUMO run's thread panicked"))?
            })
        })?;
        Ok(started.elapsed())
    };
    let (alone, together) = (runs(1)?, runs(members)?);
    Ok(members as f64 * alone.as_secs_f64() / together.as_secs_f64())
}

/// The command line of a reference decision loop (`scripts/reference/`), written into `dir`:
/// the environment's SUMO arguments in a file, then the episodes' seeds and the ego's start.
fn reference_loop_args(
    scenario: &LoadedScenario,
    n: u64,
    dir: &Path,
) -> anyhow::Result<Vec<String>> {
    let args_file = dir.join("sumo-args.txt");
    // The environment's own SUMO arguments (the ego's SSM device included); the loop sets
    // each episode's seed.
    std::fs::write(&args_file, crate::env::episode_args(scenario, 0).to_args().join("\n"))?;
    let s = &scenario.scenario;
    // The same episodes as cosim's loop: its seeds 1, 2, ... as SUMO seeds (enough for the
    // shortest episodes).
    let seeds: Vec<String> =
        (1..=n + 1).map(|seed| crate::env::sumo_seed(seed).to_string()).collect();
    let start_speed =
        crate::env::action::Driver::new(&s.actions, s.ego.start_speed_mps).target_speed();
    Ok([
        args_file.to_string_lossy().into_owned(),
        n.to_string(),
        "--sumo-seeds".into(),
        seeds.join(","),
        "--route".into(),
        s.ego.route.join(","),
        "--depart-pos".into(),
        scenario.start_lane_pos_m.to_string(),
        "--depart-speed".into(),
        s.ego.start_speed_mps.to_string(),
        "--start-speed".into(),
        start_speed.to_string(),
        "--clearance".into(),
        crate::env::START_CLEARANCE_M.to_string(),
        "--step-length".into(),
        s.sumo.step_length_s.to_string(),
    ]
    .into())
}

/// The numbers a reference loop printed last: seconds in decisions, then (where it measured
/// them) SUMO's CPU seconds in them.
fn reference_timing(loop_name: &str, out: std::process::Output) -> anyhow::Result<Timing> {
    let text = super::reference_output(&format!("the {loop_name} reference loop"), out)?;
    let last = text.lines().last().unwrap_or_default();
    let mut numbers = last.split_whitespace().map(str::parse::<f64>);
    let wall = numbers
        .next()
        .ok_or_else(|| anyhow::anyhow!("the {loop_name} reference loop printed nothing"))??;
    let sumo_cpu = numbers.next().transpose()?.filter(|s| *s >= 0.0);
    Ok(Timing {
        wall: Duration::from_secs_f64(wall),
        sumo_cpu: sumo_cpu.map(Duration::from_secs_f64),
    })
}

/// SUMO's Python client (`traci`, or `libsumo`) on the same decision loop, with the
/// times it measured itself (with `traci`, the SUMO process's CPU time too).
pub(super) fn python_decisions(
    options: &BenchOptions,
    scenario: &LoadedScenario,
    n: u64,
    libsumo: bool,
) -> anyhow::Result<Timing> {
    let dir = tempfile::tempdir()?;
    let sumo = binary::find("sumo")?;
    let home = sumo.parent().and_then(Path::parent).map(Path::to_path_buf).unwrap_or_default();
    let mut command = Command::new(options.repo.join(".venv/bin/python"));
    command
        .arg(options.repo.join("scripts/reference/traci_decision_loop.py"))
        .args(reference_loop_args(scenario, n, dir.path())?);
    if libsumo {
        command.arg("--libsumo");
    }
    let out = command.env("SUMO_HOME", home).stderr(Stdio::null()).output()?;
    reference_timing("Python", out)
}

/// The C++ reference loop (`scripts/reference/decision_loop.cpp`, on SUMO's C++ library),
/// compiled into `build_dir` with the system's C++ compiler once per bench run.
pub(super) struct CppReference {
    program: PathBuf,
}

impl CppReference {
    pub(super) fn build(options: &BenchOptions, build_dir: &Path) -> anyhow::Result<CppReference> {
        let home = crate::backend::native::sumo_library_home().ok_or_else(|| {
            anyhow::anyhow!("no SUMO C++ library (include/libsumo, lib64/libsumocpp.so) found")
        })?;
        let (include, lib) = (home.join("include"), home.join("lib64"));
        let program = build_dir.join("decision_loop");
        let compiler = std::env::var("CXX").unwrap_or_else(|_| "c++".to_owned());
        let out = Command::new(&compiler)
            .args(["-O2", "-std=c++17", "-o"])
            .arg(&program)
            .arg(options.repo.join("scripts/reference/decision_loop.cpp"))
            .arg(format!("-I{}", include.display()))
            .arg(format!("-L{}", lib.display()))
            .arg("-lsumocpp")
            .arg(format!("-Wl,-rpath,{}", lib.display()))
            .output()
            .map_err(|e| anyhow::anyhow!("cannot run the C++ compiler {compiler}: {e}"))?;
        anyhow::ensure!(
            out.status.success(),
            "{compiler} failed on the C++ reference loop: {}",
            String::from_utf8_lossy(&out.stderr).lines().next().unwrap_or_default()
        );
        Ok(CppReference { program })
    }

    pub(super) fn decisions(&self, scenario: &LoadedScenario, n: u64) -> anyhow::Result<Timing> {
        let dir = tempfile::tempdir()?;
        let out = Command::new(&self.program)
            .args(reference_loop_args(scenario, n, dir.path())?)
            .stderr(Stdio::piped())
            .output()?;
        reference_timing("C++", out)
    }
}
