//! `cosim bench`: every speed figure of the project measured side by side in one run, each a
//! few times (median and spread), on the same machine: raw SUMO (the floor), the two backends,
//! SUMO's own Python clients on the same decision loop, vectors of simulations, the learners'
//! updates and the whole training loop.
//!
//! A decision everywhere is the environment's: the ego's speed command, an advance of 1 s
//! (10 SUMO steps at 0.1 s) with the step's events, and the ego's surroundings (a context
//! subscription made after the advance for that moment alone), on the scenario's demand after
//! its warm-up. `--only` picks groups of figures ([`GROUPS`]).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};
use serde::Serialize;
use tch::{Device, Kind, Tensor};

use crate::agent::actor_critic::{OnPolicy, OnPolicyConfig};
use crate::agent::dqn::{Dqn, DqnConfig, QNetKind};
use crate::agent::{AgentConfig, Algo};
use crate::backend::libsumo::LibsumoBackend;
use crate::backend::traci::TraciBackend;
use crate::backend::vector::VecBackend;
use crate::backend::{Backend, BackendKind, Control};
use crate::env::observation::Observation;
use crate::env::{EnvError, JunctionEnv, Player};
use crate::pool::Pool;
use crate::scenario::LoadedScenario;
use crate::sumo::{SumoArgs, binary};
use crate::traci::ConnectOptions;

const DECISIONS_PER_EPISODE: u64 = 13;
/// highway-env's intersection-v0, stepped alone on this kind of machine (the figure).
const HIGHWAY_ENV_DECISIONS_PER_S: f64 = 25.0;
const SPEEDS: [f64; 3] = [0.0, 4.5, 9.0];

/// One figure: the value of each repetition, their median and spread.
#[derive(Debug, Clone, Serialize)]
pub struct Figure {
    pub name: String,
    pub unit: String,
    pub samples: Vec<f64>,
    pub median: f64,
    pub min: f64,
    pub max: f64,
    /// A short note: what it is compared with.
    pub note: String,
}

impl Figure {
    fn new(name: &str, unit: &str, mut samples: Vec<f64>) -> Figure {
        samples.sort_by(f64::total_cmp);
        let median = samples.get(samples.len() / 2).copied().unwrap_or(f64::NAN);
        Figure {
            name: name.into(),
            unit: unit.into(),
            min: samples.first().copied().unwrap_or(f64::NAN),
            max: samples.last().copied().unwrap_or(f64::NAN),
            median,
            samples,
            note: String::new(),
        }
    }
}

/// What the run was measured on.
#[derive(Debug, Clone, Serialize)]
pub struct Machine {
    pub cpus: usize,
    pub cpu_model: String,
    pub kernel: String,
    pub cosim_version: String,
    pub sumo_version: String,
}

#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    pub machine: Machine,
    pub scenario: String,
    pub figures: Vec<Figure>,
}

pub struct BenchOptions {
    /// The groups to measure ([`GROUPS`]); all when empty.
    pub only: Vec<String>,
    /// Decisions per repetition.
    pub decisions: u64,
    pub repeats: usize,
    /// Training episodes for the whole-loop figures.
    pub train_episodes: u64,
    /// The cosim binary (for worker processes and training runs).
    pub program: PathBuf,
    pub repo: PathBuf,
}

/// The groups of figures, in the order they are measured (`--only` takes these names).
pub const GROUPS: [&str; 7] = ["raw", "backends", "python", "env", "vector", "learners", "train"];

impl BenchOptions {
    fn wants(&self, group: &str) -> bool {
        self.only.is_empty() || self.only.iter().any(|g| g == group)
    }
}

fn machine() -> Machine {
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    Machine {
        cpus: crate::sumo::process::cpu_count(),
        cpu_model: cpuinfo.lines().find_map(|l| l.strip_prefix("model name")).map(|l| l.trim_start_matches([' ', '\t', ':']).to_owned()).unwrap_or_default(),
        kernel: std::fs::read_to_string("/proc/sys/kernel/osrelease").unwrap_or_default().trim().to_owned(),
        cosim_version: env!("CARGO_PKG_VERSION").into(),
        sumo_version: binary::find("sumo").and_then(|p| binary::version(&p)).unwrap_or_else(|_| "unknown".into()),
    }
}

