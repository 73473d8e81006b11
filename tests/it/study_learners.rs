//! The learners as the study's libraries ran them: initialisation (PyTorch's default for
//! rl-agents, orthogonal for stable-baselines 2's actor-critics, Glorot for its DQN),
//! TensorFlow's RMSProp, PPO2's clipped value loss and advantage normalisation, the replay's
//! sampling, and stable-baselines 2's DQN schedule (learning starts, target period, ε).

use cosim::agent::actor_critic::{
    OnPolicy, OnPolicyConfig, OptimizerKind, ValueLoss, normalized_advantages, value_loss,
};
use cosim::agent::best::{BestRule, BestTracker};
use cosim::agent::dqn::{Dqn, DqnConfig, QNetKind, TargetPeriod, TdLoss};
use cosim::agent::flat::{FlatParams, GradientClip, RmsPropTf};
use cosim::agent::nets::{ActorCritic, AttentionConfig, QNet, parameter_count};
use cosim::agent::replay::{Replay, Sampling};
use cosim::agent::{AgentConfig, Algo, TestedCheckpoint};
use rand::SeedableRng;
use tch::nn::VarStore;
use tch::{Device, Kind, Tensor};

const ROWS: i64 = 15;
const FEATURES: i64 = 7;

fn random_observations(batch: i64) -> Tensor {
    Tensor::rand([batch, ROWS, FEATURES], (Kind::Float, Device::Cpu)) * 2.0 - 1.0
}

