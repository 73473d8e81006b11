//! Traces: every vehicle's state at every step of a simulation, as CSV rows, optionally with
//! a scripted ego under TraCI control, and the exact SUMO arguments beside them, so that any
//! other client or backend can replay the same run and be compared value for value
//! (`cosim trace`).

use std::path::{Path, PathBuf};

use super::EGO_SPEED_MODE;
use super::action::EGO;
use crate::atomic_file::{WriteError, write_atomically};
use crate::backend::{Backend, BackendError, Control};
use crate::sumo::SumoArgs;
use crate::sumo::args::DEFAULT_STEP_LENGTH_S;

/// The header of a trace file.
pub const HEADER: &str = "step,time,id,x,y,speed,angle,lane";

/// The target speeds the scripted ego is told in turn, one a second.
const EGO_SPEEDS: [f64; 3] = [0.0, 4.5, 9.0];

/// What to record.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceSpec {
    /// Simulation steps (of SUMO's default step length).
    pub steps: u64,
    /// A scripted ego's route (none when empty): inserted at the first step, keeping its
    /// acceleration limits but ignoring safe speeds and right of way, and told a new target
    /// speed every second until it arrives.
    pub ego_route: Vec<String>,
    /// The ego's departure position on its first edge, metres.
    pub ego_depart_pos: f64,
}

/// The rows of a trace of `backend`'s loaded simulation, stopping early on Ctrl-C.
pub fn record(backend: &mut dyn Backend, spec: &TraceSpec) -> Result<Vec<String>, BackendError> {
    let steps_per_second = (1.0 / DEFAULT_STEP_LENGTH_S).round() as u64;
    let mut rows = Vec::new();
    let mut ego_driving = !spec.ego_route.is_empty();
    for step in 1..=spec.steps {
        if crate::interrupt::requested() {
            tracing::warn!("interrupted after {} steps: writing what was recorded", step - 1);
            break;
        }
        if ego_driving {
            backend.apply(&ego_controls(step, steps_per_second, spec))?;
        }
        let report = backend.step(step as f64 * DEFAULT_STEP_LENGTH_S)?;
        ego_driving &= !report.arrived.iter().any(|id| id == EGO);
        for v in backend.vehicles()? {
            rows.push(format!(
                "{step},{},{},{},{},{},{},{}",
                report.time, v.id, v.x, v.y, v.speed, v.angle, v.lane
            ));
        }
    }
    Ok(rows)
}

/// The arguments file that goes beside `csv`: `trace.csv` → `trace.sumo-args.txt`.
pub fn args_path(csv: &Path) -> PathBuf {
    let stem = csv.file_stem().and_then(|s| s.to_str()).unwrap_or("trace");
    csv.with_file_name(format!("{stem}.sumo-args.txt"))
}

/// Writes the trace to `csv` and, where known, the SUMO arguments beside it.
pub fn write(csv: &Path, rows: &[String], sumo_args: Option<&SumoArgs>) -> Result<(), WriteError> {
    if let Some(sumo_args) = sumo_args {
        write_atomically(&args_path(csv), |w| {
            for a in sumo_args.to_args() {
                writeln!(w, "{a}")?;
            }
            Ok(())
        })?;
    }
    write_atomically(csv, |w| {
        writeln!(w, "{HEADER}")?;
        for row in rows {
            writeln!(w, "{row}")?;
        }
        Ok(())
    })
}

/// The scripted ego's controls at `step`.
fn ego_controls(step: u64, steps_per_second: u64, spec: &TraceSpec) -> Vec<Control> {
    let id = EGO.to_owned();
    match step {
        1 => vec![Control::AddVehicle {
            id,
            route: spec.ego_route.clone(),
            vtype: "DEFAULT_VEHTYPE".into(),
            depart_lane: "best".into(),
            depart_pos: spec.ego_depart_pos,
            depart_speed: 0.0,
        }],
        2 => vec![
            Control::SetSpeedMode { id: id.clone(), mode: EGO_SPEED_MODE },
            Control::SetSpeed { id, speed: EGO_SPEEDS[2] },
        ],
        s if s % steps_per_second == 0 => vec![Control::SetSpeed {
            id,
            speed: EGO_SPEEDS[(s / steps_per_second) as usize % EGO_SPEEDS.len()],
        }],
        _ => Vec::new(),
    }
}
