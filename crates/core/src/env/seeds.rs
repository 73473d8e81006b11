//! The episodes' seeds. Training episodes count up from the run seed; test episodes come from
//! a fixed list per (run seed, trial, episode) that every policy shares, so all see the same
//! traffic; the two never meet for run seeds below 2^20, and they start from disjoint halves
//! of the state pool ([`super::pool`]).

/// Test seeds are this and above; training seeds (for run seeds below 2^20) below it.
pub const TEST_SEEDS_FROM: u64 = 1 << 40;

/// The seed of training episode `episode` of the run with seed `seed`.
pub fn train_seed(seed: u64, episode: u64) -> u64 {
    seed.wrapping_mul(1 << 20) + episode
}

/// The seed of test episode `episode` of trial `trial` (2^40 and up).
pub fn test_seed(seed: u64, trial: u32, episodes_per_trial: u64, episode: u64) -> u64 {
    TEST_SEEDS_FROM + seed.wrapping_mul(1 << 24) + u64::from(trial) * episodes_per_trial + episode
}

/// Whether `seed` is a test episode's.
pub fn is_test_seed(seed: u64) -> bool {
    seed >= TEST_SEEDS_FROM
}