fn variables(vs: &VarStore) -> Vec<(String, Tensor)> {
    let mut v: Vec<(String, Tensor)> = vs.variables().into_iter().collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

fn largest(t: &Tensor) -> f64 {
    t.abs().max().double_value(&[])
}

/// W·Wᵀ (rows ≤ columns) or Wᵀ·W, which an orthogonal init with gain g makes g²·I.
fn gram(w: &Tensor) -> Tensor {
    let [rows, cols] = w.size()[..] else { panic!("a matrix") };
    if rows <= cols { w.matmul(&w.tr()) } else { w.tr().matmul(w) }
}

#[test]
fn rl_agents_networks_start_from_pytorchs_default_linear_init() {
    tch::manual_seed(7);
    let vs = VarStore::new(Device::Cpu);
    let _mlp = QNet::mlp(&(vs.root() / "mlp"), ROWS, FEATURES, &[128, 128], 3);
    let attention = AttentionConfig {
        features: FEATURES,
        embedding: 64,
        heads: 2,
        output_hidden: 64,
        actions: 3,
        multi_query: true,
        presence_index: 0,
    };
    let _attention = QNet::attention(&(vs.root() / "attention"), attention);
    let mut checked = 0;
    for (name, value) in variables(&vs) {
        if name.contains("norm") {
            continue;
        }
        // A weight is [out, in]; a bias takes the bound of its layer's weight.
        let fan_in = if name.ends_with("bias") {
            let weight = name.replace("bias", "weight");
            vs.variables()[&weight].size()[1]
        } else {
            value.size()[1]
        };
        let bound = 1.0 / (fan_in as f64).sqrt();
        let largest = largest(&value);
        assert!(largest <= bound + 1e-6, "{name}: |w| up to {largest}, PyTorch's bound {bound}");
        if value.numel() >= 64 {
            // Uniform on ±bound: its largest draw of 64 or more is near the bound.
            assert!(largest > 0.9 * bound, "{name}: {largest} far inside the bound {bound}");
        }
        checked += 1;
    }
    assert!(checked >= 20, "{checked} variables checked");
}

#[test]
fn sb2_actor_critics_start_orthogonal_and_near_uniform() {
    tch::manual_seed(3);
    let vs = VarStore::new(Device::Cpu);
    let net = ActorCritic::new(&vs.root(), ROWS * FEATURES, &[64, 64], 3);
    let vars = vs.variables();
    let identity_times = |name: &str, gain: f64| {
        let g = gram(&vars[name]);
        let n = g.size()[0];
        let expected = Tensor::eye(n, (Kind::Float, Device::Cpu)) * gain * gain;
        let off = largest(&(g - expected));
        assert!(off < 1e-4 * gain * gain.max(1.0) + 1e-6, "{name}: W·Wᵀ off gain² I by {off}");
    };
    for stream in ["policy", "value"] {
        identity_times(&format!("{stream}.layer0.weight"), 2f64.sqrt());
        identity_times(&format!("{stream}.layer1.weight"), 2f64.sqrt());
    }
    identity_times("policy.layer2.weight", 0.01);
    identity_times("value.layer2.weight", 1.0);
    for (name, value) in &vars {
        if name.ends_with("bias") {
            assert_eq!(largest(value), 0.0, "{name}: biases start at zero");
        }
    }
    let (logits, _) = tch::no_grad(|| net.forward(&random_observations(256)));
    let spread = logits.std(true).double_value(&[]);
    assert!(spread < 0.05, "initial logits spread {spread}: the first policy is near uniform");
    // The learners build the same network.
    for config in [OnPolicyConfig::a2c(), OnPolicyConfig::ppo()] {
        let learner = OnPolicy::new(config, [ROWS, FEATURES], 3, 1000, 1).unwrap();
        let spread = learner.logits(&random_observations(256)).std(true).double_value(&[]);
        assert!(spread < 0.05, "a fresh learner's logits spread {spread}");
    }
}

#[test]
fn sb2_dqn_is_a_dueling_mlp_with_glorot_weights() {
    tch::manual_seed(5);
    let vs = VarStore::new(Device::Cpu);
    let net = QNet::dueling(&vs.root(), ROWS, FEATURES, &[64, 64], 3);
    assert_eq!(parameter_count(&vs), (105 * 64 + 64 + 64 * 64 + 64) * 2 + (64 * 3 + 3) + (64 + 1));
    for (name, value) in variables(&vs) {
        if name.ends_with("bias") {
            assert_eq!(largest(&value), 0.0, "{name}: zero biases");
        } else {
            let [out, fan_in] = value.size()[..] else { panic!() };
            let bound = (6.0 / (fan_in + out) as f64).sqrt();
            let largest = largest(&value);
            assert!(
                largest <= bound + 1e-6 && largest > 0.8 * bound,
                "{name}: {largest} / {bound}"
            );
        }
    }
    let QNet::Dueling { advantage, value } = &net else { panic!("a dueling network") };
    let x = random_observations(4);
    let flat = x.flatten(1, -1);
    let (a, v) = tch::no_grad(|| {
        (tch::nn::Module::forward(advantage, &flat), tch::nn::Module::forward(value, &flat))
    });
    let expected = &v + &a - a.mean_dim(-1, true, Kind::Float);
    let q = tch::no_grad(|| net.forward(&x));
    assert!(largest(&(q - expected)) < 1e-6, "Q = V + A − mean(A)");
}

#[test]
fn tensorflow_rmsprop_on_two_hand_computed_steps() {
    let params = Tensor::from_slice(&[1.0f32, -2.0]);
    let mut rmsprop = RmsPropTf::new(&params, 0.1, 0.99, 1e-5);
    let mut after = Vec::new();
    for g in [[0.5f32, 1.0], [-0.2, 0.3]] {
        rmsprop.step(&params, &Tensor::from_slice(&g));
        after.push(Vec::<f32>::try_from(&params).unwrap());
    }
    // s₀ = 1; s ← 0.99 s + 0.01 g²; p ← p − 0.1 g / √(s + 1e-5), computed by hand.
    let expected = [[0.949_811_7f32, -2.099_999_5], [0.969_984_04, -2.130_136_8]];
    for (got, want) in after.iter().zip(expected) {
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-6, "{after:?} against {expected:?}");
        }
    }
    assert_eq!(OnPolicyConfig::a2c().optimizer, OptimizerKind::RmsPropTf);
}

