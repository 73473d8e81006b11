//! The TraCI backend: a SUMO process driven by cosim's async TraCI client behind a
//! current-thread runtime. An advance is two or three messages: the controls, batched (when
//! there are any); the simulationStep alone (SUMO drops the replies of anything sent with it);
//! and one message with the step's events and collisions (getters) and the watched vehicle's
//! surroundings (a context subscription for that moment alone, whose immediate answer is the
//! result).
//!
//! SUMO's TraCI server evaluates every subscription after every internal step, and once more
//! as it is made. Read after the advance, the events cost one evaluation where a standing
//! subscription cost ten (measured on 1.28: ≈ 25 µs of SUMO's CPU a decision), and the context
//! one where subscribing ahead for the target time cost two (≈ 12 µs each for ~10 vehicles).
//! The event getters report what happened over all internal steps of the advance.

use std::path::{Path, PathBuf};

use super::{Backend, BackendError, Collision, Control, StepReport, VEHICLE_VARS, VehicleState};
use crate::sumo::{SumoArgs, binary};
use crate::traci::codec::{SubscriptionResult, Value, VarResult};
use crate::traci::constants::*;
use crate::traci::domain::{Domain, Subscription, route, simulation, vehicle};
use crate::traci::{Batch, Client, ConnectOptions, Error};

pub struct TraciBackend {
    runtime: tokio::runtime::Runtime,
    options: ConnectOptions,
    program: PathBuf,
    client: Option<Client>,
    watched: Option<(String, f64)>,
    pending: Batch,
    /// With sumo-gui: the delay between steps (ms); the view follows the watched vehicle.
    gui_delay_ms: Option<f64>,
    /// The simulation's step length, seconds.
    step_length_s: f64,
}

fn lost(e: impl std::fmt::Display) -> BackendError {
    BackendError::Lost(format!("TraCI: {e}"))
}

fn classify(e: Error) -> BackendError {
    match e {
        Error::Command(e) => BackendError::Refused(e.to_string()),
        Error::Fatal(e) => lost(e),
    }
}

impl TraciBackend {
    pub fn new(options: ConnectOptions) -> Result<TraciBackend, BackendError> {
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(|e| BackendError::Unavailable(format!("cannot start a tokio runtime: {e}")))?;
        let program = binary::find("sumo").map_err(|e| BackendError::Unavailable(e.to_string()))?;
        Ok(TraciBackend {
            runtime,
            options,
            program,
            client: None,
            watched: None,
            pending: Batch::new(),
            gui_delay_ms: None,
            step_length_s: crate::sumo::args::DEFAULT_STEP_LENGTH_S,
        })
    }

    /// A backend on sumo-gui (for a person to watch): it starts running at once, waits
    /// `delay_ms` between steps, quits at the end, and its view follows the watched vehicle.
    pub fn gui(delay_ms: f64) -> Result<TraciBackend, BackendError> {
        let mut backend = TraciBackend::new(ConnectOptions::default())?;
        backend.program =
            binary::find("sumo-gui").map_err(|e| BackendError::Unavailable(e.to_string()))?;
        backend.gui_delay_ms = Some(delay_ms);
        Ok(backend)
    }

    /// The CPU time of the SUMO process this backend started (for `cosim bench`).
    pub fn sumo_cpu_time(&mut self) -> Option<std::time::Duration> {
        self.client.as_mut()?.process()?.cpu_time()
    }

    /// A backend over a SUMO that is already running and serving TraCI at `addr`; its
    /// simulation counts as loaded (a later `load` replaces it).
    pub fn connect(
        addr: std::net::SocketAddr,
        options: ConnectOptions,
    ) -> Result<TraciBackend, BackendError> {
        let mut backend = TraciBackend::new(options)?;
        let client =
            backend.runtime.block_on(Client::connect(addr, &backend.options)).map_err(lost)?;
        let client = backend.client.insert(client);
        backend.step_length_s =
            backend.runtime.block_on(client.get(simulation::delta_t())).map_err(classify)?;
        Ok(backend)
    }
}

const NOT_LOADED: &str = "the simulation is not loaded";

impl Backend for TraciBackend {
    fn load(&mut self, args: &SumoArgs) -> Result<(), BackendError> {
        self.watched = None;
        self.pending = Batch::new();
        let gui_args;
        let args = match self.gui_delay_ms {
            Some(delay) => {
                gui_args = args.clone().with(
                    ["--start", "true", "--quit-on-end", "true", "--delay", &delay.to_string()]
                        .map(String::from),
                );
                &gui_args
            }
            None => args,
        };
        let runtime = &self.runtime;
        // A SUMO that died (or a connection given up) is replaced by a new one.
        if let Some(client) = self.client.as_mut() {
            match runtime.block_on(client.load(&args.to_args())) {
                Ok(()) => {}
                Err(Error::Command(e)) => return Err(BackendError::Refused(e.to_string())),
                Err(Error::Fatal(e)) => {
                    tracing::warn!("SUMO is gone ({e}); starting a new one");
                    self.client = None;
                }
            }
        }
        if self.client.is_none() {
            let launched = runtime
                .block_on(Client::launch(&self.program, args, &self.options))
                .map_err(lost)?;
            self.client = Some(launched);
        }
        self.step_length_s = args.step_length_s;
        Ok(())
    }

