//! Simulation backends: one small synchronous trait with exactly what the environment needs,
//! and its three implementations — [`traci::TraciBackend`] (a SUMO process driven by cosim's
//! TraCI client), [`libsumo::LibsumoBackend`] (SUMO in this process, through SUMO's libsumo
//! Python module hosted by [`python`]) and [`native::NativeBackend`] (SUMO in this process,
//! through SUMO's C++ library, without Python).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::sumo::SumoArgs;
use crate::traci::constants::*;

pub mod gui;
pub mod libsumo;
pub mod native;
pub mod python;
pub mod traci;
pub mod vector;
pub mod worker;

/// What both backends read after each advance, so that they report the same: the variables of
/// every watched vehicle (a context subscription), and the step's events (libsumo subscribes
/// to them, as it evaluates subscriptions once an advance; TraCI, which would evaluate them
/// after every internal step, reads them with getters).
pub const VEHICLE_VARS: [u8; 9] = [
    VAR_POSITION,
    VAR_SPEED,
    VAR_ANGLE,
    VAR_LANE_ID,
    VAR_LANE_INDEX,
    VAR_LANEPOSITION,
    VAR_LENGTH,
    VAR_WIDTH,
    VAR_DISTANCE,
];
pub(crate) const EVENT_VARS: [u8; 5] = [
    VAR_TIME,
    VAR_DEPARTED_VEHICLES_IDS,
    VAR_ARRIVED_VEHICLES_IDS,
    VAR_COLLIDING_VEHICLES_IDS,
    VAR_TELEPORT_STARTING_VEHICLES_IDS,
];

/// Puts the watched vehicle `id` first among its surroundings, the others keeping their order.
pub(crate) fn watched_first(states: &mut Vec<VehicleState>, id: &str) {
    if let Some(i) = states.iter().position(|v| v.id == id) {
        let own = states.remove(i);
        states.insert(0, own);
    }
}

/// A vehicle as the backends report it. Positions are SUMO's: the front bumper's centre.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct VehicleState {
    pub id: String,
    pub x: f64,
    pub y: f64,
    pub speed: f64,
    /// Navigational degrees: 0 is north, clockwise.
    pub angle: f64,
    pub lane: String,
    pub lane_index: i32,
    /// Metres from the start of its lane.
    pub lane_position: f64,
    pub length: f64,
    pub width: f64,
    /// Metres driven since departure.
    pub distance: f64,
}

/// A collision between two vehicles, from SUMO's collision report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Collision {
    pub collider: String,
    pub victim: String,
    /// SUMO's kind: "collision", "frontal", "side", "junction", ...
    pub kind: String,
    pub lane: String,
    /// Metres per second at the moment of the collision.
    pub collider_speed: f64,
    pub victim_speed: f64,
}

/// What one advance of the simulation did.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StepReport {
    /// Simulated seconds after the advance.
    pub time: f64,
    /// Vehicles that entered, left, or were in a collision during any internal step of the
    /// advance; and those that started teleporting.
    pub departed: Vec<String>,
    pub arrived: Vec<String>,
    pub colliding: Vec<String>,
    pub teleporting: Vec<String>,
    /// The collisions of the advance's last internal step (empty without collisions).
    pub collisions: Vec<Collision>,
    /// The watched vehicle and every vehicle within the watch radius, the watched one first;
    /// empty when nothing is watched or the watched vehicle is gone.
    pub watched: Vec<VehicleState>,
}

/// A command to the simulation, applied before the next advance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Control {
    /// Inserts a vehicle on a new route made of `route`'s edges (route id = vehicle id).
    AddVehicle {
        id: String,
        route: Vec<String>,
        vtype: String,
        depart_lane: String,
        depart_pos: f64,
        depart_speed: f64,
    },
    SetSpeed {
        id: String,
        speed: f64,
    },
    SetSpeedMode {
        id: String,
        mode: i32,
    },
    SetLaneChangeMode {
        id: String,
        mode: i32,
    },
    /// Changes to lane `lane` of the current edge and stays there for `duration` seconds.
    ChangeLane {
        id: String,
        lane: i8,
        duration: f64,
    },
    /// Takes a vehicle out of the simulation (SUMO's reason: vaporized).
    Remove {
        id: String,
    },
}

#[derive(Debug, Clone, PartialEq, thiserror::Error, Serialize, Deserialize)]
pub enum BackendError {
    /// SUMO refused a command; the simulation goes on.
    #[error("{0}")]
    Refused(String),
    /// The simulation is gone (SUMO died, the connection broke): the episode is a sim_error.
    #[error("{0}")]
    Lost(String),
    /// The backend cannot be used as asked (e.g. a second libsumo in one process).
    #[error("{0}")]
    Unavailable(String),
}

