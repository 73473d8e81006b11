//! `cosim._native`, the extension of cosim's Python package: the junction environment, vectors
//! of it, the study's test protocol and the worker loop, on cosim-core alone (no libtorch).
//! Thin: conversions between the environment's values and Python's, with the GIL released
//! while SUMO runs. The gymnasium classes around these live in `python/cosim/`.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, PoisonError};

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyDict};

use cosim_core::backend::{BackendKind, VehicleState};
use cosim_core::config::Override;
use cosim_core::env::action::EGO;
use cosim_core::env::observation::Observation;
use cosim_core::env::vector::{Done, Reset, VecEnv, Work};
use cosim_core::env::{EnvError, EpisodeSummary, JunctionEnv, Player, ResetInfo, Step};
use cosim_core::exec::cpu::{Affinity, placed};
use cosim_core::protocol::{Protocol, Setting, Tested};
use cosim_core::render::{FRAME, Frame, Scene};
use cosim_core::scenario::{LoadedScenario, Scenario};

/// How many seeds a reset tries when episodes end before their start (no_start), or the
/// simulation is lost while starting one.
const START_TRIES: u64 = 10;

/// Runs `f` on the CPUs cosim placed the calling thread on, where it did (see `Env::cpus`).
fn placed_on<R>(cpus: Option<Affinity>, f: impl FnOnce() -> R) -> R {
    match cpus {
        Some(cpus) => cpus.during(f),
        None => f(),
    }
}

fn runtime_error(e: impl std::fmt::Display) -> PyErr {
    PyRuntimeError::new_err(e.to_string())
}

fn env_error(e: EnvError) -> PyErr {
    match e {
        EnvError::BadAction { .. } => PyValueError::new_err(e.to_string()),
        other => runtime_error(other),
    }
}

fn backend_kind(name: &str) -> PyResult<BackendKind> {
    BackendKind::ALL.into_iter().find(|k| k.name() == name).ok_or_else(|| {
        PyValueError::new_err(format!(
            "unknown backend {name:?}: use one of {}",
            BackendKind::ALL.map(BackendKind::name).join(", ")
        ))
    })
}

fn load(scenario: &Path, overrides: &[String]) -> PyResult<LoadedScenario> {
    let overrides = overrides
        .iter()
        .map(|o| o.parse::<Override>().map_err(PyValueError::new_err))
        .collect::<PyResult<Vec<_>>>()?;
    Scenario::load(scenario, &overrides).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// An observation's numbers as the bytes of a float32 array (row-major), for NumPy.
fn obs_bytes<'py>(py: Python<'py>, obs: &Observation) -> Bound<'py, PyByteArray> {
    let bytes: Vec<u8> = obs.values.iter().flat_map(|v| v.to_ne_bytes()).collect();
    PyByteArray::new(py, &bytes)
}

fn ego_into(info: &Bound<'_, PyDict>, ego: Option<&VehicleState>) -> PyResult<()> {
    if let Some(ego) = ego {
        info.set_item("ego_speed_mps", ego.speed)?;
        info.set_item("ego_position_m", (ego.x, ego.y))?;
    }
    Ok(())
}

fn summary_into(info: &Bound<'_, PyDict>, summary: &EpisodeSummary) -> PyResult<()> {
    // Measures that no conflict defined are left out (a vector's info arrays are typed).
    let optional = [
        ("min_ttc_s", summary.ssm.min_ttc_s),
        ("min_pet_s", summary.ssm.min_pet_s),
        ("max_drac_mps2", summary.ssm.max_drac_mps2),
        ("max_mdrac_mps2", summary.ssm.max_mdrac_mps2),
    ];
    for (key, value) in optional {
        if let Some(value) = value {
            info.set_item(key, value)?;
        }
    }
    // With `safety.per_step`: the episodes table's per-step columns, under their names.
    if let Some(mut exposure) = summary.exposure {
        for (key, field) in cosim_core::metrics::EXPOSURE_COLUMNS {
            info.set_item(key, *field(&mut exposure))?;
        }
        for (key, field) in cosim_core::metrics::EXPOSURE_COUNTS {
            info.set_item(key, *field(&mut exposure))?;
        }
        if let Some(ttc) = exposure.min_ttc_s {
            info.set_item(cosim_core::metrics::EXPOSURE_MIN_TTC, ttc)?;
        }
    }
    if let Some(outcome) = summary.outcome {
        info.set_item("outcome", outcome.as_str())?;
        info.set_item("other_collisions", summary.other_collisions)?;
    }
    if let Some(partner) = &summary.collision_with {
        info.set_item("collision_with", partner)?;
    }
    if let Some(cause) = &summary.cause {
        info.set_item("collision_kind", &cause.kind)?;
        info.set_item("collision_lane", &cause.lane)?;
        info.set_item("ego_collider", cause.ego_collider)?;
        info.set_item("collision_ego_speed_mps", cause.ego_speed_mps)?;
        info.set_item("collision_partner_speed_mps", cause.partner_speed_mps)?;
    }
    if let Some(blockage) = &summary.blockage {
        info.set_item("blocked_by", &blockage.by)?;
        info.set_item("blocked_after_s", blockage.after_s)?;
    }
    info.set_item("episode_reward", summary.reward)?;
    info.set_item("episode_steps", summary.steps)?;
    info.set_item("episode_time_s", summary.sim_time_s)?;
    info.set_item("distance_m", summary.distance_m)?;
    info.set_item("mean_speed_mps", summary.mean_speed_mps)?;
    Ok(())
}