/// The scenario's ego, to insert.
fn scenario_ego(scenario: &LoadedScenario) -> Control {
    let s = &scenario.scenario;
    Control::AddVehicle {
        id: "ego".into(),
        route: s.ego.route.clone(),
        vtype: s.ego.vtype.clone(),
        depart_lane: "first".into(),
        depart_pos: scenario.start_lane_pos_m,
        depart_speed: s.ego.start_speed_mps,
    }
}

/// The untimed start of an episode: load, warm up, insert and watch the ego.
fn start_episode<B: Backend + ?Sized>(backend: &mut B, scenario: &LoadedScenario, seed: u64) -> anyhow::Result<f64> {
    let s = &scenario.scenario;
    backend.load(&SumoArgs::for_scenario(scenario, seed)?)?;
    backend.step(s.traffic.warmup_s)?;
    backend.apply(&[scenario_ego(scenario)])?;
    let t = backend.step(s.traffic.warmup_s + s.sumo.step_length_s)?.time;
    backend.watch("ego", s.observation.perception_radius_m)?;
    Ok(t)
}

/// Time spent in decisions: in all, and (where it can be read) by the SUMO process itself,
/// so that what a client adds is the difference.
#[derive(Debug, Clone, Copy, Default)]
struct Timing {
    wall: Duration,
    sumo_cpu: Option<Duration>,
}

impl Timing {
    /// Microseconds per decision: in all, and of the client alone (in all less SUMO's CPU).
    fn per_decision_us(self, n: u64) -> (f64, Option<f64>) {
        let us = |d: Duration| d.as_secs_f64() * 1e6 / n as f64;
        (us(self.wall), self.sumo_cpu.map(|cpu| us(self.wall.saturating_sub(cpu))))
    }
}

/// `n` decisions on one backend (episode starts are not timed); `sumo_cpu` reads the CPU
/// time of the backend's SUMO process, where it has one.
fn backend_decisions<B: Backend + ?Sized>(
    backend: &mut B,
    scenario: &LoadedScenario,
    n: u64,
    sumo_cpu: impl Fn(&mut B) -> Option<Duration>,
) -> anyhow::Result<Timing> {
    let (mut timing, mut done, mut seed) = (Timing::default(), 0, 1);
    while done < n {
        let mut now = start_episode(backend, scenario, seed)?;
        seed += 1;
        for k in 0..DECISIONS_PER_EPISODE.min(n - done) {
            let cpu_before = sumo_cpu(backend);
            let started = Instant::now();
            backend.apply(&[Control::SetSpeed { id: "ego".into(), speed: SPEEDS[k as usize % 3] }])?;
            now += 1.0;
            let report = backend.step(now)?;
            timing.wall += started.elapsed();
            timing.sumo_cpu = match (timing.sumo_cpu.or(Some(Duration::ZERO)), cpu_before, sumo_cpu(backend)) {
                (Some(total), Some(before), Some(after)) => Some(total + after.saturating_sub(before)),
                _ => None,
            };
            done += 1;
            if report.watched.is_empty() {
                break;
            }
        }
    }
    Ok(timing)
}

