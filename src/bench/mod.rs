//! `cosim bench`: every speed figure of the project measured side by side in one run, each a
//! few times (median and spread), on the same machine: raw SUMO (the floor), the two backends,
//! SUMO's own Python clients on the same decision loop, vectors of simulations, the learners'
//! updates and the whole training loop.
//!
//! A decision everywhere is the environment's: the ego's speed command, an advance of 1 s
//! (10 SUMO steps at 0.1 s) with the step's events, and the ego's surroundings (a context
//! subscription made after the advance for that moment alone), on the scenario's demand after
//! its warm-up. `--only` picks groups of figures ([`GROUPS`]).

mod decisions;
mod env;
mod learners;
mod resets;
mod sumo;

use std::path::PathBuf;
use std::time::Duration;

use rand::SeedableRng;
use serde::Serialize;

use crate::agent::Algo;
use crate::backend::libsumo::LibsumoBackend;
use crate::backend::native::NativeBackend;
use crate::backend::traci::TraciBackend;
use crate::backend::vector::VecBackend;
use crate::backend::{Backend, BackendKind};
use crate::env::JunctionEnv;
use crate::env::pool::pool_of;
use crate::env::vector::VecEnv;
use crate::scenario::{LoadedScenario, TrafficStart};
use crate::traci::ConnectOptions;
use decisions::{Timing, backend_decisions, decision_scenario, vector_decisions};
use env::{env_rate, vector_rate};
use learners::{learners, train_rate};
use sumo::{CppReference, parallel_ceiling, python_decisions, raw_sumo};

pub(crate) const DECISIONS_PER_EPISODE: u64 = 13;
/// highway-env's intersection-v0, stepped alone on this kind of machine (the figure).
const HIGHWAY_ENV_DECISIONS_PER_S: f64 = 25.0;
pub(crate) const SPEEDS: [f64; 3] = [0.0, 4.5, 9.0];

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
    /// How many times faster than its reference measured in the same run (the reference's
    /// median over this one's), where it has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speedup: Option<f64>,
}

