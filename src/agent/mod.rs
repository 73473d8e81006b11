//! Policies. Today the baselines that need no learning ([`baseline`]).

pub mod baseline;
