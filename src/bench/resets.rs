//! Episode starts timed by part, on each backend: loading the simulation with the episode's
//! seed, the warm-up, and the same traffic restored from a saved state instead (SUMO's
//! `loadState`, as XML and as gzip-compressed XML), and saving one. A state loaded into the
//! running simulation continues with the process's random draws where they stand; only a load
//! with the episode's seed followed by the state (`reset_reload_state`) continues the
//! same every time (tests/it/backends.rs), the start a pool of saved states can rest on; a
//! pool start (`reset_from_pool`) is that in one load: the simulation loaded with the episode's
//! seed, without the demand files (the state carries routes and flows), and the state.

use std::path::Path;
use std::time::{Duration, Instant};

use super::{BenchOptions, Figure, repeat};
use crate::backend::{Backend, BackendKind};
use crate::scenario::LoadedScenario;

/// Episodes per repetition.
const STARTS: u64 = 20;

/// The times of one repetition, each summed over its episodes.
#[derive(Default)]
struct Parts {
    load: Duration,
    warmup: Duration,
    save: Duration,
    from_xml: Duration,
    from_gz: Duration,
    from_reload: Duration,
    from_pool: Duration,
}

fn timed<T>(f: impl FnOnce() -> T) -> (T, Duration) {
    let started = Instant::now();
    let value = f();
    (value, started.elapsed())
}

fn measure(
    backend: &mut dyn Backend,
    scenario: &LoadedScenario,
    dir: &Path,
) -> anyhow::Result<Parts> {
    let mut parts = Parts::default();
    let warmup = scenario.scenario.traffic.warmup_s;
    let state = |seed: u64, ext: &str| dir.join(format!("{seed}.{ext}"));
    for seed in 1..=STARTS {
        let args = crate::env::episode_args(scenario, crate::env::sumo_seed(seed));
        let (loaded, load) = timed(|| backend.load(&args));
        loaded?;
        let (stepped, warm) = timed(|| backend.step(warmup));
        stepped?;
        let (saved, save) = timed(|| backend.save_state(&state(seed, "xml")));
        saved?;
        backend.save_state(&state(seed, "xml.gz"))?;
        (parts.load, parts.warmup, parts.save) =
            (parts.load + load, parts.warmup + warm, parts.save + save);
    }
    for seed in 1..=STARTS {
        for (ext, total) in [("xml", &mut parts.from_xml), ("xml.gz", &mut parts.from_gz)] {
            let (restored, took) = timed(|| backend.load_state(&state(seed, ext)));
            restored?;
            *total += took;
        }
        let args = crate::env::episode_args(scenario, crate::env::sumo_seed(seed + STARTS));
        let (reloaded, took) =
            timed(|| backend.load(&args).and_then(|()| backend.load_state(&state(seed, "xml"))));
        reloaded?;
        parts.from_reload += took;
    }
    for seed in 1..=STARTS {
        let args = crate::env::pool::start_args(
            scenario,
            crate::env::sumo_seed(seed + STARTS),
            &state(seed, "xml"),
        );
        // TraCI's SUMO loads after its reply: the first read of the traffic (as a start's
        // next call is) waits for it.
        let (started, took) = timed(|| backend.load(&args).and_then(|()| backend.vehicles()));
        started?;
        parts.from_pool += took;
    }
    Ok(parts)
}

/// The reset figures (ms per episode start) on `backend` of `kind`, `NAME_KIND` each, every
/// start from a state against the start from a load and warm-up.
pub(super) fn reset_figures(
    backend: &mut dyn Backend,
    kind: BackendKind,
    scenario: &LoadedScenario,
    options: &BenchOptions,
) -> anyhow::Result<Vec<Figure>> {
    let dir = tempfile::tempdir()?;
    let runs = repeat(options, || measure(backend, scenario, dir.path()))?;
    let figure = |name: &str, unit: &str, part: fn(&Parts) -> Duration| {
        let ms = runs.iter().map(|p| part(p).as_secs_f64() * 1e3 / STARTS as f64).collect();
        Figure::new(&format!("{name}_{}", kind.name()), unit, ms)
    };
    let from_load = figure("reset_from_load", "ms/start", |p| p.load + p.warmup);
    let mut figures = vec![
        figure("reset_load", "ms/start", |p| p.load),
        figure("reset_warmup", "ms/start", |p| p.warmup),
    ];
    for (name, part) in [
        ("reset_from_state_xml", (|p: &Parts| p.from_xml) as fn(&Parts) -> Duration),
        ("reset_from_state_xml_gz", |p: &Parts| p.from_gz),
        ("reset_reload_state", |p: &Parts| p.from_reload),
        ("reset_from_pool", |p: &Parts| p.from_pool),
    ] {
        let mut from_state = figure(name, "ms/start", part);
        from_state.note = format!("{:.2} × reset_from_load", from_state.median / from_load.median);
        figures.push(from_state);
    }
    figures.insert(2, from_load);
    figures.push(figure("save_state", "ms/state (XML)", |p| p.save));
    Ok(figures)
}

/// Whole-process `cosim eval` of the idle policy (200 episodes; 10 with `--quick`, and its
/// small pool) on the default backend from warm-up starts and from pool starts, in turn: episodes per second,
/// the pool's against the warm-up's. The pool is found (or built) first, unmeasured.
pub(super) fn eval_figures(
    scenario: &LoadedScenario,
    options: &BenchOptions,
) -> anyhow::Result<Vec<Figure>> {
    let episodes: u64 = if options.decisions < 100 { 10 } else { 200 };
    let dir = tempfile::tempdir()?;
    let run = |start: &str| -> anyhow::Result<f64> {
        let started = Instant::now();
        let out = std::process::Command::new(&options.program)
            .args(["-q", "eval", "--policy", "idle", "--episodes", &episodes.to_string()])
            .arg("--scenario")
            .arg(&scenario.path)
            .arg("--out")
            .arg(dir.path().join(start))
            .args(["--set", &format!("traffic.start={start}")])
            .arg(format!("--set=traffic.pool_size={}", options.pool_size))
            .output()?;
        anyhow::ensure!(
            out.status.success(),
            "cosim eval from {start} starts failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        Ok(episodes as f64 / started.elapsed().as_secs_f64())
    };
    run("pool")?;
    let pairs = repeat(options, || Ok((run("warmup")?, run("pool")?)))?;
    let unit = "episodes/s (whole process)";
    let warmup = Figure::new("eval_idle_warmup", unit, pairs.iter().map(|p| p.0).collect());
    let mut pool = Figure::new("eval_idle_pool", unit, pairs.iter().map(|p| p.1).collect());
    pool.note = format!("{:.2} × warm-up starts", pool.median / warmup.median);
    Ok(vec![warmup, pool])
}