impl Figure {
    pub(crate) fn new(name: &str, unit: &str, mut samples: Vec<f64>) -> Figure {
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
            speedup: None,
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
    /// States in the pool of the pool-start figures, built before they are measured.
    pub pool_size: u32,
    /// The cosim binary (for worker processes and training runs).
    pub program: PathBuf,
    pub repo: PathBuf,
    /// A Python with PyTorch: the learners' figures are then compared with the same gradient
    /// steps in PyTorch eager (`scripts/reference/torch_dqn_step.py`).
    pub torch_python: Option<PathBuf>,
}

/// The groups of figures, in the order they are measured (`--only` takes these names).
pub const GROUPS: [&str; 10] =
    ["raw", "backends", "python", "resets", "env", "safety", "eval", "vector", "learners", "train"];

impl BenchOptions {
    fn wants(&self, group: &str) -> bool {
        self.only.is_empty() || self.only.iter().any(|g| g == group)
    }
}

fn machine() -> Machine {
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    Machine {
        cpus: crate::exec::cpu::cpu_count(),
        cpu_model: cpuinfo
            .lines()
            .find_map(|l| l.strip_prefix("model name"))
            .map(|l| l.trim_start_matches([' ', '\t', ':']).to_owned())
            .unwrap_or_default(),
        kernel: std::fs::read_to_string("/proc/sys/kernel/osrelease")
            .unwrap_or_default()
            .trim()
            .to_owned(),
        cosim_version: env!("CARGO_PKG_VERSION").into(),
        sumo_version: crate::sumo::binary::sumo_version(),
    }
}

pub(crate) fn repeat<T>(
    options: &BenchOptions,
    mut f: impl FnMut() -> anyhow::Result<T>,
) -> anyhow::Result<Vec<T>> {
    (0..options.repeats.max(1)).map(|_| f()).collect()
}

/// The standard output of a reference program that ran, or why it failed: its status and the
/// last line it wrote on stderr.
pub(crate) fn reference_output(what: &str, out: std::process::Output) -> anyhow::Result<String> {
    anyhow::ensure!(
        out.status.success(),
        "{what} failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr).lines().last().unwrap_or_default()
    );
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

fn per_decision_us(d: Duration, n: u64) -> f64 {
    d.as_secs_f64() * 1e6 / n as f64
}

/// A decision loop's figures: `name` (µs per decision in all) and, where SUMO's CPU time was
/// read, `name_client` (what the client added: in all less SUMO's CPU time).
fn decision_figures(name: &str, timings: &[Timing], n: u64) -> Vec<Figure> {
    let (all, client): (Vec<f64>, Vec<Option<f64>>) =
        timings.iter().map(|t| t.per_decision_us(n)).unzip();
    let mut figures = vec![Figure::new(name, "µs/decision", all)];
    if let Some(client) = client.into_iter().collect::<Option<Vec<f64>>>() {
        figures.push(Figure::new(
            &format!("{name}_client"),
            "µs/decision (less SUMO's CPU)",
            client,
        ));
    }
    figures
}

/// Every figure, in order, with progress on `progress`.
pub fn run(
    scenario: &LoadedScenario,
    options: &BenchOptions,
    progress: &dyn Fn(&str),
) -> anyhow::Result<BenchReport> {
    tch::set_num_threads(1);
    // The decision figures' episodes: the environment's start without the challenger, which
    // the Python reference loop does not insert, so that every loop times the same decisions.
    let plain = decision_scenario(scenario);
    let bench = Bench { scenario, plain: &plain, options, progress };
    type Group<'b> = fn(&Bench<'b>, &mut Vec<Figure>) -> anyhow::Result<()>;
    let groups: [(&str, Group<'_>); 10] = [
        ("raw", Bench::raw),
        ("backends", Bench::backends),
        ("python", Bench::python),
        ("resets", Bench::resets),
        ("env", Bench::env),
        ("safety", Bench::safety),
        ("eval", |b, figures| {
            (b.progress)("cosim eval from warm-up and pool starts");
            figures.extend(resets::eval_figures(b.scenario, b.options)?);
            Ok(())
        }),
        ("vector", Bench::vector),
        ("learners", |b, figures| {
            (b.progress)("learners");
            learners(b.scenario, b.options, figures)
        }),
        ("train", Bench::train),
    ];
    let mut figures = Vec::new();
    for (group, measure) in groups {
        if options.wants(group) {
            measure(&bench, &mut figures)?;
        }
        if group == "python" {
            compare_decisions(&mut figures);
        }
    }
    let name = scenario.scenario.name.clone();
    Ok(BenchReport { machine: machine(), scenario: name, figures })
}

/// What every group of figures measures on.
struct Bench<'a> {
    scenario: &'a LoadedScenario,
    /// The scenario of the decision figures (see [`decision_scenario`]).
    plain: &'a LoadedScenario,
    options: &'a BenchOptions,
    progress: &'a dyn Fn(&str),
}

impl Bench<'_> {
    fn raw(&self, figures: &mut Vec<Figure>) -> anyhow::Result<()> {
        (self.progress)("raw SUMO");
        // Long enough that the run-to-run noise of process start-up stays small beside it.
        let raw_n = self.options.decisions.max(300);
        let per_decision =
            repeat(self.options, || Ok(per_decision_us(raw_sumo(self.scenario, raw_n)?, raw_n)))?;
        figures.push(Figure::new("raw_sumo", "µs/decision", per_decision));
        Ok(())
    }

