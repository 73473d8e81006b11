//! The DQN gradient step against a plain reference of its maths: the Q-networks written out
//! from the var store's named variables as rl-agents computes them (Q, K and V projected for
//! every row, softmax then NaN → 0), three separate forwards, libtorch's own Adam and a clamp
//! of each parameter's gradient. On the same weights and batches the learner's loss and
//! updated weights must equal the reference's.

use std::collections::HashMap;

use cosim::agent::dqn::{Dqn, DqnConfig, QNetKind, double_dqn_target};
use cosim::agent::flat::GradientClip;
use cosim::agent::replay::Batch;
use tch::nn::{self, OptimizerConfig};
use tch::{Device, Kind, Tensor};

const ROWS: i64 = 15;
const FEATURES: i64 = 7;
const ACTIONS: i64 = 3;
const BATCH: i64 = 64;

type Vars = HashMap<String, Tensor>;

fn linear(vars: &Vars, name: &str, x: &Tensor) -> Tensor {
    let bias = vars.get(&format!("{name}.bias"));
    x.linear(&vars[&format!("{name}.weight")], bias)
}

/// `layers` linear layers named `{prefix}layer{i}`, ReLU after each (after the last when
/// `relu_last`).
fn mlp(vars: &Vars, prefix: &str, layers: usize, relu_last: bool, x: &Tensor) -> Tensor {
    (0..layers).fold(x.shallow_clone(), |x, i| {
        let y = linear(vars, &format!("{prefix}layer{i}"), &x);
        if i + 1 < layers || relu_last { y.relu() } else { y }
    })
}

/// rl-agents' multi-head attention of `queries` over `all` under `name`, absent rows masked.
fn attention(vars: &Vars, name: &str, queries: &Tensor, all: &Tensor, absent: &Tensor) -> Tensor {
    let heads = 2;
    let (b, q, f) = queries.size3().unwrap();
    let n = all.size()[1];
    let split = |x: Tensor| {
        let rows = x.size()[1];
        x.view([b, rows, heads, f / heads]).permute([0, 2, 1, 3])
    };
    let query = split(linear(vars, &format!("{name}.query"), queries));
    let key = split(linear(vars, &format!("{name}.key"), all));
    let value = split(linear(vars, &format!("{name}.value"), all));
    let scores = query.matmul(&key.transpose(-2, -1)) / ((f / heads) as f64).sqrt();
    let weights = scores
        .masked_fill(&absent.view([b, 1, 1, n]), f64::NEG_INFINITY)
        .softmax(-1, Kind::Float)
        .nan_to_num(0.0, 0.0, 0.0);
    let out = weights.matmul(&value).permute([0, 2, 1, 3]).contiguous().view([b, q, f]);
    linear(vars, &format!("{name}.combine"), &out)
}

/// The Q-values of `x` (`[batch, rows, features]`).
fn q_values(kind: QNetKind, vars: &Vars, x: &Tensor) -> Tensor {
    if kind == QNetKind::Mlp {
        return mlp(vars, "", 3, false, &x.flatten(1, -1));
    }
    let absent = x.select(2, 0).lt(0.5);
    let ego = mlp(vars, "ego_embedding.", 2, true, &x.narrow(1, 0, 1));
    let others = mlp(vars, "others_embedding.", 2, true, &x.narrow(1, 1, ROWS - 1));
    let mut all = Tensor::cat(&[ego, others], 1);
    if kind == QNetKind::MultiQuery {
        all = (attention(vars, "self_attention", &all, &all, &absent) + &all) / 2.0;
    }
    let ego = all.narrow(1, 0, 1);
    let out = (attention(vars, "ego_attention", &ego, &all, &absent) + &ego) / 2.0;
    let combined = out.squeeze_dim(1).layer_norm(
        [64],
        Some(&vars["norm.weight"]),
        Some(&vars["norm.bias"]),
        1e-5,
        true,
    );
    mlp(vars, "output.", 3, false, &combined)
}

/// The reference learner: its own copies of the online and target weights, tch's Adam.
struct Reference {
    kind: QNetKind,
    vs: nn::VarStore,
    target: Vars,
    optimizer: nn::Optimizer,
}

/// A var store holding copies of `vars` under the same names.
fn var_store(vars: &Vars) -> nn::VarStore {
    let vs = nn::VarStore::new(Device::Cpu);
    for (name, value) in vars {
        let mut path: Vec<&str> = name.split('.').collect();
        let last = path.pop().unwrap();
        let p = path.iter().fold(vs.root(), |p, s| p / *s);
        let _ = p.var_copy(last, value);
    }
    vs
}

fn copies(vars: &Vars) -> Vars {
    vars.iter().map(|(k, v)| (k.clone(), v.detach().copy())).collect()
}

impl Reference {
    fn new(kind: QNetKind, dqn: &Dqn) -> Reference {
        let vars = dqn.var_store().variables();
        let vs = var_store(&vars);
        let optimizer = nn::Adam::default().build(&vs, DqnConfig::default().learning_rate).unwrap();
        Reference { kind, vs, target: copies(&vars), optimizer }
    }