impl BackendError {
    pub fn is_lost(&self) -> bool {
        matches!(self, BackendError::Lost(_))
    }
}

/// A SUMO simulation the environment drives.
/// `Send`, so that several environments can be stepped on threads of their own.
pub trait Backend: Send {
    /// Starts the simulation with `args`, or replaces the running one (a reset).
    fn load(&mut self, args: &SumoArgs) -> Result<(), BackendError>;
    /// From the next advance on, reports `vehicle` and everything within `radius_m` of it.
    fn watch(&mut self, vehicle: &str, radius_m: f64) -> Result<(), BackendError>;
    /// Applies `controls` (in order) before the next advance.
    fn apply(&mut self, controls: &[Control]) -> Result<(), BackendError>;
    /// Advances to `target_time` seconds in one go (every internal step of it).
    fn step(&mut self, target_time: f64) -> Result<StepReport, BackendError>;
    /// Every vehicle in the network now, sorted by id.
    fn vehicles(&mut self) -> Result<Vec<VehicleState>, BackendError>;
    /// A vehicle's generic parameter (e.g. its SSM device's `device.ssm.minTTC`).
    fn vehicle_parameter(&mut self, vehicle: &str, key: &str) -> Result<String, BackendError>;
    /// Several of a vehicle's parameters, in one exchange with SUMO where the backend batches
    /// (TraCI, a worker); `None` for each that SUMO refused (no such vehicle or device).
    fn vehicle_parameters(
        &mut self,
        vehicle: &str,
        keys: &[&str],
    ) -> Result<Vec<Option<String>>, BackendError> {
        keys.iter()
            .map(|key| match self.vehicle_parameter(vehicle, key) {
                Ok(value) => Ok(Some(value)),
                Err(BackendError::Refused(_)) => Ok(None),
                Err(e) => Err(e),
            })
            .collect()
    }
    /// Saves the simulation's state (vehicles, flows, and with `--save-state.rng` the random
    /// number generators) to `path`: SUMO's XML, gzip-compressed for a `.gz` name.
    fn save_state(&mut self, path: &Path) -> Result<(), BackendError>;
    /// Replaces the loaded simulation's state with the one saved at `path` (same network and
    /// inputs); returns the state's time. The watch is dropped.
    fn load_state(&mut self, path: &Path) -> Result<f64, BackendError>;
    /// Ends the simulation.
    fn close(&mut self) -> Result<(), BackendError>;
}

/// Which backend to use (`--backend`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BackendKind {
    /// SUMO in this process through libsumo: no socket, no second process.
    Libsumo,
    /// A SUMO process driven over TCP by cosim's TraCI client.
    Traci,
    /// SUMO in this process through its C++ library, without Python.
    Native,
}

impl BackendKind {
    /// Every kind, TraCI first (the parity tests' reference).
    pub const ALL: [BackendKind; 3] =
        [BackendKind::Traci, BackendKind::Libsumo, BackendKind::Native];

    /// Whether its simulation lives in this process (one per process).
    pub fn in_process(self) -> bool {
        matches!(self, BackendKind::Libsumo | BackendKind::Native)
    }

    /// Whether this process already holds its one simulation of this in-process kind.
    pub fn held_here(self) -> bool {
        match self {
            BackendKind::Libsumo => libsumo::held_here(),
            BackendKind::Native => native::held_here(),
            BackendKind::Traci => false,
        }
    }

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            BackendKind::Libsumo => "libsumo",
            BackendKind::Traci => "traci",
            BackendKind::Native => "native",
        }
    }

    /// A backend of this kind, not yet loaded.
    pub fn open(self) -> Result<Box<dyn Backend>, BackendError> {
        Ok(match self {
            BackendKind::Libsumo => Box::new(libsumo::LibsumoBackend::new()?),
            BackendKind::Native => Box::new(native::NativeBackend::new()?),
            BackendKind::Traci => {
                // Its SUMO starts from this thread at the first load, and shares its CPU.
                crate::exec::cpu::stay_on_current_cpu();
                Box::new(traci::TraciBackend::new(crate::traci::ConnectOptions::default())?)
            }
        })
    }

    /// A backend of this kind whose simulation runs in a process of its own, started by the
    /// thread that first loads it (and on its CPU): a SUMO server for TraCI, a worker started
    /// from `program` (the cosim binary) for the in-process kinds. One of several at once.
    pub fn open_apart(self, program: &Path) -> Result<Box<dyn Backend>, BackendError> {
        Ok(match self {
            BackendKind::Libsumo | BackendKind::Native => {
                Box::new(worker::WorkerBackend::new(program, self))
            }
            BackendKind::Traci => {
                Box::new(traci::TraciBackend::new(crate::traci::ConnectOptions::default())?)
            }
        })
    }
}
