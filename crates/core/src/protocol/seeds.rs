//! The protocol's seeds. Training episodes count up from the run seed; test episodes come from
//! a fixed list per (run seed, trial, episode) that every policy shares, so all see the same
//! traffic; the two never meet for run seeds below 2^20.

/// The seed of training episode `episode` of the run with seed `seed`.
pub fn train_seed(seed: u64, episode: u64) -> u64 {
    seed.wrapping_mul(1 << 20) + episode
}

/// The seed of test episode `episode` of trial `trial` (2^40 and up).
pub fn test_seed(seed: u64, trial: u32, episodes_per_trial: u64, episode: u64) -> u64 {
    (1 << 40) + seed.wrapping_mul(1 << 24) + u64::from(trial) * episodes_per_trial + episode
}
