//! The libsumo backend: the whole of SUMO inside this process, through SUMO's `libsumo`
//! Python module hosted by the embedded interpreter ([`super::python`]). No socket and no
//! second process; the GIL is taken once per backend call, and results come back as plain
//! Rust values. libsumo holds one simulation per process: a second backend in the same
//! process is refused (parallel simulations run libsumo in worker processes).
//!
//! The step's events come from a simulation subscription (the TraCI backend reads them with
//! getters after the advance, in the step's one message; the parity tests hold both to the
//! same events). The
//! watched vehicle's surroundings come from a context subscription made after the advance for
//! that moment alone (begin = end = now): libsumo evaluates a subscription as it is made, so
//! this is one evaluation per advance, where subscribing ahead for the target time would be
//! two (measured: ~12 µs each for ~10 vehicles). Both backends report the same values.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use super::python::{PythonError, with_python};
use super::{
    Backend, BackendError, Collision, Control, EVENT_VARS, StepReport, VEHICLE_VARS, VehicleState,
};
use crate::sumo::SumoArgs;
use crate::traci::constants::*;

/// Whether this process holds a libsumo simulation (libsumo allows one).
static IN_USE: AtomicBool = AtomicBool::new(false);

/// Whether this process holds its one libsumo simulation now.
pub fn held_here() -> bool {
    IN_USE.load(Ordering::SeqCst)
}

pub struct LibsumoBackend {
    started: bool,
    watched: Option<(String, f64)>,
    pending: Vec<Control>,
    /// libsumo's functions of the decision loop, looked up once.
    calls: Option<Calls>,
}

/// Bound libsumo functions (a lookup each time costs more than the call itself).
struct Calls {
    vehicle: Py<PyAny>,
    simulation_step: Py<PyAny>,
    subscribe_context: Py<PyAny>,
    context_results: Py<PyAny>,
    event_results: Py<PyAny>,
    collisions: Py<PyAny>,
    /// The context's variables as a Python list, made once.
    context_vars: Py<PyAny>,
}

impl Calls {
    fn new(py: Python<'_>) -> PyResult<Calls> {
        let sumo = libsumo(py)?;
        let (vehicle, simulation) = (sumo.getattr("vehicle")?, sumo.getattr("simulation")?);
        Ok(Calls {
            simulation_step: sumo.getattr("simulationStep")?.unbind(),
            subscribe_context: vehicle.getattr("subscribeContext")?.unbind(),
            context_results: vehicle.getattr("getContextSubscriptionResults")?.unbind(),
            event_results: simulation.getattr("getSubscriptionResults")?.unbind(),
            collisions: simulation.getattr("getCollisions")?.unbind(),
            context_vars: PyList::new(py, VEHICLE_VARS)?.into_any().unbind(),
            vehicle: vehicle.unbind(),
        })
    }
}

fn failed(e: PythonError) -> BackendError {
    match e {
        // libsumo raises TraCIException for a refused command; anything else (FatalTraCIError,
        // or an error of the hosting code) means the simulation cannot be trusted any more.
        PythonError::Call(message) if message.starts_with("TraCIException") => {
            BackendError::Refused(format!("libsumo: {message}"))
        }
        PythonError::Call(message) => BackendError::Lost(format!("libsumo: {message}")),
        other => BackendError::Unavailable(other.to_string()),
    }
}

impl LibsumoBackend {
    /// Claims this process's one libsumo simulation.
    pub fn new() -> Result<LibsumoBackend, BackendError> {
        if IN_USE.swap(true, Ordering::SeqCst) {
            return Err(BackendError::Unavailable(
                "libsumo runs one simulation per process and this process already has one; use \
                 --backend traci, or worker processes, for more simulations at once"
                    .into(),
            ));
        }
        // Fail now, with the set-up's advice, if libsumo cannot be imported at all.
        if let Err(e) = super::python::probe_libsumo() {
            IN_USE.store(false, Ordering::SeqCst);
            return Err(BackendError::Unavailable(e.to_string()));
        }
        Ok(LibsumoBackend { started: false, watched: None, pending: Vec::new(), calls: None })
    }
}

impl Drop for LibsumoBackend {
    fn drop(&mut self) {
        let _ = self.close();
        IN_USE.store(false, Ordering::SeqCst);
    }
}