    fn watch(&mut self, vehicle: &str, radius_m: f64) -> Result<(), BackendError> {
        self.watched = Some((vehicle.to_owned(), radius_m));
        if self.gui_delay_ms.is_some() {
            self.pending.set(crate::traci::domain::gui::track_vehicle(
                crate::traci::domain::gui::DEFAULT_VIEW,
                vehicle,
            ));
        }
        Ok(())
    }

    fn apply(&mut self, controls: &[Control]) -> Result<(), BackendError> {
        for control in controls {
            match control {
                Control::AddVehicle {
                    id,
                    route: edges,
                    vtype,
                    depart_lane,
                    depart_pos,
                    depart_speed,
                } => {
                    self.pending.set(route::add(id, edges));
                    let add = vehicle::AddVehicle {
                        route: id.clone(),
                        vtype: vtype.clone(),
                        depart_lane: depart_lane.clone(),
                        depart_pos: depart_pos.to_string(),
                        depart_speed: depart_speed.to_string(),
                        ..Default::default()
                    };
                    self.pending.set(vehicle::add(id, &add));
                }
                Control::SetSpeed { id, speed } => {
                    self.pending.set(vehicle::set_speed(id, *speed));
                }
                Control::SetSpeedMode { id, mode } => {
                    self.pending.set(vehicle::set_speed_mode(id, *mode));
                }
                Control::SetLaneChangeMode { id, mode } => {
                    self.pending.set(vehicle::set_lane_change_mode(id, *mode));
                }
                Control::ChangeLane { id, lane, duration } => {
                    self.pending.set(vehicle::change_lane(id, *lane, *duration));
                }
                Control::Remove { id } => {
                    self.pending
                        .set(vehicle::remove(id, crate::traci::constants::REMOVE_VAPORIZED as i8));
                }
            }
        }
        Ok(())
    }

    fn step(&mut self, target_time: f64) -> Result<StepReport, BackendError> {
        let controls = std::mem::take(&mut self.pending);
        let runtime = &self.runtime;
        let client =
            self.client.as_mut().ok_or_else(|| BackendError::Unavailable(NOT_LOADED.into()))?;
        if !controls.is_empty() {
            let replies = runtime.block_on(client.execute(controls)).map_err(lost)?;
            // Every command's status: the first refusal is reported (the rest still ran).
            replies.all_ok().map_err(classify)?;
        }
        runtime.block_on(client.step(target_time)).map_err(classify)?;
        let mut after = Batch::new();
        let (time, departed, arrived) = (
            after.get(simulation::time()),
            after.get(simulation::departed_ids()),
            after.get(simulation::arrived_ids()),
        );
        let (colliding, teleporting) = (
            after.get(simulation::colliding_ids()),
            after.get(simulation::teleport_starting_ids()),
        );
        let collisions = after.get(simulation::collisions());
        // For this moment alone: half a step on, so that rounding cannot end it before it began.
        let moment = target_time + self.step_length_s / 2.0;
        let context = self.watched.as_ref().map(|(id, radius)| {
            after.subscribe(
                &Subscription::context(
                    Domain::VEHICLE,
                    id,
                    Domain::VEHICLE,
                    *radius,
                    &VEHICLE_VARS,
                )
                .between(moment, moment),
            )
        });
        let replies = runtime.block_on(client.execute(after)).map_err(lost)?;
        let mut report = StepReport {
            time: replies.take(&time).map_err(classify)?,
            departed: replies.take(&departed).map_err(classify)?,
            arrived: replies.take(&arrived).map_err(classify)?,
            colliding: replies.take(&colliding).map_err(classify)?,
            teleporting: replies.take(&teleporting).map_err(classify)?,
            ..StepReport::default()
        };
        if !report.colliding.is_empty() {
            report.collisions = replies
                .take(&collisions)
                .map_err(classify)?
                .into_iter()
                .map(|c| Collision {
                    collider: c.collider,
                    victim: c.victim,
                    kind: c.kind,
                    lane: c.lane,
                    collider_speed: c.collider_speed,
                    victim_speed: c.victim_speed,
                })
                .collect();
        }
        let (Some(slots), Some((id, _))) = (context, self.watched.as_ref()) else {
            return Ok(report);
        };
        // A watched vehicle that arrived during the advance has no surroundings any more (and
        // SUMO would refuse the subscription at every later advance: it is watched no more).
        if report.arrived.contains(id) {
            self.watched = None;
            return Ok(report);
        }
        for slot in &slots {
            replies.take(slot).map_err(classify)?;
        }
        for result in replies.into_subscriptions() {
            if let SubscriptionResult::Context(c) = result
                && c.object == *id
            {
                report.watched = c
                    .objects
                    .into_iter()
                    .map(|(id, values)| vehicle_state(id, &values))
                    .collect::<Result<_, _>>()?;
                // The watched vehicle first, the others in SUMO's order.
                super::watched_first(&mut report.watched, id);
            }
        }
        Ok(report)
    }

