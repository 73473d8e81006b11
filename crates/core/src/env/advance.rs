//! How one decision's advance is made: in one go, or one SUMO step at a time when the ego
//! could touch another vehicle within it. SUMO keeps its record of a collision (kind, lane,
//! speeds, who hit whom) only while the two vehicles touch, and an advance reports the
//! records of its last step alone, so a collision that ends inside an advance made in one
//! go loses its record. Stepping changes nothing in the simulation: the same steps are made.

use crate::backend::{Backend, BackendError, StepReport, VehicleState};

/// A bound on any vehicle's acceleration (m/s²), for how far it can get within an advance.
const MAX_ACCELERATION_MPS2: f64 = 5.0;

/// Whether the ego could touch one of `others` within `period_s`: some vehicle is closer,
/// centre to centre, than both can drive towards each other in that time (each at its speed
/// plus [`MAX_ACCELERATION_MPS2`]) plus half of both diagonals. Vehicles outside the watch
/// radius are too far to reach it within one decision period.
pub fn contact_possible(ego: &VehicleState, others: &[VehicleState], period_s: f64) -> bool {
    let reach = |v: &VehicleState| (v.speed + MAX_ACCELERATION_MPS2 * period_s) * period_s;
    let half_diagonal = |v: &VehicleState| v.length.hypot(v.width) / 2.0;
    others.iter().filter(|v| v.id != ego.id).any(|v| {
        let gap = (v.x - ego.x).hypot(v.y - ego.y);
        gap <= reach(ego) + reach(v) + half_diagonal(ego) + half_diagonal(v)
    })
}

/// Advances `backend` to `target_s`: in one go, or (`stepwise`) one step of `step_s` at a
/// time, with every step's arrivals, departures, collisions and records in the report.
pub fn advance(
    backend: &mut dyn Backend,
    now_s: f64,
    target_s: f64,
    step_s: f64,
    stepwise: bool,
) -> Result<StepReport, BackendError> {
    if !stepwise {
        return backend.step(target_s);
    }
    let steps = ((target_s - now_s) / step_s).round().max(1.0) as usize;
    let mut merged = StepReport::default();
    for k in 1..=steps {
        let t = if k == steps { target_s } else { now_s + k as f64 * step_s };
        let report = backend.step(t)?;
        merge(&mut merged, report);
        if !merged.watched.iter().any(|v| v.id == crate::env::action::EGO) {
            // The ego left (arrived or was removed): the rest of the advance in one go.
            if k < steps {
                merge(&mut merged, backend.step(target_s)?);
            }
            break;
        }
    }
    Ok(merged)
}

/// `later` added to `merged`: the event lists appended (each vehicle once), the first record
/// of each collision kept, the time and the watched vehicles the later ones.
fn merge(merged: &mut StepReport, later: StepReport) {
    let extend = |into: &mut Vec<String>, from: Vec<String>| {
        for id in from {
            if !into.contains(&id) {
                into.push(id);
            }
        }
    };
    extend(&mut merged.departed, later.departed);
    extend(&mut merged.arrived, later.arrived);
    extend(&mut merged.colliding, later.colliding);
    extend(&mut merged.teleporting, later.teleporting);
    for c in later.collisions {
        let known =
            merged.collisions.iter().any(|m| m.collider == c.collider && m.victim == c.victim);
        if !known {
            merged.collisions.push(c);
        }
    }
    merged.time = later.time;
    merged.watched = later.watched;
}