fn reset_info<'py>(
    py: Python<'py>,
    info: &ResetInfo,
    unstarted: &[(u64, String)],
) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    dict.set_item("seed", info.seed)?;
    dict.set_item("sumo_seed", info.sumo_seed)?;
    dict.set_item("departure_s", info.departure_s)?;
    dict.set_item("decision", 0)?;
    if !unstarted.is_empty() {
        dict.set_item("unstarted", unstarted.to_vec())?;
    }
    Ok(dict)
}

/// What a step gives Python: (observation bytes, reward, terminated, truncated, info).
type PyStep<'py> = (Bound<'py, PyByteArray>, f64, bool, bool, Bound<'py, PyDict>);

fn step_out<'py>(
    py: Python<'py>,
    step: &Step,
    decision: u32,
    sumo_seed: u64,
    ego: Option<&VehicleState>,
    summary: Option<&EpisodeSummary>,
) -> PyResult<PyStep<'py>> {
    let info = PyDict::new(py);
    info.set_item("sumo_seed", sumo_seed)?;
    info.set_item("decision", decision)?;
    info.set_item("time_s", step.info.time_s)?;
    info.set_item("action", step.info.action.name())?;
    ego_into(&info, ego)?;
    if ego.is_none() {
        info.set_item("ego_speed_mps", step.info.ego_speed_mps)?;
    }
    if let Some(summary) = summary {
        summary_into(&info, summary)?;
    }
    Ok((obs_bytes(py, &step.obs), step.reward, step.terminated, step.truncated, info))
}

/// The seeds of episodes that ended before their start, with their outcomes.
type Unstarted = Vec<(u64, String)>;

/// Starts an episode at `seed`, or at the seeds after it while episodes end before their
/// start; each one that did is listed with its outcome.
fn start(
    env: &mut JunctionEnv,
    seed: u64,
    next: Option<u64>,
) -> Result<(Observation, ResetInfo, Unstarted), EnvError> {
    let mut unstarted = Vec::new();
    for s in seed..seed + START_TRIES {
        let reset = env.reset(s);
        if let Some(next) = next {
            env.prefetch(next);
        }
        match reset {
            Ok((obs, info)) => return Ok((obs, info, unstarted)),
            Err(e) if e.ends_before_start() => {
                let outcome = env.finished_summary()?.outcome.map(|o| o.as_str().to_owned());
                unstarted.push((s, outcome.unwrap_or_default()));
            }
            Err(e) => return Err(e),
        }
    }
    Err(EnvError::Player(format!(
        "no episode could start in {START_TRIES} seeds from {seed}: {unstarted:?}"
    )))
}

/// (name, observation rows, each feature's (low, high), action names).
type Description = (String, usize, Vec<(f32, f32)>, Vec<String>);

/// A scenario file as the Python classes need it: its name, the observation's rows and each
/// feature's (low, high), and the actions' names, in index order.
#[pyfunction]
fn describe(scenario: PathBuf, overrides: Vec<String>) -> PyResult<Description> {
    let loaded = load(&scenario, &overrides)?;
    let obs = &loaded.scenario.observation;
    let bounds = cosim_core::env::observation::bounds(obs);
    let actions = loaded.scenario.actions.set.iter().map(|a| a.name().to_owned()).collect();
    Ok((loaded.scenario.name.clone(), obs.vehicles, bounds, actions))
}

/// One junction environment (see `cosim.JunctionEnv`). Python may hand it between threads,
/// one at a time: the mutex makes it `Sync`, and `&mut self` reaches it without locking.
#[pyclass(module = "cosim._native")]
struct Env {
    env: Mutex<Option<JunctionEnv>>,
    /// The CPUs cosim placed the calling thread on beside its simulation: the thread runs
    /// there during each call, and on its own CPUs between calls.
    cpus: Option<Affinity>,
    decision: u32,
    sumo_seed: u64,
    /// What the next picture's caption says.
    caption: Caption,
}

