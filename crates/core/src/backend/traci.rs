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
//!
//! On sumo-gui ([`TraciBackend::gui`]) a watched vehicle's advances go one step at a time at
//! the GUI's pace ([`super::gui`]), each step's events read after it; the view follows the
//! vehicle, zoomed in on it.

use std::path::{Path, PathBuf};
use std::time::Duration;

use super::gui::{AtEnd, Gui, GuiOptions};
use super::{Backend, BackendError, Collision, Control, StepReport, VEHICLE_VARS, VehicleState};
use crate::sumo::{SumoArgs, binary};
use crate::traci::codec::{SubscriptionResult, Value, VarResult};
use crate::traci::constants::*;
use crate::traci::domain::gui::DEFAULT_VIEW;
use crate::traci::domain::{Domain, Subscription, gui, route, simulation, vehicle};
use crate::traci::{Batch, Client, ConnectOptions, Error, Replies, Slot};

pub struct TraciBackend {
    runtime: tokio::runtime::Runtime,
    options: ConnectOptions,
    sumo_binary: PathBuf,
    client: Option<Client>,
    watched: Option<(String, f64)>,
    pending: Batch,
    /// With sumo-gui: its options and pace; the view follows the watched vehicle.
    gui: Option<Gui>,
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
        let sumo_binary =
            binary::find("sumo").map_err(|e| BackendError::Unavailable(e.to_string()))?;
        Ok(TraciBackend {
            runtime,
            options,
            sumo_binary,
            client: None,
            watched: None,
            pending: Batch::new(),
            gui: None,
            step_length_s: crate::sumo::args::DEFAULT_STEP_LENGTH_S,
        })
    }

    /// A backend on sumo-gui (for a person to watch): it starts running at once, at full
    /// speed until a vehicle is watched, then at the options' pace with the view zoomed in on
    /// the vehicle and following it. A person may pause sumo-gui: no reply is given up on.
    pub fn gui(options: GuiOptions) -> Result<TraciBackend, BackendError> {
        let connect = ConnectOptions { reply_timeout: Duration::MAX, ..ConnectOptions::default() };
        let mut backend = TraciBackend::new(connect)?;
        backend.sumo_binary =
            binary::find("sumo-gui").map_err(|e| BackendError::Unavailable(e.to_string()))?;
        backend.gui = Some(Gui::new(options));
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

/// The client of the loaded simulation.
fn loaded(client: &mut Option<Client>) -> Result<&mut Client, BackendError> {
    client.as_mut().ok_or_else(|| BackendError::Unavailable("the simulation is not loaded".into()))
}

impl TraciBackend {
    /// Sends the controls applied since the last advance.
    fn send_pending(&mut self) -> Result<(), BackendError> {
        let controls = std::mem::take(&mut self.pending);
        if controls.is_empty() {
            return Ok(());
        }
        let runtime = &self.runtime;
        let client = loaded(&mut self.client)?;
        let replies = runtime.block_on(client.execute(controls)).map_err(lost)?;
        // Every command's status: the first refusal is reported (the rest still ran).
        replies.all_ok().map_err(classify)
    }

    /// sumo-gui's view on `vehicle` from the next advance: centred on it (tracking alone
    /// would centre it only once the view is next drawn), zoomed to frame it, following it.
    fn frame(&mut self, vehicle: &str) -> Result<(), BackendError> {
        let runtime = &self.runtime;
        let client = loaded(&mut self.client)?;
        let Some(gui) = self.gui.as_mut() else { return Ok(()) };
        gui.restart_pace();
        let mut batch = Batch::new();
        let (zoom, boundary, position) = (
            batch.get(gui::zoom(DEFAULT_VIEW)),
            batch.get(gui::boundary(DEFAULT_VIEW)),
            batch.get(vehicle::position(vehicle)),
        );
        let replies = runtime.block_on(client.execute(batch)).map_err(lost)?;
        let boundary = replies.take(&boundary).map_err(classify)?;
        if let Some(zoom) = gui.zoom_to_frame(replies.take(&zoom).map_err(classify)?, &boundary) {
            self.pending.set(gui::set_zoom(DEFAULT_VIEW, zoom));
        }
        let position = replies.take(&position).map_err(classify)?;
        self.pending.set(gui::set_offset(DEFAULT_VIEW, position));
        self.pending.set(gui::track_vehicle(DEFAULT_VIEW, vehicle));
        Ok(())
    }

    /// On sumo-gui with a watched vehicle: the advance's steps but its last, one at a time at
    /// the GUI's pace, and their events; then the pace of the last step, and the screenshot
    /// that sumo-gui takes as it ends. Otherwise nothing.
    fn paced_steps(&mut self, target_time: f64) -> Result<StepReport, BackendError> {
        let mut events = StepReport::default();
        let (Some(gui), Some(_)) = (self.gui.as_mut(), self.watched.as_ref()) else {
            return Ok(events);
        };
        let runtime = &self.runtime;
        let client = loaded(&mut self.client)?;
        let now = runtime.block_on(client.get(simulation::time())).map_err(classify)?;
        let steps = ((target_time - now) / self.step_length_s).round().max(1.0) as u64;
        for before_target in (1..steps).rev() {
            gui.pace();
            let time = target_time - before_target as f64 * self.step_length_s;
            runtime.block_on(client.step(time)).map_err(classify)?;
            let mut batch = Batch::new();
            let slots = EventSlots::add(&mut batch);
            let replies = runtime.block_on(client.execute(batch)).map_err(lost)?;
            events = merge_events(events, slots.take(&replies)?);
        }
        gui.pace();
        if let Some(screenshot) = gui.next_screenshot() {
            runtime.block_on(client.set(screenshot)).map_err(classify)?;
        }
        Ok(events)
    }
}

impl Backend for TraciBackend {
    fn load(&mut self, args: &SumoArgs) -> Result<(), BackendError> {
        self.watched = None;
        self.pending = Batch::new();
        let gui_args;
        let args = match &self.gui {
            Some(gui) => {
                gui_args = args.clone().with(gui.options.args());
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
                .block_on(Client::launch(&self.sumo_binary, args, &self.options))
                .map_err(lost)?;
            self.client = Some(launched);
        }
        self.step_length_s = args.step_length_s;
        Ok(())
    }

    fn watch(&mut self, vehicle: &str, radius_m: f64) -> Result<(), BackendError> {
        self.watched = Some((vehicle.to_owned(), radius_m));
        if self.gui.is_some() {
            self.frame(vehicle)?;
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
        self.send_pending()?;
        let earlier = self.paced_steps(target_time)?;
        let client = loaded(&mut self.client)?;
        self.runtime.block_on(client.step(target_time)).map_err(classify)?;
        self.read_after(target_time, earlier)
    }

    fn vehicles(&mut self) -> Result<Vec<VehicleState>, BackendError> {
        let runtime = &self.runtime;
        let client = loaded(&mut self.client)?;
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
        let client = loaded(&mut self.client)?;
        runtime.block_on(client.get(vehicle::parameter(id, key))).map_err(classify)
    }

    fn vehicle_parameters(
        &mut self,
        id: &str,
        keys: &[&str],
    ) -> Result<Vec<Option<String>>, BackendError> {
        let mut batch = Batch::new();
        let slots: Vec<_> = keys.iter().map(|key| batch.get(vehicle::parameter(id, key))).collect();
        let client = loaded(&mut self.client)?;
        let replies = self.runtime.block_on(client.execute(batch)).map_err(lost)?;
        slots
            .iter()
            .map(|slot| match replies.take(slot) {
                Ok(value) => Ok(Some(value)),
                Err(Error::Command(_)) => Ok(None),
                Err(e) => Err(classify(e)),
            })
            .collect()
    }

    fn save_state(&mut self, path: &Path) -> Result<(), BackendError> {
        let runtime = &self.runtime;
        let client = loaded(&mut self.client)?;
        runtime
            .block_on(client.set(simulation::save_state(&path.to_string_lossy())))
            .map_err(classify)
    }

    fn load_state(&mut self, path: &Path) -> Result<f64, BackendError> {
        self.watched = None;
        self.pending = Batch::new();
        let runtime = &self.runtime;
        let client = loaded(&mut self.client)?;
        runtime
            .block_on(client.set(simulation::load_state(&path.to_string_lossy())))
            .map_err(classify)?;
        runtime.block_on(client.get(simulation::time())).map_err(classify)
    }

    /// Ends the simulation; a sumo-gui that holds its final state is waited for until a
    /// person closes its window.
    fn close(&mut self) -> Result<(), BackendError> {
        self.watched = None;
        let Some(client) = self.client.take() else { return Ok(()) };
        let hold = self.gui.as_ref().is_some_and(|gui| gui.options.at_end == AtEnd::Hold);
        let closed = match hold {
            true => self.runtime.block_on(client.close_and_await_exit()),
            false => self.runtime.block_on(client.close()),
        };
        closed.map_err(classify)
    }
}

impl TraciBackend {
    /// What an advance to `target_time` did (after the `earlier` steps' events): its events
    /// and collisions, and the watched vehicle's surroundings.
    fn read_after(
        &mut self,
        target_time: f64,
        earlier: StepReport,
    ) -> Result<StepReport, BackendError> {
        let mut after = Batch::new();
        let events = EventSlots::add(&mut after);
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
        let client = loaded(&mut self.client)?;
        let replies = self.runtime.block_on(client.execute(after)).map_err(lost)?;
        let mut report = merge_events(earlier, events.take(&replies)?);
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
        report.watched = surroundings(replies, id)?;
        Ok(report)
    }
}

/// The slots of a step's events in a batch.
struct EventSlots {
    time: Slot<f64>,
    departed: Slot<Vec<String>>,
    arrived: Slot<Vec<String>>,
    colliding: Slot<Vec<String>>,
    teleporting: Slot<Vec<String>>,
    collisions: Slot<Vec<simulation::Collision>>,
}

impl EventSlots {
    fn add(batch: &mut Batch) -> EventSlots {
        EventSlots {
            time: batch.get(simulation::time()),
            departed: batch.get(simulation::departed_ids()),
            arrived: batch.get(simulation::arrived_ids()),
            colliding: batch.get(simulation::colliding_ids()),
            teleporting: batch.get(simulation::teleport_starting_ids()),
            collisions: batch.get(simulation::collisions()),
        }
    }

    /// The step's events; its collisions' details only when some vehicle collided.
    fn take(&self, replies: &Replies) -> Result<StepReport, BackendError> {
        let colliding: Vec<String> = replies.take(&self.colliding).map_err(classify)?;
        let collisions = match colliding.is_empty() {
            true => Vec::new(),
            false => replies
                .take(&self.collisions)
                .map_err(classify)?
                .into_iter()
                .map(collision)
                .collect(),
        };
        Ok(StepReport {
            time: replies.take(&self.time).map_err(classify)?,
            departed: replies.take(&self.departed).map_err(classify)?,
            arrived: replies.take(&self.arrived).map_err(classify)?,
            colliding,
            teleporting: replies.take(&self.teleporting).map_err(classify)?,
            collisions,
            ..StepReport::default()
        })
    }
}

/// The events of `earlier` steps, then `later`'s, as one advance reports them; the rest is
/// `later`'s.
fn merge_events(earlier: StepReport, later: StepReport) -> StepReport {
    let join = |mut a: Vec<String>, b: Vec<String>| {
        a.extend(b);
        a
    };
    StepReport {
        departed: join(earlier.departed, later.departed),
        arrived: join(earlier.arrived, later.arrived),
        colliding: join(earlier.colliding, later.colliding),
        teleporting: join(earlier.teleporting, later.teleporting),
        collisions: earlier.collisions.into_iter().chain(later.collisions).collect(),
        ..later
    }
}

fn collision(c: simulation::Collision) -> Collision {
    Collision {
        collider: c.collider,
        victim: c.victim,
        kind: c.kind,
        lane: c.lane,
        collider_speed: c.collider_speed,
        victim_speed: c.victim_speed,
    }
}

/// The watched vehicle `id` and its surroundings from the context subscription's result, it
/// first, the others in SUMO's order.
fn surroundings(replies: Replies, id: &str) -> Result<Vec<VehicleState>, BackendError> {
    let mut watched = Vec::new();
    for result in replies.into_subscriptions() {
        if let SubscriptionResult::Context(c) = result
            && c.object == id
        {
            watched = c
                .objects
                .into_iter()
                .map(|(id, values)| vehicle_state(id, &values))
                .collect::<Result<_, _>>()?;
            super::watched_first(&mut watched, id);
        }
    }
    Ok(watched)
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
        let client = Client::launch(&backend.sumo_binary, &sumo_args, &backend.options)
            .await
            .map_err(lost)?;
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