fn libsumo(py: Python<'_>) -> PyResult<Bound<'_, PyModule>> {
    py.import("libsumo")
}

impl Backend for LibsumoBackend {
    fn load(&mut self, args: &SumoArgs) -> Result<(), BackendError> {
        self.watched = None;
        self.pending.clear();
        let started = self.started;
        let calls = with_python(|py| {
            let sumo = libsumo(py)?;
            if started {
                sumo.call_method1("load", (args.to_args(),))?;
            } else {
                let mut argv = vec!["sumo".to_owned()];
                argv.extend(args.to_args());
                sumo.call_method1("start", (argv,))?;
            }
            sumo.getattr("simulation")?.call_method1("subscribe", (EVENT_VARS.to_vec(),))?;
            Calls::new(py)
        })
        .map_err(failed)?;
        self.calls = Some(calls);
        self.started = true;
        Ok(())
    }

    fn watch(&mut self, vehicle: &str, radius_m: f64) -> Result<(), BackendError> {
        self.watched = Some((vehicle.to_owned(), radius_m));
        Ok(())
    }

    fn apply(&mut self, controls: &[Control]) -> Result<(), BackendError> {
        self.pending.extend_from_slice(controls);
        Ok(())
    }

    fn step(&mut self, target_time: f64) -> Result<StepReport, BackendError> {
        let pending = std::mem::take(&mut self.pending);
        let watched = self.watched.clone();
        let calls = self
            .calls
            .as_ref()
            .ok_or_else(|| BackendError::Unavailable("the simulation is not loaded".into()))?;
        with_python(|py| {
            let vehicle = calls.vehicle.bind(py);
            let mut refusal = None;
            for control in &pending {
                // Like TraCI: every command runs; the first refusal is reported afterwards.
                if let Err(e) = apply(py, vehicle, control) {
                    refusal.get_or_insert(e);
                }
            }
            if let Some(e) = refusal {
                return Err(e);
            }
            calls.simulation_step.bind(py).call1((target_time,))?;
            let mut report = StepReport::default();
            let events = calls.event_results.bind(py).call0()?;
            let events = events.cast::<PyDict>()?;
            for (var, value) in events.iter() {
                let var: u8 = var.extract()?;
                match var {
                    VAR_TIME => report.time = value.extract()?,
                    VAR_DEPARTED_VEHICLES_IDS => report.departed = value.extract()?,
                    VAR_ARRIVED_VEHICLES_IDS => report.arrived = value.extract()?,
                    VAR_COLLIDING_VEHICLES_IDS => report.colliding = value.extract()?,
                    VAR_TELEPORT_STARTING_VEHICLES_IDS => report.teleporting = value.extract()?,
                    _ => {}
                }
            }
            // A watched vehicle that arrived during the advance has no surroundings any more.
            if let Some((id, radius)) =
                watched.as_ref().filter(|(id, _)| !report.arrived.contains(id))
            {
                let (vars, now) = (calls.context_vars.bind(py), report.time);
                calls.subscribe_context.bind(py).call1((
                    id,
                    CMD_GET_VEHICLE_VARIABLE,
                    *radius,
                    vars,
                    now,
                    now,
                ))?;
                let context = calls.context_results.bind(py).call1((id,))?;
                let context = context.cast::<PyDict>()?;
                let mut states = Vec::with_capacity(context.len());
                for (vid, values) in context.iter() {
                    states.push(state_from_results(vid.extract()?, values.cast::<PyDict>()?)?);
                }
                states.sort_by(|a, b| a.id.cmp(&b.id));
                super::watched_first(&mut states, id);
                report.watched = states;
            }
            if !report.colliding.is_empty() {
                let collisions = calls.collisions.bind(py).call0()?;
                for c in collisions.cast::<PyTuple>()?.iter() {
                    report.collisions.push(Collision {
                        collider: c.getattr("collider")?.extract()?,
                        victim: c.getattr("victim")?.extract()?,
                        kind: c.getattr("type")?.extract()?,
                        lane: c.getattr("lane")?.extract()?,
                        collider_speed: c.getattr("colliderSpeed")?.extract()?,
                        victim_speed: c.getattr("victimSpeed")?.extract()?,
                    });
                }
            }
            Ok(report)
        })
        .map_err(failed)
    }

    fn vehicles(&mut self) -> Result<Vec<VehicleState>, BackendError> {
        with_python(|py| {
            let vehicle = libsumo(py)?.getattr("vehicle")?;
            let mut ids: Vec<String> = vehicle.call_method0("getIDList")?.extract()?;
            ids.sort();
            ids.into_iter()
                .map(|id| {
                    let get = |name: &str| vehicle.call_method1(name, (&id,));
                    let (x, y): (f64, f64) = get("getPosition")?.extract()?;
                    Ok(VehicleState {
                        x,
                        y,
                        speed: get("getSpeed")?.extract()?,
                        angle: get("getAngle")?.extract()?,
                        lane: get("getLaneID")?.extract()?,
                        lane_index: get("getLaneIndex")?.extract()?,
                        lane_position: get("getLanePosition")?.extract()?,
                        length: get("getLength")?.extract()?,
                        width: get("getWidth")?.extract()?,
                        distance: get("getDistance")?.extract()?,
                        id,
                    })
                })
                .collect()
        })
        .map_err(failed)
    }

    fn vehicle_parameter(&mut self, id: &str, key: &str) -> Result<String, BackendError> {
        with_python(|py| {
            libsumo(py)?.getattr("vehicle")?.call_method1("getParameter", (id, key))?.extract()
        })
        .map_err(failed)
    }

    fn save_state(&mut self, path: &Path) -> Result<(), BackendError> {
        let path = path.to_string_lossy();
        with_python(|py| {
            libsumo(py)?.getattr("simulation")?.call_method1("saveState", (path.as_ref(),))?;
            Ok(())
        })
        .map_err(failed)
    }

    fn load_state(&mut self, path: &Path) -> Result<f64, BackendError> {
        self.watched = None;
        self.pending.clear();
        let path = path.to_string_lossy();
        with_python(|py| {
            let simulation = libsumo(py)?.getattr("simulation")?;
            let time = simulation.call_method1("loadState", (path.as_ref(),))?.extract()?;
            // Loading a state drops every subscription.
            simulation.call_method1("subscribe", (EVENT_VARS.to_vec(),))?;
            Ok(time)
        })
        .map_err(failed)
    }

    fn close(&mut self) -> Result<(), BackendError> {
        if !std::mem::take(&mut self.started) {
            return Ok(());
        }
        self.watched = None;
        self.calls = None;
        with_python(|py| libsumo(py)?.call_method0("close").map(|_| ())).map_err(failed)
    }
}

fn apply(py: Python<'_>, vehicle: &Bound<'_, PyAny>, control: &Control) -> PyResult<()> {
    match control {
        Control::AddVehicle { id, route, vtype, depart_lane, depart_pos, depart_speed } => {
            libsumo(py)?.getattr("route")?.call_method1("add", (id, PyList::new(py, route)?))?;
            let kwargs = PyDict::new(py);
            kwargs.set_item("typeID", vtype)?;
            kwargs.set_item("departLane", depart_lane)?;
            kwargs.set_item("departPos", depart_pos.to_string())?;
            kwargs.set_item("departSpeed", depart_speed.to_string())?;
            vehicle.call_method("add", (id, id), Some(&kwargs))?;
        }
        Control::SetSpeed { id, speed } => {
            vehicle.call_method1("setSpeed", (id, *speed))?;
        }
        Control::SetSpeedMode { id, mode } => {
            vehicle.call_method1("setSpeedMode", (id, *mode))?;
        }
        Control::SetLaneChangeMode { id, mode } => {
            vehicle.call_method1("setLaneChangeMode", (id, *mode))?;
        }
        Control::ChangeLane { id, lane, duration } => {
            vehicle.call_method1("changeLane", (id, *lane, *duration))?;
        }
        Control::Remove { id } => {
            vehicle.call_method1("remove", (id, crate::traci::constants::REMOVE_VAPORIZED))?;
        }
    }
    Ok(())
}

/// A vehicle's state from one entry of a context subscription's results ({variable: value}),
/// read in one pass over the entry.
fn state_from_results(id: String, values: &Bound<'_, PyDict>) -> PyResult<VehicleState> {
    let mut v = VehicleState { id, ..VehicleState::default() };
    let mut seen = 0;
    for (var, value) in values.iter() {
        match var.extract::<u8>()? {
            VAR_POSITION => (v.x, v.y) = value.extract()?,
            VAR_SPEED => v.speed = value.extract()?,
            VAR_ANGLE => v.angle = value.extract()?,
            VAR_LANE_ID => v.lane = value.extract()?,
            VAR_LANE_INDEX => v.lane_index = value.extract()?,
            VAR_LANEPOSITION => v.lane_position = value.extract()?,
            VAR_LENGTH => v.length = value.extract()?,
            VAR_WIDTH => v.width = value.extract()?,
            VAR_DISTANCE => v.distance = value.extract()?,
            _ => continue,
        }
        seen += 1;
    }
    if seen != VEHICLE_VARS.len() {
        return Err(pyo3::exceptions::PyKeyError::new_err(format!(
            "{}: {seen} of {} variables in its context results",
            v.id,
            VEHICLE_VARS.len()
        )));
    }
    Ok(v)
}
