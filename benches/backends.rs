//! The backends' speed per decision on the intersection's demand, side by side in one run:
//! raw SUMO (the `sumo` binary with no client, per 10 steps), the TraCI backend and the
//! libsumo backend (ego controls, an advance of 1 s = 10 SUMO steps, the ego's surroundings
//! and the step's events); then N simulations at once (N = 1, 2) for each kind, as decisions
//! per second of the whole vector.
//!
//! `cargo bench --bench backends`; the summary printed last gives the ratios.

use std::path::PathBuf;
use std::process::{Command as Process, Stdio};
use std::time::{Duration, Instant};

use cosim::backend::libsumo::LibsumoBackend;
use cosim::backend::traci::TraciBackend;
use cosim::backend::vector::VecBackend;
use cosim::backend::{Backend, BackendKind, Control};
use cosim::scenario::Scenario;
use cosim::sumo::{SumoArgs, binary};
use cosim::traci::ConnectOptions;

const WARMUP_S: f64 = 30.0;
const DECISIONS_PER_EPISODE: u64 = 13;
const SPEEDS: [f64; 3] = [0.0, 4.5, 9.0];

fn args(seed: u64) -> SumoArgs {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let scenario = Scenario::load(&root.join("scenarios/intersection.toml"), &[]).expect("scenario");
    SumoArgs::for_scenario(&scenario, seed).expect("SUMO arguments")
}

fn ego() -> Control {
    Control::AddVehicle {
        id: "ego".into(),
        route: vec!["south_in".into(), "west_out".into()],
        vtype: "ego".into(),
        depart_lane: "best".into(),
        depart_pos: 140.0,
        depart_speed: 9.0,
    }
}

/// The untimed start of an episode: load, warm up, insert and watch the ego.
fn start_episode(backend: &mut dyn Backend, seed: u64) -> f64 {
    backend.load(&args(seed)).unwrap();
    backend.step(WARMUP_S).unwrap();
    backend.apply(&[ego()]).unwrap();
    let t = backend.step(WARMUP_S + 0.1).unwrap().time;
    backend.watch("ego", 180.0).unwrap();
    t
}

/// Seconds spent in `decisions` decisions on one backend (episode starts not timed).
fn decisions(backend: &mut dyn Backend, n: u64) -> Duration {
    let (mut timed, mut done, mut seed) = (Duration::ZERO, 0, 1);
    while done < n {
        let mut now = start_episode(backend, seed);
        seed += 1;
        for k in 0..DECISIONS_PER_EPISODE.min(n - done) {
            let started = Instant::now();
            backend.apply(&[Control::SetSpeed { id: "ego".into(), speed: SPEEDS[k as usize % 3] }]).unwrap();
            now += 1.0;
            let report = backend.step(now).unwrap();
            timed += started.elapsed();
            done += 1;
            if report.watched.is_empty() {
                break;
            }
        }
    }
    timed
}

/// Seconds for `rounds` decisions on every member of `vec` at once (episode starts not timed).
fn vector_decisions(vec: &mut VecBackend, rounds: u64) -> Duration {
    let n = vec.len();
    let (mut timed, mut done, mut seed) = (Duration::ZERO, 0, 1);
    while done < rounds {
        let all: Vec<_> = (0..n as u64).map(|i| args(seed + i)).collect();
        seed += n as u64;
        vec.load_all(&all).into_iter().for_each(|r| r.unwrap());
        vec.step_all(vec![(Vec::new(), WARMUP_S); n]).into_iter().for_each(|r| drop(r.unwrap()));
        vec.step_all(vec![(vec![ego()], WARMUP_S + 0.1); n]).into_iter().for_each(|r| drop(r.unwrap()));
        vec.watch_all("ego", 180.0).into_iter().for_each(|r| r.unwrap());
        let mut now = WARMUP_S + 0.1;
        for k in 0..DECISIONS_PER_EPISODE.min(rounds - done) {
            let controls = vec![Control::SetSpeed { id: "ego".into(), speed: SPEEDS[k as usize % 3] }];
            now += 1.0;
            let started = Instant::now();
            let reports = vec.step_all(vec![(controls, now); n]);
            timed += started.elapsed();
            done += 1;
            if reports.iter().any(|r| r.as_ref().map_or(true, |r| r.watched.is_empty())) {
                break;
            }
        }
    }
    timed
}

/// Raw SUMO: `n` simulated seconds after the warm-up with no client, as the difference of
/// two runs (loading cancels out).
fn raw_sumo(n: u64) -> Duration {
    let sumo = binary::find("sumo").unwrap();
    let run = |end: f64| {
        let started = Instant::now();
        let ok = Process::new(&sumo)
            .args(args(1).to_args())
            .args(["--end", &end.to_string()])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .unwrap()
            .success();
        assert!(ok);
        started.elapsed()
    };
    run(WARMUP_S + n as f64).saturating_sub(run(WARMUP_S))
}

fn median(mut runs: Vec<Duration>) -> Duration {
    runs.sort();
    runs[runs.len() / 2]
}

fn main() {
    let n = 650;
    let repeats = 5;
    let us = |d: Duration| d.as_secs_f64() * 1e6 / n as f64;
    let program = PathBuf::from(env!("CARGO_BIN_EXE_cosim"));

    let raw = median((0..repeats).map(|_| raw_sumo(n)).collect());
    let mut traci = TraciBackend::new(ConnectOptions::co_located()).unwrap();
    let traci_t = median((0..repeats).map(|_| decisions(&mut traci, n)).collect());
    traci.close().unwrap();
    let mut libsumo = LibsumoBackend::new().unwrap();
    let libsumo_t = median((0..repeats).map(|_| decisions(&mut libsumo, n)).collect());
    libsumo.close().unwrap();
    drop(libsumo);

    println!("per decision (10 SUMO steps at 0.1 s, intersection demand), median of {repeats} × {n} decisions");
    println!("  raw SUMO         {:>7.1} µs", us(raw));
    println!("  traci backend    {:>7.1} µs  {:.2} × raw", us(traci_t), us(traci_t) / us(raw));
    println!("  libsumo backend  {:>7.1} µs  {:.2} × raw", us(libsumo_t), us(libsumo_t) / us(raw));

    let cores = cosim::sumo::process::cpu_count();
    println!("vector of N simulations ({cores} cores): decisions per second of the whole vector");
    for kind in [BackendKind::Traci, BackendKind::Libsumo] {
        let mut rates = Vec::new();
        for members in 1..=cores.max(2) {
            let mut vec = VecBackend::new(kind, members, &program);
            let t = median((0..repeats).map(|_| vector_decisions(&mut vec, n)).collect());
            let rate = (n * members as u64) as f64 / t.as_secs_f64();
            rates.push(rate);
            println!("  {kind:?} N={members}: {rate:>8.0} decisions/s  ({:.2} × N=1)", rate / rates[0]);
        }
    }
}
