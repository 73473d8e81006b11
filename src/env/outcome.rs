//! How an episode ended: exactly one outcome each (DESIGN.md §5).

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The ego collided (terminated).
    Collision,
    /// The ego reached its goal within the time limit (terminated).
    Success,
    /// The time limit passed with neither (truncated).
    Frozen,
    /// Frozen, while a collision between other vehicles obstructed the ego's way: during the
    /// episode two other vehicles collided on an edge of the ego's route that it had not yet
    /// left, or on a junction before its last edge (truncated; counted as frozen in the
    /// study's freezing rate).
    Blocked,
    /// SUMO died or the connection broke: recorded, excluded from rates.
    SimError,
}

impl Outcome {
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Collision => "collision",
            Outcome::Success => "success",
            Outcome::Frozen => "frozen",
            Outcome::Blocked => "blocked",
            Outcome::SimError => "sim_error",
        }
    }

    pub const ALL: [Outcome; 5] = [Outcome::Collision, Outcome::Success, Outcome::Frozen, Outcome::Blocked, Outcome::SimError];
}
