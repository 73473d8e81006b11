//! On-policy rollouts of A2C and PPO: T steps of N environments, and generalized advantage
//! estimation with time-limit truncation bootstrapped (through the value of the episode's
//! last observation) and termination not.

/// Advantages and returns of one environment's T steps.
///
/// `next_values[t]` is V of the observation that followed step t: of the next step's
/// observation normally, of the episode's final observation when step t was truncated (the
/// environment has been reset since). An episode boundary (terminated or truncated) cuts the
/// advantage chain; only termination drops the bootstrap.
pub fn gae(
    rewards: &[f64],
    values: &[f64],
    next_values: &[f64],
    terminated: &[bool],
    truncated: &[bool],
    gamma: f64,
    lambda: f64,
) -> (Vec<f64>, Vec<f64>) {
    let n = rewards.len();
    let mut advantages = vec![0.0; n];
    let mut running = 0.0;
    for t in (0..n).rev() {
        let bootstrap = if terminated[t] { 0.0 } else { next_values[t] };
        let delta = rewards[t] + gamma * bootstrap - values[t];
        let continues = !(terminated[t] || truncated[t]);
        running = delta + if continues { gamma * lambda * running } else { 0.0 };
        advantages[t] = running;
    }
    let returns = advantages.iter().zip(values).map(|(a, v)| a + v).collect();
    (advantages, returns)
}

/// One rollout in step-major order: entry `t * envs + e` is step t of environment e.
#[derive(Debug, Default)]
pub struct Rollout {
    pub envs: usize,
    pub observations: Vec<tch::Tensor>,
    pub actions: Vec<i64>,
    pub log_probs: Vec<f64>,
    pub values: Vec<f64>,
    pub rewards: Vec<f64>,
    pub next_values: Vec<f64>,
    pub terminated: Vec<bool>,
    pub truncated: Vec<bool>,
}

impl Rollout {
    pub fn new(envs: usize) -> Rollout {
        Rollout { envs, ..Rollout::default() }
    }

    pub fn steps(&self) -> usize {
        self.rewards.len() / self.envs.max(1)
    }

    /// Advantages and returns of every entry, environment by environment.
    pub fn advantages(&self, gamma: f64, lambda: f64) -> (Vec<f64>, Vec<f64>) {
        let (t, n) = (self.steps(), self.envs);
        let (mut adv, mut ret) = (vec![0.0; t * n], vec![0.0; t * n]);
        for e in 0..n {
            let column = |v: &[f64]| (0..t).map(|s| v[s * n + e]).collect::<Vec<_>>();
            let flags = |v: &[bool]| (0..t).map(|s| v[s * n + e]).collect::<Vec<_>>();
            let (a, r) = gae(
                &column(&self.rewards),
                &column(&self.values),
                &column(&self.next_values),
                &flags(&self.terminated),
                &flags(&self.truncated),
                gamma,
                lambda,
            );
            for s in 0..t {
                adv[s * n + e] = a[s];
                ret[s * n + e] = r[s];
            }
        }
        (adv, ret)
    }

    pub fn clear(&mut self) {
        *self = Rollout::new(self.envs);
    }
}
