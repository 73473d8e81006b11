//! Policies that need no learning: `random` (uniform over the actions), `idle`, `faster`,
//! `slower` (always that action), and `sumo` (SUMO's own driver model drives the ego: the
//! safe reference; the environment then ignores the actions).

use rand::RngExt;

use crate::scenario::Action;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Baseline {
    Random,
    Idle,
    Faster,
    Slower,
    Sumo,
}

impl Baseline {
    pub fn name(self) -> &'static str {
        match self {
            Baseline::Random => "random",
            Baseline::Idle => "idle",
            Baseline::Faster => "faster",
            Baseline::Slower => "slower",
            Baseline::Sumo => "sumo",
        }
    }

    /// The action index to take among `actions`.
    pub fn act(self, actions: &[Action], rng: &mut impl rand::Rng) -> usize {
        let fixed = |a: Action| actions.iter().position(|x| *x == a).unwrap_or(0);
        match self {
            Baseline::Random => rng.random_range(0..actions.len()),
            Baseline::Idle | Baseline::Sumo => fixed(Action::Idle),
            Baseline::Faster => fixed(Action::Faster),
            Baseline::Slower => fixed(Action::Slower),
        }
    }
}
