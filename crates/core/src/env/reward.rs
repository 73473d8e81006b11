//! The reward of one decision, term by term, as the scenario file says (the study's terms by
//! default): a collision term, a high-speed term, a lane-change term, and the arrival reward
//! that replaces the others in the decision that reaches the goal (as in highway-env);
//! optionally mapped from a range to [0, 1].

use crate::scenario::{Reward, SpeedMeasure};

/// Each term's value and their total.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RewardTerms {
    pub collision: f64,
    pub high_speed: f64,
    pub lane_change: f64,
    pub arrived: f64,
    /// The reward: the sum of the terms (or the arrival reward alone), normalised if asked.
    pub total: f64,
}

/// What the reward of a decision depends on.
pub struct Decision {
    pub crashed: bool,
    pub arrived: bool,
    /// The action was LANE_LEFT or LANE_RIGHT (possible or not).
    pub lane_change: bool,
    pub speed_mps: f64,
    pub target_index: usize,
    pub top_index: usize,
}

pub fn reward(config: &Reward, d: &Decision) -> RewardTerms {
    let speed_share = match config.high_speed_by {
        SpeedMeasure::Speed => {
            let [lo, hi] = config.high_speed_range_mps.unwrap_or([0.0, 1.0]);
            ((d.speed_mps - lo) / (hi - lo)).clamp(0.0, 1.0)
        }
        SpeedMeasure::TargetIndex => {
            if d.top_index == 0 {
                0.0
            } else {
                d.target_index as f64 / d.top_index as f64
            }
        }
        SpeedMeasure::TopTarget => f64::from(u8::from(d.target_index == d.top_index)),
    };
    let mut terms = RewardTerms {
        collision: if d.crashed { config.collision } else { 0.0 },
        high_speed: config.high_speed * speed_share,
        lane_change: if d.lane_change { config.lane_change } else { 0.0 },
        arrived: if d.arrived && !d.crashed { config.arrived } else { 0.0 },
        total: 0.0,
    };
    let raw = if d.arrived && !d.crashed {
        terms.arrived
    } else {
        terms.collision + terms.high_speed + terms.lane_change
    };
    terms.total = match config.normalize_from {
        Some([lo, hi]) => (raw - lo) / (hi - lo),
        None => raw,
    };
    terms
}