    fn backends(&self, figures: &mut Vec<Figure>) -> anyhow::Result<()> {
        let (n, options, plain) = (self.options.decisions, self.options, self.plain);
        (self.progress)("traci backend");
        // The client and the SUMO it starts share this thread's CPU.
        crate::exec::cpu::stay_on_current_cpu();
        let mut traci = TraciBackend::new(ConnectOptions::default())?;
        let timings = repeat(options, || {
            backend_decisions(&mut traci, plain, n, TraciBackend::sumo_cpu_time)
        })?;
        figures.extend(decision_figures("traci_backend", &timings, n));
        traci.close()?;
        (self.progress)("libsumo backend");
        let mut libsumo = LibsumoBackend::new()?;
        let timings = repeat(options, || backend_decisions(&mut libsumo, plain, n, |_| None))?;
        figures.extend(decision_figures("libsumo_backend", &timings, n));
        libsumo.close()?;
        (self.progress)("native backend");
        let mut native = NativeBackend::new()?;
        let timings = repeat(options, || backend_decisions(&mut native, plain, n, |_| None))?;
        figures.extend(decision_figures("native_backend", &timings, n));
        native.close()?;
        (self.progress)("C++ reference loop");
        let build_dir = tempfile::tempdir()?;
        let cpp = CppReference::build(options, build_dir.path())?;
        let timings = repeat(options, || cpp.decisions(plain, n))?;
        figures.extend(decision_figures("cpp_reference", &timings, n));
        Ok(())
    }

    fn python(&self, figures: &mut Vec<Figure>) -> anyhow::Result<()> {
        let n = self.options.decisions;
        for (label, lib) in [("python_traci", false), ("python_libsumo", true)] {
            (self.progress)(label);
            let timings =
                repeat(self.options, || python_decisions(self.options, self.plain, n, lib))?;
            figures.extend(decision_figures(label, &timings, n));
        }
        Ok(())
    }

    fn resets(&self, figures: &mut Vec<Figure>) -> anyhow::Result<()> {
        for kind in BackendKind::ALL {
            (self.progress)(&format!("episode starts {kind:?}"));
            let mut backend = kind.open()?;
            figures.extend(resets::reset_figures(
                backend.as_mut(),
                kind,
                self.scenario,
                self.options,
            )?);
            backend.close()?;
        }
        Ok(())
    }

    /// What the per-step safety measures cost: the environment's loop on every backend from
    /// pool starts, with `safety.per_step` against without (`safety_env_loop_KIND[_per_step]`).
    fn safety(&self, figures: &mut Vec<Figure>) -> anyhow::Result<()> {
        let options = self.options;
        let mut pooled = with_start(self.scenario, TrafficStart::Pool);
        pooled.scenario.traffic.pool_size = options.pool_size;
        let mut backend = BackendKind::Traci.open()?;
        pool_of(&pooled)?.fill(backend.as_mut(), &pooled, &mut |_| ())?;
        backend.close()?;
        let mut per_step = pooled.clone();
        per_step.scenario.safety.per_step = true;
        for kind in BackendKind::ALL {
            let mut without = 0.0;
            for (scenario, on) in [(&pooled, false), (&per_step, true)] {
                let each = if on { ", every step measured" } else { "" };
                (self.progress)(&format!("env loop {kind:?}, pool starts{each}"));
                let mut env = JunctionEnv::new(scenario.clone(), kind.open()?);
                let mut seed = 0;
                let rates = repeat(options, || env_rate(&mut env, options.decisions, &mut seed))?;
                let name =
                    format!("safety_env_loop_{}{}", kind.name(), if on { "_per_step" } else { "" });
                let mut fig = Figure::new(&name, "decisions/s (resets included)", rates);
                if on {
                    fig.note = format!("{:.2} × without safety.per_step", fig.median / without);
                } else {
                    without = fig.median;
                }
                figures.push(fig);
                env.close()?;
            }
        }
        Ok(())
    }

