//! Replaying an episode for SUMO's record of its collision. SUMO keeps its record of a
//! collision (kind, lane, speeds, who hit whom) for the step it began in, and an advance of
//! several steps reports the records of its last step alone, so the record of a collision
//! that began earlier in a decision's advance is gone when the advance returns. Advancing
//! every decision step by step would keep it, at several times the cost of a decision; an
//! episode that ends in such a collision is instead played again, the same seed and controls
//! giving the same simulation, with its last advance made one step at a time.

use super::action::EGO;
use super::cause::{CollisionCause, ego_collision};
use crate::backend::{Backend, BackendError, Control, StepReport};
use crate::scenario::LoadedScenario;

/// One decision as the simulation saw it: the controls applied, and the advance's times.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    pub controls: Vec<Control>,
    pub from_s: f64,
    pub to_s: f64,
}

/// Plays the episode of `seed` again on `backend` with `decisions` (those it played), its
/// last advance step by step; the report of that advance, every step's records in it.
pub fn replay(
    backend: &mut dyn Backend,
    scenario: &LoadedScenario,
    sumo_drives: bool,
    seed: u64,
    decisions: &[Decision],
    step_s: f64,
) -> Result<StepReport, super::EnvError> {
    super::start_episode(backend, scenario, sumo_drives, seed)?;
    let Some((last, earlier)) = decisions.split_last() else {
        return Ok(StepReport::default());
    };
    for d in earlier {
        backend.apply(&d.controls)?;
        backend.step(d.to_s)?;
    }
    backend.apply(&last.controls)?;
    Ok(stepwise(backend, last.from_s, last.to_s, step_s, &mut |_| {})?)
}

/// The ego's collision in the episode of `seed` with SUMO's record of it, from a replay on
/// `backend` (which then stands where the episode ended); `None` where the replay could not
/// find it.
pub fn replayed_collision(
    backend: &mut dyn Backend,
    scenario: &LoadedScenario,
    sumo_drives: bool,
    seed: u64,
    decisions: &[Decision],
) -> Option<(String, Option<CollisionCause>)> {
    let step_s = scenario.scenario.sumo.step_length_s;
    match replay(backend, scenario, sumo_drives, seed, decisions, step_s) {
        Ok(report) => match ego_collision(&report, EGO) {
            (partner, Some(cause)) => Some((partner, Some(cause))),
            _ => {
                tracing::warn!("seed {seed}: the replay did not find the ego's collision record");
                None
            }
        },
        Err(e) => {
            tracing::warn!("seed {seed}: replaying for the ego's collision record: {e}");
            None
        }
    }
}

/// Advances `backend` from `now_s` to `target_s` one step of `step_s` at a time, with every
/// step's arrivals, departures, collisions and records in the report; `each` sees every
/// step's own report.
pub(super) fn stepwise(
    backend: &mut dyn Backend,
    now_s: f64,
    target_s: f64,
    step_s: f64,
    each: &mut dyn FnMut(&StepReport),
) -> Result<StepReport, BackendError> {
    let steps = ((target_s - now_s) / step_s).round().max(1.0) as usize;
    let mut merged = StepReport::default();
    for k in 1..=steps {
        let t = if k == steps { target_s } else { now_s + k as f64 * step_s };
        let report = backend.step(t)?;
        each(&report);
        merge(&mut merged, report);
        if !merged.watched.iter().any(|v| v.id == EGO) {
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
