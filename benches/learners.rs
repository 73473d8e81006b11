//! The learners' speed on the study's sizes (15 × 7 observations, 3 actions): one double-DQN
//! gradient step at batch 64 for each Q-network, and one PPO update of a full rollout
//! (4 environments × 128 steps, 4 epochs × 4 minibatches). `cargo bench --bench learners`.

use cosim::agent::actor_critic::{OnPolicy, OnPolicyConfig};
use cosim::agent::dqn::{Dqn, DqnConfig, QNetKind};
use criterion::{Criterion, criterion_group, criterion_main};
use tch::{Device, Kind, Tensor};

const SHAPE: [i64; 2] = [15, 7];

fn observation() -> Tensor {
    Tensor::rand(SHAPE, (Kind::Float, Device::Cpu))
}

fn dqn_steps(c: &mut Criterion) {
    tch::set_num_threads(1);
    for kind in [QNetKind::Mlp, QNetKind::Attention, QNetKind::MultiQuery] {
        let mut dqn = Dqn::new(kind, DqnConfig::default(), SHAPE, 3, 0).unwrap();
        for _ in 0..256 {
            dqn.observe(&observation(), 1, 0.5, &observation(), false);
        }
        let (s, s2) = (observation(), observation());
        c.bench_function(&format!("dqn_gradient_step_batch64/{kind:?}"), |b| b.iter(|| dqn.observe(&s, 0, 1.0, &s2, false)));
    }
}

fn ppo_update(c: &mut Criterion) {
    tch::set_num_threads(1);
    let config = OnPolicyConfig::ppo();
    let (envs, n_steps) = (config.envs, config.n_steps);
    let mut ppo = OnPolicy::new(config, SHAPE, 3, 1_000_000, 0).unwrap();
    let batch = Tensor::rand([envs as i64, SHAPE[0], SHAPE[1]], (Kind::Float, Device::Cpu));
    let finals: Vec<Option<Tensor>> = (0..envs).map(|_| None).collect();
    let (rewards, flags) = (vec![0.1; envs], vec![false; envs]);
    c.bench_function("ppo_update_4x128_rollout", |b| {
        b.iter(|| {
            for _ in 0..n_steps {
                ppo.act(&batch, true);
                ppo.observe(&rewards, &flags, &flags, &batch, &finals);
            }
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = dqn_steps, ppo_update
}
criterion_main!(benches);
