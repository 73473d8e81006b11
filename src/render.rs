//! Episode pictures ([`cosim_core::render`]: scenes, frames, GIFs) of cosim's policies, with
//! the attention lines of attention agents.

use rand::SeedableRng;

use crate::agent::policy::{Policy, player_failed};
use crate::env::{EnvError, JunctionEnv};
pub use cosim_core::render::{FRAME, Frame, Output, Scene};

/// Plays one episode of `seed` with `policy` and records a frame per decision, plus the last.
pub fn record(
    env: &mut JunctionEnv,
    policy: &mut Policy,
    seed: u64,
) -> Result<Vec<Frame>, EnvError> {
    let actions = env.scenario().scenario.actions.set.clone();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (mut obs, _) = env.reset(seed)?;
    let (mut frames, mut reward, mut time) = (Vec::new(), 0.0, 0.0);
    loop {
        let vehicles = env.vehicles()?;
        let speed = env.ego().map_or(0.0, |e| e.speed);
        let action = policy.act(&actions, &obs, &mut rng).map_err(player_failed)?;
        let attention = policy
            .attention(&obs)
            .map(|heads| {
                heads
                    .into_iter()
                    .map(|w| {
                        obs.ids
                            .iter()
                            .zip(w)
                            .filter_map(|(id, w)| id.clone().map(|id| (id, w)))
                            .collect()
                    })
                    .collect()
            })
            .unwrap_or_default();
        frames.push(Frame {
            time_s: time,
            action: format!("{:?}", actions[action]),
            ego_speed_mps: speed,
            reward_so_far: reward,
            outcome: None,
            vehicles,
            attention,
            observation: Some(obs.clone()),
        });
        let step = env.step(action)?;
        reward += step.reward;
        time = step.info.time_s;
        obs = step.obs;
        if step.terminated || step.truncated {
            frames.push(Frame {
                time_s: time,
                action: "–".into(),
                ego_speed_mps: step.info.ego_speed_mps,
                reward_so_far: reward,
                outcome: step.info.outcome.map(|o| o.as_str().to_owned()),
                vehicles: env.vehicles()?,
                attention: Vec::new(),
                observation: None,
            });
            return Ok(frames);
        }
    }
}