/// The caption of `render`'s picture: the last action, the reward so far, the outcome.
#[derive(Default)]
struct Caption {
    time_s: f64,
    action: String,
    reward: f64,
    outcome: Option<String>,
}

impl Env {
    fn running(&mut self) -> PyResult<&mut JunctionEnv> {
        let env = self.env.get_mut().unwrap_or_else(PoisonError::into_inner);
        env.as_mut().ok_or_else(|| PyRuntimeError::new_err("the environment is closed"))
    }
}

#[pymethods]
impl Env {
    /// An environment of the scenario file `scenario` (with `overrides`, `key=value` as
    /// `--set` takes them) on `backend`, preparing each next episode's start on a standby
    /// simulation where `prefetch` is set; worker processes run `program`.
    #[new]
    #[pyo3(signature = (scenario, backend, overrides, program, prefetch=true))]
    fn new(
        py: Python<'_>,
        scenario: PathBuf,
        backend: &str,
        overrides: Vec<String>,
        program: PathBuf,
        prefetch: bool,
    ) -> PyResult<Env> {
        let kind = backend_kind(backend)?;
        let loaded = load(&scenario, &overrides)?;
        // cosim places the calling thread beside its simulation; between calls the thread is
        // the user's again (see `Env::cpus`).
        let (env, cpus) = py.detach(|| {
            placed(|| match prefetch {
                true => JunctionEnv::prefetching(loaded, kind, &program),
                false => JunctionEnv::alone(loaded, kind, &program),
            })
        });
        let env = env.map_err(runtime_error)?;
        Ok(Env {
            env: Mutex::new(Some(env)),
            cpus,
            decision: 0,
            sumo_seed: 0,
            caption: Caption::default(),
        })
    }

    /// Starts the episode of `seed` (prefetching the one of `next`): (observation bytes, info).
    #[pyo3(signature = (seed, next=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: u64,
        next: Option<u64>,
    ) -> PyResult<(Bound<'py, PyByteArray>, Bound<'py, PyDict>)> {
        let cpus = self.cpus;
        let env = self.running()?;
        let started = py.detach(|| placed_on(cpus, || start(env, seed, next)));
        let (obs, info, unstarted) = started.map_err(env_error)?;
        let ego = env.ego().cloned();
        self.decision = 0;
        self.sumo_seed = info.sumo_seed;
        self.caption =
            Caption { time_s: info.departure_s, action: "–".into(), ..Caption::default() };
        let dict = reset_info(py, &info, &unstarted)?;
        ego_into(&dict, ego.as_ref())?;
        Ok((obs_bytes(py, &obs), dict))
    }

    /// Takes action `action`: (observation bytes, reward, terminated, truncated, info).
    fn step<'py>(&mut self, py: Python<'py>, action: usize) -> PyResult<PyStep<'py>> {
        let cpus = self.cpus;
        let env = self.running()?;
        let step = py.detach(|| placed_on(cpus, || env.step(action))).map_err(env_error)?;
        let ended = step.terminated || step.truncated;
        let summary = if ended { env.summary().cloned() } else { None };
        let ego = if ended { None } else { env.ego().cloned() };
        self.decision += 1;
        self.caption = Caption {
            time_s: step.info.time_s,
            action: step.info.action.name().to_owned(),
            reward: self.caption.reward + step.reward,
            outcome: step.info.outcome.map(|o| o.as_str().to_owned()),
        };
        step_out(py, &step, self.decision, self.sumo_seed, ego.as_ref(), summary.as_ref())
    }

    /// The picture `cosim render` draws of this moment: (height, width, RGB bytes).
    fn render_rgb<'py>(
        &mut self,
        py: Python<'py>,
    ) -> PyResult<(u32, u32, Bound<'py, PyByteArray>)> {
        let caption = Caption {
            time_s: self.caption.time_s,
            action: self.caption.action.clone(),
            reward: self.caption.reward,
            outcome: self.caption.outcome.clone(),
        };
        let cpus = self.cpus;
        let env = self.running()?;
        let vehicles = py.detach(|| placed_on(cpus, || env.vehicles())).map_err(env_error)?;
        let scenario = env.scenario();
        let ego_speed_mps = env.ego().map_or(0.0, |e| e.speed);
        let view = scenario.scenario.observation.position_range_m + 20.0;
        let route = &scenario.scenario.ego.route;
        let centre = scenario.scenario.sumo.junction_centre_m;
        let scene = Scene::new(&scenario.net, route, EGO, centre, Some(view));
        let frame = Frame {
            time_s: caption.time_s,
            action: caption.action,
            ego_speed_mps,
            reward_so_far: caption.reward,
            outcome: caption.outcome,
            vehicles,
            attention: Vec::new(),
            observation: None,
        };
        let pixels = py.detach(|| scene.rgb(&frame)).map_err(runtime_error)?;
        Ok((FRAME.1, FRAME.0, PyByteArray::new(py, &pixels)))
    }

    /// Ends the simulations (and their processes); the environment cannot be used after.
    fn close(&mut self, py: Python<'_>) -> PyResult<()> {
        match self.env.get_mut().unwrap_or_else(PoisonError::into_inner).take() {
            Some(mut env) => py.detach(move || env.close()).map_err(env_error),
            None => Ok(()),
        }
    }
}