    fn vehicles(&mut self) -> Result<Vec<VehicleState>, BackendError> {
        let runtime = &self.runtime;
        let client =
            self.client.as_mut().ok_or_else(|| BackendError::Unavailable(NOT_LOADED.into()))?;
        let mut ids = runtime.block_on(client.get(vehicle::id_list())).map_err(classify)?;
        ids.sort();
        if ids.is_empty() {
            return Ok(Vec::new());
        }
        let mut batch = Batch::new();
        let slots: Vec<_> = ids
            .iter()
            .map(|id| {
                VEHICLE_VARS.map(|var| {
                    batch.get(crate::traci::domain::Get::<Value>::new(
                        Domain::VEHICLE,
                        var,
                        id,
                        None,
                    ))
                })
            })
            .collect();
        let replies = runtime.block_on(client.execute(batch)).map_err(lost)?;
        ids.into_iter()
            .zip(slots)
            .map(|(id, slots)| {
                let values: Vec<VarResult> = VEHICLE_VARS
                    .iter()
                    .zip(&slots)
                    .map(|(var, slot)| Ok((*var, Ok(replies.take(slot).map_err(classify)?))))
                    .collect::<Result<_, BackendError>>()?;
                vehicle_state(id, &values)
            })
            .collect()
    }

    fn vehicle_parameter(&mut self, id: &str, key: &str) -> Result<String, BackendError> {
        let runtime = &self.runtime;
        let client =
            self.client.as_mut().ok_or_else(|| BackendError::Unavailable(NOT_LOADED.into()))?;
        runtime.block_on(client.get(vehicle::parameter(id, key))).map_err(classify)
    }

    fn save_state(&mut self, path: &Path) -> Result<(), BackendError> {
        let runtime = &self.runtime;
        let client =
            self.client.as_mut().ok_or_else(|| BackendError::Unavailable(NOT_LOADED.into()))?;
        runtime
            .block_on(client.set(simulation::save_state(&path.to_string_lossy())))
            .map_err(classify)
    }

    fn load_state(&mut self, path: &Path) -> Result<f64, BackendError> {
        self.watched = None;
        self.pending = Batch::new();
        let runtime = &self.runtime;
        let client =
            self.client.as_mut().ok_or_else(|| BackendError::Unavailable(NOT_LOADED.into()))?;
        runtime
            .block_on(client.set(simulation::load_state(&path.to_string_lossy())))
            .map_err(classify)?;
        runtime.block_on(client.get(simulation::time())).map_err(classify)
    }

    fn close(&mut self) -> Result<(), BackendError> {
        self.watched = None;
        match self.client.take() {
            Some(client) => self.runtime.block_on(client.close()).map_err(classify),
            None => Ok(()),
        }
    }
}

/// A vehicle's state from its [`VEHICLE_VARS`] results.
fn vehicle_state(id: String, values: &[VarResult]) -> Result<VehicleState, BackendError> {
    let bad = |what: &str| BackendError::Lost(format!("TraCI: vehicle {id:?}: {what}"));
    let mut v = VehicleState { id: id.clone(), ..VehicleState::default() };
    for (var, value) in values {
        let value = value.as_ref().map_err(|e| bad(e))?;
        match (*var, value) {
            (VAR_POSITION, Value::Position2D(x, y)) => (v.x, v.y) = (*x, *y),
            (VAR_SPEED, Value::Double(s)) => v.speed = *s,
            (VAR_ANGLE, Value::Double(a)) => v.angle = *a,
            (VAR_LANE_ID, Value::String(l)) => v.lane = l.clone(),
            (VAR_LANE_INDEX, Value::Int(i)) => v.lane_index = *i,
            (VAR_LANEPOSITION, Value::Double(p)) => v.lane_position = *p,
            (VAR_LENGTH, Value::Double(l)) => v.length = *l,
            (VAR_WIDTH, Value::Double(w)) => v.width = *w,
            (VAR_DISTANCE, Value::Double(d)) => v.distance = *d,
            (var, value) => return Err(bad(&format!("variable 0x{var:02x} came as {value:?}"))),
        }
    }
    Ok(v)
}

/// Starts SUMO on `scenario` over TraCI, says what answered (API and SUMO versions, the time
/// to connect) and closes it: `cosim check`'s probe.
pub fn probe(
    scenario: &crate::scenario::LoadedScenario,
    seed: u64,
) -> Result<String, BackendError> {
    let backend = TraciBackend::new(ConnectOptions::default())?;
    let sumo_args = scenario.sumo_args(seed);
    backend.runtime.block_on(async {
        let started = std::time::Instant::now();
        let client =
            Client::launch(&backend.program, &sumo_args, &backend.options).await.map_err(lost)?;
        let text = format!(
            "API {} ({}), connected in {} ms",
            client.api_version(),
            client.sumo_version(),
            started.elapsed().as_millis()
        );
        client.close().await.map_err(classify)?;
        Ok(text)
    })
}
