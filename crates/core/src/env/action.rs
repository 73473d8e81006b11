//! The discrete actions as SUMO commands: FASTER and SLOWER move the target-speed index over
//! the scenario's target speeds (the ego then tracks its target within its acceleration
//! limits), LANE_LEFT and LANE_RIGHT change lanes as commanded (held for one decision), IDLE
//! keeps everything as it is.

use crate::backend::{Control, VehicleState};
use crate::scenario::{Action, Actions};
use crate::sumo::net::Net;
pub use crate::sumo::net::edge_of;

/// The ego's id in every episode.
pub const EGO: &str = "ego";

/// The ego's target speed and how actions move it.
#[derive(Debug, Clone)]
pub struct Driver {
    actions: Vec<Action>,
    speeds: Vec<f64>,
    target: usize,
}

impl Driver {
    /// Starts with the target speed nearest to `speed` (as highway-env's MDP vehicles do).
    pub fn new(actions: &Actions, speed: f64) -> Driver {
        let target = (0..actions.target_speeds_mps.len())
            .min_by(|a, b| {
                (actions.target_speeds_mps[*a] - speed)
                    .abs()
                    .total_cmp(&(actions.target_speeds_mps[*b] - speed).abs())
            })
            .unwrap_or(0);
        Driver { actions: actions.set.clone(), speeds: actions.target_speeds_mps.clone(), target }
    }

    pub fn target_index(&self) -> usize {
        self.target
    }

    pub fn target_speed(&self) -> f64 {
        self.speeds[self.target]
    }

    pub fn top_index(&self) -> usize {
        self.speeds.len() - 1
    }

    /// The action of an index, or `None` when out of range.
    pub fn action(&self, index: usize) -> Option<Action> {
        self.actions.get(index).copied()
    }

    /// The commands for `action` given the ego's state now; lane changes last `period_s`.
    pub fn act(
        &mut self,
        action: Action,
        ego: &VehicleState,
        net: &Net,
        period_s: f64,
    ) -> Vec<Control> {
        let id = EGO.to_owned();
        match action {
            Action::Idle => Vec::new(),
            Action::Faster | Action::Slower => {
                let before = self.target;
                self.target = match action {
                    Action::Faster => (self.target + 1).min(self.top_index()),
                    _ => self.target.saturating_sub(1),
                };
                // SUMO keeps a commanded speed until the next command: at either end of the
                // range there is nothing to send (and one round trip less).
                if self.target == before {
                    Vec::new()
                } else {
                    vec![Control::SetSpeed { id, speed: self.target_speed() }]
                }
            }
            Action::LaneLeft | Action::LaneRight => {
                let lanes = lane_count(net, &ego.lane);
                let to = ego.lane_index + if action == Action::LaneLeft { 1 } else { -1 };
                // No lane there (or on a junction, where lanes cannot be changed): nothing.
                if ego.lane.starts_with(':') || to < 0 || to >= lanes as i32 {
                    Vec::new()
                } else {
                    vec![Control::ChangeLane { id, lane: to as i8, duration: period_s }]
                }
            }
        }
    }
}

/// How many lanes the edge of `lane` has.
pub fn lane_count(net: &Net, lane: &str) -> usize {
    net.edges.get(edge_of(lane)).map_or(1, |e| e.lanes.len())
}