    /// The environment's loop on every backend, alone and prefetching, from warm-up starts
    /// and from pool starts (`env_loop_KIND[_prefetch][_pool]`), each pool start against the
    /// same loop's warm-up start.
    fn env(&self, figures: &mut Vec<Figure>) -> anyhow::Result<()> {
        let options = self.options;
        let mut pooled = with_start(self.scenario, TrafficStart::Pool);
        pooled.scenario.traffic.pool_size = options.pool_size;
        (self.progress)("the state pool (built where it is not whole, unmeasured)");
        let mut backend = BackendKind::Traci.open()?;
        pool_of(&pooled)?.fill(backend.as_mut(), &pooled, &mut |_| ())?;
        backend.close()?;
        let warmup = with_start(self.scenario, TrafficStart::Warmup);
        for (kind, prefetch) in BackendKind::ALL.into_iter().flat_map(|k| [(k, false), (k, true)]) {
            let mut from_warmup = 0.0;
            for (scenario, pool) in [(&warmup, false), (&pooled, true)] {
                let with = if prefetch { " with prefetch" } else { "" };
                let from = if pool { ", pool starts" } else { "" };
                (self.progress)(&format!("env loop {kind:?}{with}{from}"));
                let name = format!(
                    "env_loop_{}{}{}",
                    kind.name(),
                    if prefetch { "_prefetch" } else { "" },
                    if pool { "_pool" } else { "" }
                );
                let mut env = match prefetch {
                    true => JunctionEnv::prefetching(scenario.clone(), kind, &options.program)?,
                    false => JunctionEnv::new(scenario.clone(), kind.open()?),
                };
                let mut seed = 0;
                let rates = repeat(options, || env_rate(&mut env, options.decisions, &mut seed))?;
                let mut fig = Figure::new(&name, "decisions/s (resets included)", rates);
                fig.note = format!(
                    "{:.0} × highway-env's intersection (≈{HIGHWAY_ENV_DECISIONS_PER_S} decisions/s)",
                    fig.median / HIGHWAY_ENV_DECISIONS_PER_S
                );
                if pool {
                    fig.note =
                        format!("{:.2} × warm-up starts; {}", fig.median / from_warmup, fig.note);
                } else {
                    from_warmup = fig.median;
                }
                figures.push(fig);
                env.close()?;
            }
        }
        Ok(())
    }

    fn vector(&self, figures: &mut Vec<Figure>) -> anyhow::Result<()> {
        let (scenario, options, n) = (self.scenario, self.options, self.options.decisions);
        for members in 2..=options_vector_sizes() {
            (self.progress)(&format!("the machine's ceiling N={members}"));
            let ratios = repeat(options, || parallel_ceiling(scenario, members, n))?;
            let mut fig =
                Figure::new(&format!("vector_ceiling_n{members}"), "× one raw SUMO", ratios);
            fig.note = format!(
                "{members} raw SUMO runs at once, one a CPU: the most any vector of {members} can scale"
            );
            figures.push(fig);
        }
        for kind in [BackendKind::Traci, BackendKind::Libsumo] {
            figures.extend(scaling(
                &format!("vector_steps_{}", kind.name()),
                "decisions/s (in step, no resets)",
                |members| {
                    (self.progress)(&format!("vector of simulations {kind:?} N={members}"));
                    let mut vec = VecBackend::new(kind, members, &options.program);
                    repeat(options, || {
                        Ok((n * members as u64) as f64
                            / vector_decisions(&mut vec, scenario, n)?.as_secs_f64())
                    })
                },
            )?);
        }
        for kind in [BackendKind::Traci, BackendKind::Libsumo] {
            let actions = scenario.scenario.actions.set.len();
            figures.extend(scaling(
                &format!("vector_{}", kind.name()),
                "decisions/s (in step, resets prefetched)",
                |members| {
                    (self.progress)(&format!("vector of environments {kind:?} N={members}"));
                    let mut pool = VecEnv::new(scenario, kind, members, &options.program)?;
                    let (mut rng, mut seed) =
                        (rand_chacha::ChaCha8Rng::seed_from_u64(members as u64), 0);
                    // Untimed: the processes start and the first starts are prepared.
                    vector_rate(&mut pool, 30, actions, &mut rng, &mut seed)?;
                    repeat(options, || vector_rate(&mut pool, n, actions, &mut rng, &mut seed))
                },
            )?);
        }
        Ok(())
    }

