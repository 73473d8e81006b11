//! The learners on hand-computed values and on a small deterministic task whose optimum is
//! known: a corridor of states 0..N where only walking right reaches the goal.

use cosim::agent::dqn::{Dqn, DqnConfig, QNetKind, double_dqn_target};
use cosim::agent::schedule::{Exponential, linear};
use tch::Tensor;

const ROWS: i64 = 3;
const FEATURES: i64 = 7;

/// The corridor: start at 0; action 1 walks right, action 0 left (not below 0); reaching
/// `LENGTH` ends the episode with reward 1 (terminated); after `LIMIT` steps it is truncated.
/// The observation's ego row holds presence and the position; a "goal" vehicle row holds
/// presence and the goal's position; the last row is absent.
struct Corridor {
    at: i64,
    steps: i64,
}

const LENGTH: i64 = 5;
const LIMIT: i64 = 3 * LENGTH;

impl Corridor {
    fn obs(&self) -> Tensor {
        let mut v = vec![0f32; (ROWS * FEATURES) as usize];
        v[0] = 1.0;
        v[1] = self.at as f32 / LENGTH as f32;
        v[FEATURES as usize] = 1.0;
        v[FEATURES as usize + 1] = 1.0;
        Tensor::from_slice(&v).view([ROWS, FEATURES])
    }

    fn step(&mut self, action: i64) -> (f64, bool, bool) {
        self.at = if action == 1 { self.at + 1 } else { (self.at - 1).max(0) };
        self.steps += 1;
        let terminated = self.at == LENGTH;
        (if terminated { 1.0 } else { 0.0 }, terminated, !terminated && self.steps >= LIMIT)
    }
}

fn greedy_episode(dqn: &mut Dqn) -> (f64, i64) {
    let mut env = Corridor { at: 0, steps: 0 };
    let mut total = 0.0;
    loop {
        let (r, terminated, truncated) = env.step(dqn.act(&env.obs(), false));
        total += r;
        if terminated || truncated {
            return (total, env.steps);
        }
    }
}

#[test]
fn each_q_network_learns_the_corridor_with_double_dqn() {
    for kind in [QNetKind::Mlp, QNetKind::Attention, QNetKind::MultiQuery] {
        let config = DqnConfig {
            batch_size: 32,
            buffer_size: 2_000,
            target_update: 50,
            exploration: Exponential { start: 1.0, end: 0.05, decay_steps: 400.0 },
            ..DqnConfig::default()
        };
        let mut dqn = Dqn::new(kind, config, [ROWS, FEATURES], 2, 1).unwrap();
        let mut solved_at = None;
        for episode in 0..400 {
            let mut env = Corridor { at: 0, steps: 0 };
            loop {
                let obs = env.obs();
                let action = dqn.act(&obs, true);
                let (reward, terminated, truncated) = env.step(action);
                dqn.observe(&obs, action, reward, &env.obs(), terminated);
                if terminated || truncated {
                    break;
                }
            }
            if episode % 10 == 9 && greedy_episode(&mut dqn) == (1.0, LENGTH) {
                solved_at = Some(dqn.env_steps);
                break;
            }
        }
        let steps = solved_at.unwrap_or_else(|| panic!("{kind:?}: the greedy policy never walked straight to the goal"));
        assert!(steps <= 5_000, "{kind:?}: solved after {steps} environment steps");
        // The optimum: return 1 in exactly LENGTH steps.
        assert_eq!(greedy_episode(&mut dqn), (1.0, LENGTH), "{kind:?}");
        assert!(dqn.gradient_steps > 0 && dqn.gradient_steps <= dqn.env_steps);
    }
}

#[test]
fn double_dqn_target_on_a_hand_computed_batch() {
    let rewards = Tensor::from_slice(&[1.0f32, 0.0, -1.0]);
    let terminated = Tensor::from_slice(&[0.0f32, 1.0, 0.0]);
    // The online network picks the action; the target network values it.
    let online = Tensor::from_slice(&[0.1f32, 0.9, 2.0, 1.0, 0.0, 5.0]).view([3, 2]);
    let target = Tensor::from_slice(&[10.0f32, 20.0, 30.0, 40.0, 50.0, 60.0]).view([3, 2]);
    let y = double_dqn_target(&rewards, &terminated, &online, &target, 0.5);
    // Row 0: argmax online = 1 → 1 + 0.5 · 20; row 1: terminated → 0; row 2: argmax = 1 → −1 + 0.5 · 60.
    assert_eq!(Vec::<f32>::try_from(y).unwrap(), [11.0, 0.0, 29.0]);
}

#[test]
fn schedules() {
    let eps = DqnConfig::default().exploration;
    assert_eq!(eps.at(0), 1.0);
    assert!((eps.at(15_000) - (0.05 + 0.95 * (-1f64).exp())).abs() < 1e-12);
    assert!((eps.at(1_000_000) - 0.05).abs() < 1e-9);
    assert_eq!((linear(5e-4, 0.0), linear(5e-4, 0.5), linear(5e-4, 1.0), linear(0.1, 2.0)), (5e-4, 2.5e-4, 0.0, 0.0));
}
