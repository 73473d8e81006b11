//! The environment's own loop: whole episodes of a random policy, resets included, alone and
//! as vectors stepped in step (as A2C and PPO step them).

use std::time::Instant;

use rand::RngExt;

use crate::agent::baseline::Baseline;
use crate::agent::policy::Policy;
use crate::env::JunctionEnv;
use crate::env::vector::VecEnv;

/// Decisions per second of a vector of environments stepped in step, as A2C and PPO step
/// them: `rounds` rounds of a random action for every member at once, a member whose
/// episode ended starting its next one (member `i` of `n` plays seeds `i`, `i + n`, …, each
/// prefetched) before the next round. `seed` is the next round of seeds.
pub(super) fn vector_rate(
    envs: &mut VecEnv,
    rounds: u64,
    actions: usize,
    rng: &mut rand_chacha::ChaCha8Rng,
    seed: &mut u64,
) -> anyhow::Result<f64> {
    let n = envs.len() as u64;
    // Member i's next episode (its seed), and whether it is to start it before this round.
    let mut seeds: Vec<u64> = (0..n).map(|i| *seed + i).collect();
    let mut over = vec![true; n as usize];
    let started = Instant::now();
    for _ in 0..rounds {
        let starts: Vec<Option<(u64, u64)>> =
            seeds.iter().zip(&over).map(|(&s, &start)| start.then_some((s, s + n))).collect();
        if starts.iter().any(Option::is_some) {
            for reset in envs.reset_some(&starts).into_iter().flatten() {
                reset?;
            }
            for (next, &start) in seeds.iter_mut().zip(&over) {
                if start {
                    *next += n;
                }
            }
        }
        let choice: Vec<usize> = (0..n).map(|_| rng.random_range(0..actions)).collect();
        for (i, answer) in envs.step(&choice).into_iter().enumerate() {
            over[i] = answer?.1.is_some();
        }
    }
    // The next repetition starts where this one ended.
    *seed = seeds.iter().copied().max().unwrap_or(*seed) + 1;
    Ok((rounds * n) as f64 / started.elapsed().as_secs_f64())
}

/// Decisions per second of the environment itself, as highway-env's figure is measured:
/// whole episodes of a random player, resets included, until `n` decisions (seeds from
/// `seed` on).
pub(super) fn env_rate(env: &mut JunctionEnv, n: u64, seed: &mut u64) -> anyhow::Result<f64> {
    let actions = env.scenario().scenario.actions.set.clone();
    let mut random = Policy::Baseline(Baseline::Random);
    let (started, mut decisions) = (Instant::now(), 0);
    while decisions < n {
        let played = env.play_then(*seed, Some(*seed + 1), &mut random.playing(&actions, *seed))?;
        *seed += 1;
        decisions += u64::from(played.summary.steps);
    }
    Ok(decisions as f64 / started.elapsed().as_secs_f64())
}