    fn step(&mut self, batch: &Batch, config: &DqnConfig, gradient_steps: u64) -> f64 {
        let vars = self.vs.variables();
        let target = tch::no_grad(|| {
            double_dqn_target(
                &batch.rewards,
                &batch.terminated,
                &q_values(self.kind, &vars, &batch.next_obs()),
                &q_values(self.kind, &self.target, &batch.next_obs()),
                config.gamma,
            )
        });
        let q = q_values(self.kind, &vars, &batch.obs())
            .gather(1, &batch.actions.unsqueeze(1), false)
            .squeeze_dim(1);
        let loss = q.mse_loss(&target, tch::Reduction::Mean);
        let GradientClip::Elementwise(clamp) = config.gradient_clip else {
            panic!("rl-agents' DQN clamps elementwise")
        };
        self.optimizer.backward_step_clip(&loss, clamp);
        if gradient_steps.is_multiple_of(config.target_update) {
            self.target = copies(&self.vs.variables());
        }
        loss.double_value(&[])
    }
}

/// A batch of random transitions; each observation has its ego and a random number of others
/// present (presence 1 in column 0, the absent rows all zero).
fn batch(seed: i64) -> Batch {
    tch::manual_seed(seed);
    let f = (Kind::Float, Device::Cpu);
    let states = |n: i64| {
        let present = Tensor::randint(ROWS, [n, 1, 1], (Kind::Int64, Device::Cpu));
        let rows = Tensor::arange(ROWS, (Kind::Int64, Device::Cpu)).view([1, ROWS, 1]);
        let presence = rows.le_tensor(&present).to_kind(Kind::Float);
        let x = Tensor::rand([n, ROWS, FEATURES], f) * 2.0 - 1.0;
        Tensor::cat(&[presence.shallow_clone(), x.narrow(2, 1, FEATURES - 1)], 2) * presence
    };
    Batch {
        states: states(2 * BATCH),
        actions: Tensor::randint(ACTIONS, [BATCH], (Kind::Int64, Device::Cpu)),
        rewards: Tensor::rand([BATCH], f) * 2.0 - 1.0,
        terminated: Tensor::rand([BATCH], f).lt(0.2).to_kind(Kind::Float),
    }
}

fn largest_difference(a: &Vars, b: &Vars) -> (String, f64) {
    a.iter()
        .map(|(name, x)| (name.clone(), (x - &b[name]).abs().max().double_value(&[])))
        .max_by(|x, y| x.1.total_cmp(&y.1))
        .unwrap()
}

#[test]
fn the_dqn_step_equals_the_reference_maths_within_1e_5() {
    // A target copy after the second step, so the third bootstraps from copied weights.
    let config = DqnConfig { target_update: 2, ..DqnConfig::default() };
    for kind in [QNetKind::Mlp, QNetKind::Attention, QNetKind::MultiQuery] {
        let mut dqn = Dqn::new(kind, config.clone(), [ROWS, FEATURES], ACTIONS, 3).unwrap();
        let mut reference = Reference::new(kind, &dqn);
        for step in 1..=4 {
            let batch = batch(step);
            let loss = dqn.learn(&batch).double_value(&[]);
            let expected = reference.step(&batch, &config, step as u64);
            assert!((loss - expected).abs() < 1e-5, "{kind:?} step {step}: {loss} vs {expected}");
            let (name, difference) =
                largest_difference(&dqn.var_store().variables(), &reference.vs.variables());
            assert!(difference < 1e-5, "{kind:?} step {step}: {name} off by {difference}");
        }
    }
}

#[test]
fn a_reloaded_dqn_gives_the_same_q_values_and_keeps_learning() {
    let dir = tempfile::tempdir().unwrap();
    for kind in [QNetKind::Mlp, QNetKind::Attention, QNetKind::MultiQuery] {
        let config = DqnConfig::default();
        let mut dqn = Dqn::new(kind, config.clone(), [ROWS, FEATURES], ACTIONS, 4).unwrap();
        let _ = dqn.learn(&batch(1));
        let path = dir.path().join(format!("{kind:?}.safetensors"));
        dqn.var_store().save(&path).unwrap();
        let mut reloaded = Dqn::new(kind, config, [ROWS, FEATURES], ACTIONS, 5).unwrap();
        reloaded.load_weights(&path).unwrap();
        let x = batch(2).obs();
        let q = |d: &Dqn| tch::no_grad(|| d.network().forward(&x));
        assert_eq!(q(&dqn), q(&reloaded), "{kind:?}: the same Q-values after loading");
        // The learner trains the loaded weights: a step moves what the network computes.
        let _ = reloaded.learn(&batch(3));
        assert!(q(&dqn) != q(&reloaded), "{kind:?}: a step after loading changes the network");
    }
}