#[test]
fn ppo2s_clipped_value_loss_and_population_std_on_a_hand_batch() {
    let values = Tensor::from_slice(&[1.0f32, 2.0, 0.0]);
    let old = Tensor::from_slice(&[0.5f32, 2.5, 0.0]);
    let returns = Tensor::from_slice(&[2.0f32, 1.0, 1.0]);
    // V_clip = old + clip(V − old, ±0.2) = [0.7, 2.3, 0]; (V − R)² = [1, 1, 1];
    // (V_clip − R)² = [1.69, 1.69, 1]; ½ · mean(max) = ½ · 4.38 / 3 = 0.73.
    let clipped = value_loss(ValueLoss::Clipped, &values, &old, &returns, Some(0.2));
    assert!((clipped.double_value(&[]) - 0.73).abs() < 1e-6, "{clipped}");
    let mse = value_loss(ValueLoss::Mse, &values, &old, &returns, None);
    assert!((mse.double_value(&[]) - 1.0).abs() < 1e-6);
    assert_eq!(OnPolicyConfig::ppo().value_loss, ValueLoss::Clipped);
    assert_eq!(OnPolicyConfig::a2c().value_loss, ValueLoss::Mse);
    // [1, 2, 3, 4]: mean 2.5, numpy's std √1.25 (not the sample std √(5/3)).
    let adv = normalized_advantages(&Tensor::from_slice(&[1.0f32, 2.0, 3.0, 4.0]));
    let first = adv.double_value(&[0]);
    assert!((first + 1.5 / 1.25f64.sqrt()).abs() < 1e-5, "{first}");
}

#[test]
fn gradient_clips_elementwise_by_global_norm_and_per_variable() {
    let vs = VarStore::new(Device::Cpu);
    let a = vs.root().zeros("a", &[3]);
    let b = vs.root().zeros("b", &[2]);
    let params = FlatParams::new(&vs);
    let loss = || {
        (&a * Tensor::from_slice(&[3.0f32, 4.0, 0.0])).sum(Kind::Float)
            + (&b * Tensor::from_slice(&[0.1f32, 0.1])).sum(Kind::Float)
    };
    let clipped = |clip| {
        let mut grad = params.gradient(&loss());
        params.clip(&mut grad, clip);
        Vec::<f32>::try_from(grad).unwrap()
    };
    let near = |got: Vec<f32>, want: [f32; 5]| {
        assert!(got.iter().zip(want).all(|(g, w)| (g - w).abs() < 1e-5), "{got:?} vs {want:?}");
    };
    // The order of the variables in the buffer is the var store's: find where `a` lies.
    let a_first = Vec::<f32>::try_from(params.gradient(&loss())).unwrap()[0] == 3.0;
    let order = |a: [f32; 3], b: [f32; 2]| {
        if a_first { [a[0], a[1], a[2], b[0], b[1]] } else { [b[0], b[1], a[0], a[1], a[2]] }
    };
    near(clipped(GradientClip::Elementwise(1.0)), order([1.0, 1.0, 0.0], [0.1, 0.1]));
    near(clipped(GradientClip::NormPerVariable(1.0)), order([0.6, 0.8, 0.0], [0.1, 0.1]));
    let norm = (25.0f32 + 0.02).sqrt();
    near(
        clipped(GradientClip::GlobalNorm(1.0)),
        order([3.0 / norm, 4.0 / norm, 0.0], [0.1 / norm, 0.1 / norm]),
    );
}

/// A replay of `n` transitions whose rewards are 0, 1, … n − 1.
fn numbered_replay(n: i64) -> Replay {
    let mut replay = Replay::new(n, &[ROWS, FEATURES]);
    let obs = Tensor::zeros([ROWS, FEATURES], (Kind::Float, Device::Cpu));
    for i in 0..n {
        replay.push(&obs, 0, i as f64, &obs, false);
    }
    replay
}

#[test]
fn rl_agents_replay_samples_without_replacement() {
    let replay = numbered_replay(8);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut repeats = 0;
    for _ in 0..20 {
        let mut without =
            Vec::<f32>::try_from(replay.sample(8, Sampling::WithoutReplacement, &mut rng).rewards)
                .unwrap();
        without.sort_by(f32::total_cmp);
        assert_eq!(without, [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0], "each transition once");
        let mut with =
            Vec::<f32>::try_from(replay.sample(8, Sampling::WithReplacement, &mut rng).rewards)
                .unwrap();
        with.sort_by(f32::total_cmp);
        with.dedup();
        repeats += usize::from(with.len() < 8);
    }
    assert!(repeats >= 18, "with replacement repeats transitions ({repeats} of 20 batches)");
    assert_eq!(DqnConfig::default().replay_sampling, Sampling::WithoutReplacement);
    assert_eq!(DqnConfig::sb2().replay_sampling, Sampling::WithReplacement);
}