/// Seconds for `rounds` decisions of every member of `vec` at once.
fn vector_decisions(vec: &mut VecBackend, scenario: &LoadedScenario, rounds: u64) -> anyhow::Result<Duration> {
    let s = &scenario.scenario;
    let n = vec.len();
    let (mut timed, mut done, mut seed) = (Duration::ZERO, 0, 1);
    while done < rounds {
        let all = (0..n as u64).map(|i| SumoArgs::for_scenario(scenario, seed + i)).collect::<Result<Vec<_>, _>>()?;
        seed += n as u64;
        vec.load_all(&all).into_iter().collect::<Result<Vec<_>, _>>()?;
        vec.step_all(vec![(Vec::new(), s.traffic.warmup_s); n]).into_iter().collect::<Result<Vec<_>, _>>()?;
        let start = s.traffic.warmup_s + s.sumo.step_length_s;
        vec.step_all(vec![(vec![scenario_ego(scenario)], start); n]).into_iter().collect::<Result<Vec<_>, _>>()?;
        vec.watch_all("ego", s.observation.perception_radius_m).into_iter().collect::<Result<Vec<_>, _>>()?;
        let mut now = start;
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
    Ok(timed)
}

/// Decisions per second of a vector of environments stepped in step, as A2C and PPO step
/// them: `rounds` rounds of a random action for every member at once, a member whose
/// episode ended starting its next one (member `i` of `n` plays seeds `i`, `i + n`, …, each
/// prefetched) in the same round. `seed` is the next round of seeds.
fn vector_rate(pool: &mut Pool<JunctionEnv>, rounds: u64, actions: usize, rng: &mut rand_chacha::ChaCha8Rng, seed: &mut u64) -> anyhow::Result<f64> {
    let n = pool.len() as u64;
    // Member i's next episode (its seed), and whether it is to start it this round.
    let mut seeds: Vec<u64> = (0..n).map(|i| *seed + i).collect();
    let mut over = vec![true; n as usize];
    let started = Instant::now();
    for _ in 0..rounds {
        let jobs = seeds
            .iter_mut()
            .zip(&over)
            .map(|(next, &start)| {
                let action = rng.random_range(0..actions);
                let seed = *next;
                if start {
                    *next += n;
                }
                Some(Box::new(move |env: &mut JunctionEnv| -> Result<bool, EnvError> {
                    if start {
                        env.reset(seed)?;
                        env.prefetch(seed + n);
                    }
                    let step = env.step(action)?;
                    Ok(step.terminated || step.truncated)
                }) as Box<dyn FnOnce(&mut JunctionEnv) -> Result<bool, EnvError> + Send>)
            })
            .collect();
        for (i, answer) in pool.call(jobs).into_iter().enumerate() {
            over[i] = answer.expect("a job for every member")??;
        }
    }
    // The next repetition starts where this one ended.
    *seed = seeds.iter().copied().max().unwrap_or(*seed) + 1;
    Ok((rounds * n) as f64 / started.elapsed().as_secs_f64())
}

/// Raw SUMO: `n` simulated seconds after the warm-up with no client, as the difference of
/// two runs so that loading the network cancels out (each the fastest of three, to keep the
/// processes' start-up noise out of the difference).
fn raw_sumo(scenario: &LoadedScenario, n: u64) -> anyhow::Result<Duration> {
    let sumo = binary::find("sumo")?;
    let args = SumoArgs::for_scenario(scenario, 1)?;
    let warmup = scenario.scenario.traffic.warmup_s;
    let run = |end: f64| -> anyhow::Result<Duration> {
        let started = Instant::now();
        let status = Command::new(&sumo).args(args.to_args()).args(["--end", &end.to_string()]).stdout(Stdio::null()).stderr(Stdio::null()).status()?;
        anyhow::ensure!(status.success(), "sumo failed ({status})");
        Ok(started.elapsed())
    };
    let fastest = |end: f64| -> anyhow::Result<Duration> { Ok((0..3).map(|_| run(end)).collect::<anyhow::Result<Vec<_>>>()?.into_iter().min().unwrap_or_default()) };
    Ok(fastest(warmup + n as f64)?.saturating_sub(fastest(warmup)?))
}

/// How much faster `members` raw SUMO runs go at once (each started from a thread pinned to
/// a CPU of its own) than one alone: the machine's own ceiling for vectors of simulations
/// (shared caches, memory bandwidth, and virtual CPUs that share a core all show here).
fn parallel_ceiling(scenario: &LoadedScenario, members: usize, n: u64) -> anyhow::Result<f64> {
    let sumo = binary::find("sumo")?;
    let args = SumoArgs::for_scenario(scenario, 1)?.to_args();
    let end = (scenario.scenario.traffic.warmup_s + n.max(300) as f64).to_string();
    let cores = crate::sumo::process::cpu_count();
    let runs = |k: usize| -> anyhow::Result<Duration> {
        let started = Instant::now();
        std::thread::scope(|scope| {
            let handles: Vec<_> = (0..k)
                .map(|i| {
                    let (sumo, args, end) = (&sumo, &args, &end);
                    scope.spawn(move || -> anyhow::Result<()> {
                        let _ = crate::sumo::process::pin_current_thread(i % cores);
                        let status = Command::new(sumo).args(args).args(["--end", end]).stdout(Stdio::null()).stderr(Stdio::null()).status()?;
                        anyhow::ensure!(status.success(), "sumo failed ({status})");
                        Ok(())
                    })
                })
                .collect();
            handles.into_iter().try_for_each(|h| h.join().map_err(|_| anyhow::anyhow!("a SUMO run's thread panicked"))?)
        })?;
        Ok(started.elapsed())
    };
    let (alone, together) = (runs(1)?, runs(members)?);
    Ok(members as f64 * alone.as_secs_f64() / together.as_secs_f64())
}

/// SUMO's Python client (`traci`, or `libsumo`) on the same decision loop, with the
/// times it measured itself (with `traci`, the SUMO process's CPU time too).
fn python_decisions(options: &BenchOptions, scenario: &LoadedScenario, n: u64, libsumo: bool) -> anyhow::Result<Timing> {
    let dir = tempfile::tempdir()?;
    let args_file = dir.path().join("sumo-args.txt");
    std::fs::write(&args_file, SumoArgs::for_scenario(scenario, 1)?.to_args().join("\n"))?;
    let sumo = binary::find("sumo")?;
    let home = sumo.parent().and_then(Path::parent).map(Path::to_path_buf).unwrap_or_default();
    let mut command = Command::new(options.repo.join(".venv/bin/python"));
    command.arg(options.repo.join("scripts/reference/traci_decision_loop.py")).arg(&args_file).arg(n.to_string());
    if libsumo {
        command.arg("--libsumo");
    }
    let out = command.env("SUMO_HOME", home).stderr(Stdio::null()).output()?;
    anyhow::ensure!(out.status.success(), "the Python reference loop failed ({})", out.status);
    let text = String::from_utf8_lossy(&out.stdout);
    let last = text.lines().last().unwrap_or_default();
    let mut numbers = last.split_whitespace().map(str::parse::<f64>);
    let wall = numbers.next().ok_or_else(|| anyhow::anyhow!("the Python reference loop printed nothing"))??;
    let sumo_cpu = numbers.next().transpose()?.filter(|s| *s >= 0.0);
    Ok(Timing { wall: Duration::from_secs_f64(wall), sumo_cpu: sumo_cpu.map(Duration::from_secs_f64) })
}

fn repeat<T>(options: &BenchOptions, mut f: impl FnMut() -> anyhow::Result<T>) -> anyhow::Result<Vec<T>> {
    (0..options.repeats.max(1)).map(|_| f()).collect()
}

fn per_decision_us(d: Duration, n: u64) -> f64 {
    d.as_secs_f64() * 1e6 / n as f64
}

/// A decision loop's figures: `name` (µs per decision in all) and, where SUMO's CPU time was
/// read, `name_client` (what the client added: in all less SUMO's CPU time).
fn decision_figures(name: &str, timings: &[Timing], n: u64) -> Vec<Figure> {
    let (all, client): (Vec<f64>, Vec<Option<f64>>) = timings.iter().map(|t| t.per_decision_us(n)).unzip();
    let mut figures = vec![Figure::new(name, "µs/decision", all)];
    if let Some(client) = client.into_iter().collect::<Option<Vec<f64>>>() {
        figures.push(Figure::new(&format!("{name}_client"), "µs/decision (less SUMO's CPU)", client));
    }
    figures
}

/// Every figure, in order, with progress on `progress`.
pub fn run(scenario: &LoadedScenario, options: &BenchOptions, progress: &dyn Fn(&str)) -> anyhow::Result<BenchReport> {
    tch::set_num_threads(1);
    let n = options.decisions;
    let mut figures = Vec::new();
    let name = scenario.scenario.name.clone();

    if options.wants("raw") {
        progress("raw SUMO");
        // Long enough that the run-to-run noise of process start-up stays small beside it.
        let raw_n = n.max(300);
        figures.push(Figure::new("raw_sumo", "µs/decision", repeat(options, || Ok(per_decision_us(raw_sumo(scenario, raw_n)?, raw_n)))?));
    }
    if options.wants("backends") {
        progress("traci backend");
        let mut traci = TraciBackend::new(ConnectOptions::co_located())?;
        let timings = repeat(options, || backend_decisions(&mut traci, scenario, n, TraciBackend::sumo_cpu_time))?;
        figures.extend(decision_figures("traci_backend", &timings, n));
        traci.close()?;
        progress("libsumo backend");
        let mut libsumo = LibsumoBackend::new()?;
        let timings = repeat(options, || backend_decisions(&mut libsumo, scenario, n, |_| None))?;
        figures.extend(decision_figures("libsumo_backend", &timings, n));
        libsumo.close()?;
    }
    if options.wants("python") {
        for (label, lib) in [("python_traci", false), ("python_libsumo", true)] {
            progress(label);
            let timings = repeat(options, || python_decisions(options, scenario, n, lib))?;
            figures.extend(decision_figures(label, &timings, n));
        }
    }
    compare_decisions(&mut figures);
    for kind in [BackendKind::Traci, BackendKind::Libsumo].into_iter().filter(|_| options.wants("env")) {
        for prefetch in [false, true] {
            progress(&format!("env loop {kind:?}{}", if prefetch { " with prefetch" } else { "" }));
            let name = format!("env_loop_{}{}", kind_name(kind), if prefetch { "_prefetch" } else { "" });
            let mut env = match prefetch {
                true => JunctionEnv::prefetching(scenario.clone(), kind, &options.program)?,
                false => JunctionEnv::new(scenario.clone(), kind.open()?),
            };
            let mut seed = 0;
            let mut fig = Figure::new(&name, "decisions/s (resets included)", repeat(options, || env_rate(&mut env, n, &mut seed))?);
            fig.note = format!("{:.0} × highway-env's intersection (≈{HIGHWAY_ENV_DECISIONS_PER_S} decisions/s)", fig.median / HIGHWAY_ENV_DECISIONS_PER_S);
            figures.push(fig);
            env.close()?;
        }
    }

    if options.wants("vector") {
        for members in 2..=options_vector_sizes() {
            progress(&format!("the machine's ceiling N={members}"));
            let mut fig = Figure::new(&format!("vector_ceiling_n{members}"), "× one raw SUMO", repeat(options, || parallel_ceiling(scenario, members, n))?);
            fig.note = format!("{members} raw SUMO runs at once, one a CPU: the most any vector of {members} can scale");
            figures.push(fig);
        }
    }
    for kind in [BackendKind::Traci, BackendKind::Libsumo].into_iter().filter(|_| options.wants("vector")) {
        figures.extend(scaling(&format!("vector_steps_{}", kind_name(kind)), "decisions/s (in step, no resets)", |members| {
            progress(&format!("vector of simulations {kind:?} N={members}"));
            let mut vec = VecBackend::new(kind, members, &options.program);
            repeat(options, || Ok((n * members as u64) as f64 / vector_decisions(&mut vec, scenario, n)?.as_secs_f64()))
        })?);
    }
    for kind in [BackendKind::Traci, BackendKind::Libsumo].into_iter().filter(|_| options.wants("vector")) {
        let actions = scenario.scenario.actions.set.len();
        figures.extend(scaling(&format!("vector_{}", kind_name(kind)), "decisions/s (in step, resets prefetched)", |members| {
            progress(&format!("vector of environments {kind:?} N={members}"));
            let mut pool = JunctionEnv::pool(scenario, kind, members, &options.program)?;
            let (mut rng, mut seed) = (rand_chacha::ChaCha8Rng::seed_from_u64(members as u64), 0);
            // Untimed: the processes start and the first starts are prepared.
            vector_rate(&mut pool, 30, actions, &mut rng, &mut seed)?;
            repeat(options, || vector_rate(&mut pool, n, actions, &mut rng, &mut seed))
        })?);
    }
    if options.wants("learners") {
        progress("learners");
        learners(scenario, options, &mut figures)?;
    }
    for algo in [Algo::Dqn, Algo::AttnDqn].into_iter().filter(|_| options.wants("train")) {
        progress(&format!("training loop {}", algo.name()));
        figures.push(Figure::new(&format!("train_loop_{}", algo.name()), "env steps/s (traci backend)", repeat(options, || train_rate(scenario, options, algo))?));
    }
    Ok(BenchReport { machine: machine(), scenario: name, figures })
}

/// The decision figures' notes: each against raw SUMO; the Python clients' overhead above raw
/// SUMO against cosim's; and the Python client's own time against cosim's client's.
fn compare_decisions(figures: &mut [Figure]) {
    let find = |figures: &[Figure], name: &str| figures.iter().find(|f| f.name == name).map(|f| f.median);
    let floor = find(figures, "raw_sumo");
    let cosim_of = |python: &str| match python {
        "python_traci" => Some("traci_backend"),
        "python_traci_client" => Some("traci_backend_client"),
        "python_libsumo" => Some("libsumo_backend"),
        _ => None,
    };
    let cosim: Vec<Option<(&str, f64)>> = figures.iter().map(|f| cosim_of(&f.name).and_then(|name| Some((name, find(figures, name)?)))).collect();
    for (f, cosim) in figures.iter_mut().zip(cosim) {
        let client = f.name.ends_with("_client");
        let mut notes = Vec::new();
        if let (Some(floor), false, true) = (floor, client, f.name != "raw_sumo") {
            notes.push(format!("{:.2} × raw SUMO", f.median / floor));
        }
        match (cosim, floor) {
            (Some((name, us)), _) if client => notes.push(format!("{:.1} × {name}", f.median / us.max(1e-3))),
            (Some((name, us)), Some(floor)) => {
                let overhead = |us: f64| (us - floor).max(1e-3);
                notes.push(format!("overhead above raw {:.1} × {name}'s", overhead(f.median) / overhead(us)));
            }
            _ => {}
        }
        f.note = notes.join("; ");
    }
}

/// One DQN gradient step (MLP and attention) and one PPO rollout with its update.
fn learners(scenario: &LoadedScenario, options: &BenchOptions, figures: &mut Vec<Figure>) -> anyhow::Result<()> {
    let n = options.decisions;
    let shape = [scenario.scenario.observation.vehicles as i64, scenario.scenario.observation.features.len() as i64];
    let actions = scenario.scenario.actions.set.len() as i64;
    for (label, kind) in [("dqn_step_mlp", QNetKind::Mlp), ("dqn_step_attention", QNetKind::Attention)] {
        let mut dqn = Dqn::new(kind, DqnConfig::default(), shape, actions, 0)?;
        let obs = || Tensor::rand(shape, (Kind::Float, Device::Cpu));
        for _ in 0..dqn.config.batch_size {
            dqn.observe(&obs(), 0, 0.0, &obs(), false);
        }
        let (s, s2) = (obs(), obs());
        let steps = (n / 4).max(8);
        figures.push(Figure::new(label, "µs/gradient step (batch 64)", repeat(options, || {
            let started = Instant::now();
            for _ in 0..steps {
                dqn.observe(&s, 1, 0.5, &s2, false);
            }
            Ok(started.elapsed().as_secs_f64() * 1e6 / steps as f64)
        })?));
    }
    let config = OnPolicyConfig::ppo();
    let (envs, n_steps) = (config.envs, config.n_steps);
    let mut ppo = OnPolicy::new(config, shape, actions, 1_000_000, 0)?;
    let batch = Tensor::rand([envs as i64, shape[0], shape[1]], (Kind::Float, Device::Cpu));
    let finals: Vec<Option<Tensor>> = (0..envs).map(|_| None).collect();
    let (rewards, flags) = (vec![0.1; envs], vec![false; envs]);
    figures.push(Figure::new("ppo_rollout_and_update", "ms/rollout (4 × 128 steps)", repeat(options, || {
        let started = Instant::now();
        for _ in 0..n_steps {
            ppo.act(&batch, true);
            ppo.observe(&rewards, &flags, &flags, &batch, &finals);
        }
        Ok(started.elapsed().as_secs_f64() * 1e3)
    })?));
    Ok(())
}

/// A uniformly random player.
struct RandomPlayer {
    actions: usize,
    rng: rand_chacha::ChaCha8Rng,
}

impl Player for RandomPlayer {
    fn choose(&mut self, _obs: &Observation) -> usize {
        self.rng.random_range(0..self.actions)
    }
}

/// Decisions per second of the environment itself, as highway-env's figure is measured:
/// whole episodes of a random player, resets included, until `n` decisions (seeds from
/// `seed` on).
fn env_rate(env: &mut JunctionEnv, n: u64, seed: &mut u64) -> anyhow::Result<f64> {
    let actions = env.scenario().scenario.actions.set.len();
    let mut player = RandomPlayer { actions, rng: rand_chacha::ChaCha8Rng::seed_from_u64(*seed) };
    let (started, mut decisions) = (Instant::now(), 0);
    while decisions < n {
        env.play_then(*seed, Some(*seed + 1), &mut player)?;
        *seed += 1;
        decisions += u64::from(env.summary().map_or(0, |s| s.steps));
    }
    Ok(decisions as f64 / started.elapsed().as_secs_f64())
}

fn kind_name(kind: BackendKind) -> String {
    format!("{kind:?}").to_lowercase()
}

/// Figures `{prefix}_n{N}` for vectors of N = 1, 2, … members (`measure(N)` makes one and
/// measures it), each with its ratio to N = 1.
fn scaling(prefix: &str, unit: &str, mut measure: impl FnMut(usize) -> anyhow::Result<Vec<f64>>) -> anyhow::Result<Vec<Figure>> {
    let mut figures: Vec<Figure> = Vec::new();
    for members in 1..=options_vector_sizes() {
        let mut fig = Figure::new(&format!("{prefix}_n{members}"), unit, measure(members)?);
        let first = figures.first().map_or(fig.median, |f| f.median);
        fig.note = format!("{:.2} × N=1", fig.median / first);
        figures.push(fig);
    }
    Ok(figures)
}

fn options_vector_sizes() -> usize {
    crate::sumo::process::cpu_count().clamp(2, 4)
}

/// Environment steps per second of `cosim train` itself over a few episodes (libsumo).
fn train_rate(scenario: &LoadedScenario, options: &BenchOptions, algo: Algo) -> anyhow::Result<f64> {
    use crate::train::{RunConfig, TrainConfig, Trainer};
    let dir = tempfile::tempdir()?;
    let run = RunConfig { algo, episodes: options.train_episodes, seed: 1, backend: BackendKind::Traci, checkpoint_every: u64::MAX };
    let mut trainer = Trainer::create(scenario.clone(), TrainConfig { run, agent: AgentConfig::default() }, dir.path(), &options.program)?;
    let started = Instant::now();
    trainer.run()?;
    let steps: u64 = trainer.records().iter().map(|r| u64::from(r.summary.steps)).sum();
    Ok(steps as f64 / started.elapsed().as_secs_f64())
}

/// The figures as a table.
pub fn table(report: &BenchReport) -> String {
    let mut out = format!(
        "cosim bench on {} ({} CPUs, {}; SUMO {})\n{:<28} {:>12} {:>12} {:>12}  {:<28} {}\n",
        report.scenario, report.machine.cpus, report.machine.cpu_model, report.machine.sumo_version, "figure", "median", "min", "max", "unit", "compared"
    );
    for f in &report.figures {
        out += &format!("{:<28} {:>12.1} {:>12.1} {:>12.1}  {:<28} {}\n", f.name, f.median, f.min, f.max, f.unit, f.note);
    }
    out
}
