//! Schedules over training progress: DQN's exploration rate (rl-agents' exponential,
//! stable-baselines 2's linear) and the linear decay of PPO's learning rate and clip range.

use serde::{Deserialize, Serialize};

/// ε(t) = end + (start − end) · exp(−t / decay_steps), t in environment steps (the study's
/// 0.05 + 0.95 · exp(−t / 15000)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Exponential {
    pub start: f64,
    pub end: f64,
    pub decay_steps: f64,
}

impl Exponential {
    pub fn at(&self, t: u64) -> f64 {
        self.end + (self.start - self.end) * (-(t as f64) / self.decay_steps).exp()
    }
}

/// ε(t) = start + min(t / steps, 1) · (end − start), t in environment steps (stable-baselines
/// 2's `LinearSchedule` over `exploration_fraction` of the planned steps).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearDecay {
    pub start: f64,
    pub end: f64,
    pub steps: f64,
}

impl LinearDecay {
    pub fn at(&self, t: u64) -> f64 {
        self.start + (t as f64 / self.steps).min(1.0) * (self.end - self.start)
    }
}

/// DQN's exploration rate; in a file, told apart by its keys (`decay_steps` or `steps`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Exploration {
    Exponential(Exponential),
    Linear(LinearDecay),
}

impl Exploration {
    pub fn at(&self, t: u64) -> f64 {
        match self {
            Exploration::Exponential(e) => e.at(t),
            Exploration::Linear(l) => l.at(t),
        }
    }
}

/// A value decayed linearly from `start` to 0 over training: `start · (1 − progress)`.
pub fn linear(start: f64, progress: f64) -> f64 {
    start * (1.0 - progress.clamp(0.0, 1.0))
}