#[test]
fn sb2_dqn_learns_from_step_1001_and_copies_its_target_every_500_steps() {
    let config = DqnConfig { buffer_size: 2_000, ..DqnConfig::sb2() };
    assert_eq!(
        (config.loss, config.gradient_clip, config.target_period, config.batch_size),
        (TdLoss::Huber, GradientClip::NormPerVariable(10.0), TargetPeriod::EnvSteps, 32)
    );
    let mut dqn = Dqn::new(QNetKind::Dueling, config, [ROWS, FEATURES], 3, 2).unwrap();
    let x = random_observations(8);
    let online = |d: &Dqn| tch::no_grad(|| d.network().forward(&x));
    let target = |d: &Dqn| tch::no_grad(|| d.target_network().forward(&x));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for step in 0..1_600u64 {
        let obs = random_observations(1).squeeze_dim(0);
        let next = random_observations(1).squeeze_dim(0);
        let reward = rand::RngExt::random::<f64>(&mut rng);
        dqn.observe(&obs, (step % 3) as i64, reward, &next, step % 25 == 0);
        // Stable-baselines 2 trains at num_timesteps > learning_starts (counted before the step).
        let expected_steps = step.saturating_sub(1_000);
        assert_eq!(dqn.gradient_steps, expected_steps, "after step {step}");
        if step == 1_499 {
            assert!(online(&dqn) != target(&dqn), "no copy before step 1 500");
        }
        if step == 1_500 {
            assert_eq!(online(&dqn), target(&dqn), "the copy at step 1 500");
        }
    }
    let eps = DqnConfig::sb2().exploration;
    for (t, expected) in [(0, 1.0), (400_000, 0.51), (800_000, 0.02), (5_000_000, 0.02)] {
        assert!((eps.at(t) - expected).abs() < 1e-12, "ε({t}) = {}", eps.at(t));
    }
}

#[test]
fn each_algorithm_is_tested_from_the_checkpoint_the_study_tested() {
    let tested: Vec<(&str, TestedCheckpoint)> =
        Algo::ALL.iter().map(|a| (a.name(), a.tested_checkpoint())).collect();
    use TestedCheckpoint::{Best, Last};
    assert_eq!(
        tested,
        [
            ("dqn", Best),
            ("attn-dqn", Best),
            ("multiq-dqn", Best),
            ("sb2-dqn", Last),
            ("a2c", Last),
            ("ppo", Last)
        ]
    );
    assert_eq!(AgentConfig::default().dqn_of(Algo::Sb2Dqn), &DqnConfig::sb2());
}

/// The episodes at which a tracker of `rule` saves `best` over `rewards`.
fn saves(rule: BestRule, rewards: impl Iterator<Item = f64>) -> Vec<u64> {
    let mut tracker = BestTracker::new(rule, 10_000);
    (0..).zip(rewards).filter(|&(e, r)| tracker.observe(e, r, true)).map(|(e, _)| e).collect()
}

#[test]
fn best_is_chosen_by_rl_agents_rule_unless_asked_otherwise() {
    assert_eq!(AgentConfig::default().best_rule, BestRule::RlAgents);
    // A constant reward 1: the average 1 − 0.98^(k+1) after episode k; saves at episode 50,
    // then when it is 10 % higher and 50 episodes later: 100 (0.870 > 1.1 · 0.643), 155
    // (0.957 > 1.1 · 0.870); then never (1.1 · 0.957 > 1).
    assert_eq!(saves(BestRule::RlAgents, std::iter::repeat_n(1.0, 400)), [50, 100, 155]);
    // Negative, then positive: 1.1 × a negative best is lower, so the first rise saves.
    let rising = (0..300).map(|e| if e < 100 { -1.0 } else { 2.0 });
    assert_eq!(saves(BestRule::RlAgents, rising), [50, 102, 152, 202, 252]);
    // The plain window mean: the first full window, then only a higher mean.
    assert_eq!(saves(BestRule::WindowMean, std::iter::repeat_n(1.0, 400)), [49]);
    // An untrained network is never best.
    let mut tracker = BestTracker::new(BestRule::RlAgents, 100);
    assert!(!(0..100).any(|e| tracker.observe(e, 1.0, false)));
}
