//! Why an episode's collision or blockage happened: the ego's collision as SUMO recorded it
//! ([`CollisionCause`]), the wreck that blocked its way ([`Blockage`]), and the kinds of
//! collision the report counts ([`CollisionCause::label`]).

use crate::backend::{Collision, StepReport};
use crate::sumo::net::junction_of;

/// The ego's collision as SUMO's collision record has it.
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionCause {
    /// SUMO's type: `collision` (rear-end; the leader is the victim), `junction` (on a
    /// junction; the vehicle with right of way is the victim), `frontal` (on the opposite
    /// direction's lane), `side` (from a lane change), ...
    pub kind: String,
    /// The lane where it happened (an internal lane: on a junction).
    pub lane: String,
    /// Whether the ego was SUMO's collider (the more responsible one): the follower of a
    /// rear-end, the one without right of way on a junction, the lane changer of a side one.
    pub ego_collider: bool,
    /// Metres per second at the moment of the collision (NaN when the table lacks them).
    pub ego_speed_mps: f64,
    pub partner_speed_mps: f64,
}

/// Below this speed the ego counts as stopped when it was hit.
pub const STOPPED_MPS: f64 = 0.1;

impl CollisionCause {
    /// The cause of `collision`, which the ego (`ego`) is one side of.
    pub fn of(collision: &Collision, ego: &str) -> CollisionCause {
        let ego_collider = collision.collider == ego;
        let (ego_speed, partner_speed) = if ego_collider {
            (collision.collider_speed, collision.victim_speed)
        } else {
            (collision.victim_speed, collision.collider_speed)
        };
        CollisionCause {
            kind: collision.kind.clone(),
            lane: collision.lane.clone(),
            ego_collider,
            ego_speed_mps: ego_speed,
            partner_speed_mps: partner_speed,
        }
    }

    /// The junction it happened on, if it happened on one.
    pub fn junction(&self) -> Option<&str> {
        junction_of(&self.lane)
    }

    /// What a reader asks first: who hit whom, and how.
    pub fn label(&self) -> String {
        match (self.kind.as_str(), self.ego_collider) {
            ("collision", true) => "rear-end: ego hit the vehicle ahead".into(),
            ("collision", false) => "rear-end: ego hit from behind".into(),
            ("junction", true) => "junction: ego without right of way".into(),
            ("junction", false) => "junction: ego with right of way".into(),
            ("side", true) => "side: ego changing lanes".into(),
            ("side", false) => "side: the other changing lanes".into(),
            ("frontal", _) => "frontal".into(),
            (kind, _) => kind.to_owned(),
        }
    }

    /// Whether the ego stood (below [`STOPPED_MPS`]) when it happened.
    pub fn ego_stopped(&self) -> bool {
        self.ego_speed_mps < STOPPED_MPS
    }
}

/// The ego's collision in `report`: its partner, and the cause where SUMO's record of it is
/// in the report (`None` when SUMO listed the ego as colliding without a record of it).
pub fn ego_collision(report: &StepReport, ego: &str) -> (String, Option<CollisionCause>) {
    match report.collisions.iter().find(|c| c.collider == ego || c.victim == ego) {
        Some(c) => {
            let partner = if c.collider == ego { &c.victim } else { &c.collider };
            (partner.clone(), Some(CollisionCause::of(c, ego)))
        }
        None => {
            let partner = report.colliding.iter().find(|id| *id != ego).cloned();
            (partner.unwrap_or_default(), None)
        }
    }
}

/// A collision between other vehicles that blocked the ego's way.
#[derive(Debug, Clone, PartialEq)]
pub struct Blockage {
    /// The vehicles of the wreck, sorted, comma-separated.
    pub by: String,
    /// Seconds after the ego's departure when it happened.
    pub after_s: f64,
}
