//! Policies: the baselines that need no learning ([`baseline`]) and the networks of the
//! learning agents ([`nets`]).

pub mod actor_critic;
pub mod baseline;
pub mod dqn;
pub mod nets;
pub mod replay;
pub mod rollout;
pub mod schedule;