    fn train(&self, figures: &mut Vec<Figure>) -> anyhow::Result<()> {
        for algo in [Algo::Dqn, Algo::AttnDqn] {
            (self.progress)(&format!("training loop {}", algo.name()));
            figures.push(Figure::new(
                &format!("train_loop_{}", algo.name()),
                "env steps/s (traci backend)",
                repeat(self.options, || train_rate(self.scenario, self.options, algo))?,
            ));
        }
        Ok(())
    }
}

/// `scenario` with its episodes' traffic started as `start`.
fn with_start(scenario: &LoadedScenario, start: TrafficStart) -> LoadedScenario {
    let mut scenario = scenario.clone();
    scenario.scenario.traffic.start = start;
    scenario
}

/// The decision figures' notes: each against raw SUMO; the Python clients' overhead above raw
/// SUMO against cosim's; and the Python client's own time against cosim's client's.
fn compare_decisions(figures: &mut [Figure]) {
    let find =
        |figures: &[Figure], name: &str| figures.iter().find(|f| f.name == name).map(|f| f.median);
    let floor = find(figures, "raw_sumo");
    let cosim_of = |python: &str| match python {
        "python_traci" => Some("traci_backend"),
        "python_traci_client" => Some("traci_backend_client"),
        "python_libsumo" => Some("libsumo_backend"),
        _ => None,
    };
    let cosim: Vec<Option<(&str, f64)>> = figures
        .iter()
        .map(|f| cosim_of(&f.name).and_then(|name| Some((name, find(figures, name)?))))
        .collect();
    let cpp = find(figures, "cpp_reference");
    for (f, cosim) in figures.iter_mut().zip(cosim) {
        let client = f.name.ends_with("_client");
        let mut notes = Vec::new();
        if let (Some(floor), false, true) = (floor, client, f.name != "raw_sumo") {
            notes.push(format!("{:.2} × raw SUMO", f.median / floor));
        }
        let backend = f.name.ends_with("_backend") || f.name.starts_with("python_");
        if let (Some(cpp), true, false) = (cpp, backend, client) {
            notes.push(format!("{:.3} × the C++ reference loop", f.median / cpp));
        }
        match (cosim, floor) {
            (Some((name, us)), _) if client => {
                notes.push(format!("{:.1} × {name}", f.median / us.max(1e-3)))
            }
            (Some((name, us)), Some(floor)) => {
                let overhead = |us: f64| (us - floor).max(1e-3);
                notes.push(format!(
                    "overhead above raw {:.1} × {name}'s",
                    overhead(f.median) / overhead(us)
                ));
            }
            _ => {}
        }
        f.note = notes.join("; ");
    }
}

/// Figures `{prefix}_n{N}` for vectors of N = 1, 2, … members (`measure(N)` makes one and
/// measures it), each with its ratio to N = 1.
fn scaling(
    prefix: &str,
    unit: &str,
    mut measure: impl FnMut(usize) -> anyhow::Result<Vec<f64>>,
) -> anyhow::Result<Vec<Figure>> {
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
    crate::exec::cpu::cpu_count().clamp(2, 4)
}

/// The figures as a table.
pub fn table(report: &BenchReport) -> String {
    let mut out = format!(
        "cosim bench on {} ({} CPUs, {}; SUMO {})\n{:<28} {:>12} {:>12} {:>12}  {:<28} {}\n",
        report.scenario,
        report.machine.cpus,
        report.machine.cpu_model,
        report.machine.sumo_version,
        "figure",
        "median",
        "min",
        "max",
        "unit",
        "compared"
    );
    for f in &report.figures {
        out += &format!(
            "{:<28} {:>12.1} {:>12.1} {:>12.1}  {:<28} {}\n",
            f.name, f.median, f.min, f.max, f.unit, f.note
        );
    }
    out
}