/// Several junction environments stepped at once, each on a thread of its own beside its
/// simulation (see `cosim.JunctionVectorEnv`).
#[pyclass(module = "cosim._native")]
struct Vector {
    envs: Mutex<Option<VecEnv>>,
    /// As [`Env`]'s: the first member runs on the calling thread.
    cpus: Option<Affinity>,
    #[pyo3(get)]
    num_envs: usize,
    decisions: Vec<u32>,
    sumo_seeds: Vec<u64>,
}

/// What one member did for Python: a reset's (observation, info), or a step's five values.
enum Answer<'py> {
    Reset(Bound<'py, PyByteArray>, Bound<'py, PyDict>),
    Step(PyStep<'py>),
}

impl<'py> IntoPyObject<'py> for Answer<'py> {
    type Target = pyo3::PyAny;
    type Output = Bound<'py, pyo3::PyAny>;
    type Error = PyErr;

    fn into_pyobject(self, py: Python<'py>) -> PyResult<Self::Output> {
        Ok(match self {
            Answer::Reset(obs, info) => (obs, info).into_pyobject(py)?.into_any(),
            Answer::Step(step) => step.into_pyobject(py)?.into_any(),
        })
    }
}

#[pymethods]
impl Vector {
    #[new]
    fn new(
        py: Python<'_>,
        scenario: PathBuf,
        backend: &str,
        overrides: Vec<String>,
        num_envs: usize,
        program: PathBuf,
    ) -> PyResult<Vector> {
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs is 0: a vector needs one member or more"));
        }
        let kind = backend_kind(backend)?;
        let loaded = load(&scenario, &overrides)?;
        let (envs, cpus) = py.detach(|| placed(|| VecEnv::new(&loaded, kind, num_envs, &program)));
        let envs = envs.map_err(runtime_error)?;
        Ok(Vector {
            envs: Mutex::new(Some(envs)),
            cpus,
            num_envs,
            decisions: vec![0; num_envs],
            sumo_seeds: vec![0; num_envs],
        })
    }

    /// Member `i` does `work[i]`: `("reset", seed, next)` starts an episode (an episode that
    /// ends before its start is reported as a reset info with `unstarted` and outcome, and the
    /// member must be reset again), `("step", action)` steps it, `None` leaves it. Answers in
    /// member order: `(obs, info)` for a reset, the five values of a step, or `None`.
    fn advance<'py>(
        &mut self,
        py: Python<'py>,
        work: Vec<Option<(String, u64, Option<u64>)>>,
    ) -> PyResult<Vec<Option<Answer<'py>>>> {
        if work.len() != self.num_envs {
            return Err(PyValueError::new_err(format!(
                "{} pieces of work for {} members",
                work.len(),
                self.num_envs
            )));
        }
        let work = work
            .into_iter()
            .map(|w| {
                w.map(|(what, value, next)| match what.as_str() {
                    "reset" => Ok(Work::Reset { seed: value, next: next.unwrap_or(value + 1) }),
                    "step" => Ok(Work::Step(value as usize)),
                    other => Err(PyValueError::new_err(format!(
                        "unknown work {other:?}: \"reset\" or \"step\""
                    ))),
                })
                .transpose()
            })
            .collect::<PyResult<Vec<_>>>()?;
        let envs = self.envs.get_mut().unwrap_or_else(PoisonError::into_inner);
        let envs = envs.as_mut().ok_or_else(|| PyRuntimeError::new_err("the vector is closed"))?;
        let done = py.detach(|| placed_on(self.cpus, || envs.advance(&work)));
        let mut answers = Vec::with_capacity(done.len());
        for (i, done) in done.into_iter().enumerate() {
            answers.push(match done.transpose().map_err(env_error)? {
                None => None,
                Some(Done::Reset(Reset::Started(obs, info))) => {
                    self.decisions[i] = 0;
                    self.sumo_seeds[i] = info.sumo_seed;
                    Some(Answer::Reset(obs_bytes(py, &obs), reset_info(py, &info, &[])?))
                }
                Some(Done::Reset(Reset::Unstarted(summary))) => {
                    let info = PyDict::new(py);
                    summary_into(&info, &summary)?;
                    info.set_item("unstarted", true)?;
                    Some(Answer::Reset(PyByteArray::new(py, &[]), info))
                }
                Some(Done::Step((step, summary))) => {
                    self.decisions[i] += 1;
                    let (decision, seed) = (self.decisions[i], self.sumo_seeds[i]);
                    Some(Answer::Step(step_out(py, &step, decision, seed, None, summary.as_ref())?))
                }
            });
        }
        Ok(answers)
    }

    fn close(&mut self, py: Python<'_>) -> PyResult<()> {
        match self.envs.get_mut().unwrap_or_else(PoisonError::into_inner).take() {
            Some(mut envs) => py.detach(move || envs.close()).map_err(env_error),
            None => Ok(()),
        }
    }
}

/// A Python callable as the protocol's player: `decide(observation bytes) -> action`.
struct PyPlayer {
    decide: Py<PyAny>,
}

impl Player for PyPlayer {
    fn choose(&mut self, obs: &Observation) -> Result<usize, EnvError> {
        Python::attach(|py| {
            py.check_signals()?;
            self.decide.call1(py, (obs_bytes(py, obs),))?.extract::<usize>(py)
        })
        .map_err(|e| EnvError::Player(e.to_string()))
    }
}

/// The study's test protocol (`cosim eval`'s) with `decide` choosing each action; writes
/// `out/episodes.parquet` and `out/manifest.toml`, and returns the summary table's text.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (decide, name, scenario, overrides, backend, trials, episodes, seed, out, program, sumo_drives=false))]
fn evaluate(
    py: Python<'_>,
    decide: Py<PyAny>,
    name: String,
    scenario: PathBuf,
    overrides: Vec<String>,
    backend: &str,
    trials: u32,
    episodes: u64,
    seed: u64,
    out: PathBuf,
    program: PathBuf,
    sumo_drives: bool,
) -> PyResult<String> {
    let kind = backend_kind(backend)?;
    let loaded = load(&scenario, &overrides)?;
    let protocol =
        Protocol::new(trials, episodes, seed).map_err(|e| PyValueError::new_err(e.to_string()))?;
    std::fs::create_dir_all(&out)
        .map_err(|e| runtime_error(format!("cannot create {}: {e}", out.display())))?;
    let scenario_name = loaded.scenario.name.clone();
    let tested = Tested { name: name.clone(), sumo_drives };
    let setting = Setting { backend: kind, out: &out, program: &program, libtorch_version: "none" };
    let mut player = PyPlayer { decide };
    let evaluation = py
        .detach(|| {
            cosim_core::protocol::evaluate(loaded, &tested, &protocol, &setting, &mut player)
        })
        .map_err(runtime_error)?;
    Ok(cosim_core::protocol::summary(&name, &scenario_name, &protocol, kind, &evaluation.records))
}

/// The body of a worker process (`cosim-worker worker --backend KIND`): serves a parent's
/// requests on stdin/stdout until it closes the pipe.
#[pyfunction]
fn run_worker(py: Python<'_>, backend: &str) -> PyResult<()> {
    let kind = backend_kind(backend)?;
    py.detach(|| cosim_core::backend::worker::run_worker(kind)).map_err(runtime_error)
}

/// Whether a backend can run here: `None`, or why not.
#[pyfunction]
fn backend_unavailable(backend: &str) -> PyResult<Option<String>> {
    Ok(match backend_kind(backend)? {
        BackendKind::Native => cosim_core::backend::native::probe().err().map(|e| e.to_string()),
        BackendKind::Libsumo => {
            cosim_core::backend::python::probe_libsumo().err().map(|e| e.to_string())
        }
        BackendKind::Traci => cosim_core::sumo::binary::find("sumo").err().map(|e| e.to_string()),
    })
}

/// The version of the `sumo` program the TraCI backend runs.
#[pyfunction]
fn sumo_version() -> String {
    cosim_core::sumo::binary::sumo_version()
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Env>()?;
    m.add_class::<Vector>()?;
    m.add_function(wrap_pyfunction!(describe, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(run_worker, m)?)?;
    m.add_function(wrap_pyfunction!(backend_unavailable, m)?)?;
    m.add_function(wrap_pyfunction!(sumo_version, m)?)?;
    Ok(())
}
