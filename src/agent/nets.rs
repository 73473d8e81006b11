//! The networks of the study (DESIGN.md §6), on tch: the MLP Q-network, the ego-attention
//! Q-network (single query from the ego; rl-agents' EgoAttentionNetwork with a LayerNorm), its
//! multi-query variant (a self-attention layer where every row queries, first), and the
//! actor-critic MLPs of A2C and PPO. Attention networks return their attention weights per
//! head, for pictures.
//!
//! Inputs are observations as `[batch, rows, features]` tensors; the presence feature (column
//! `presence_index`) masks absent rows out of every attention.

use tch::nn::{self, Module};
use tch::{Kind, Tensor};

/// An MLP: linear layers with an activation after each hidden layer (and after the last when
/// `activate_last`).
#[derive(Debug)]
pub struct Mlp {
    layers: Vec<nn::Linear>,
    activation: Activation,
    activate_last: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Activation {
    Relu,
    Tanh,
}

impl Activation {
    fn apply(self, x: &Tensor) -> Tensor {
        match self {
            Activation::Relu => x.relu(),
            Activation::Tanh => x.tanh(),
        }
    }
}

impl Mlp {
    /// Layers of `sizes[0] → sizes[1] → … → sizes[n]`.
    pub fn new(
        p: &nn::Path<'_>,
        sizes: &[i64],
        activation: Activation,
        activate_last: bool,
    ) -> Mlp {
        let layers = sizes
            .windows(2)
            .enumerate()
            .map(|(i, w)| nn::linear(p / format!("layer{i}"), w[0], w[1], Default::default()))
            .collect();
        Mlp { layers, activation, activate_last }
    }
}

impl Module for Mlp {
    fn forward(&self, x: &Tensor) -> Tensor {
        let last = self.layers.len() - 1;
        self.layers.iter().enumerate().fold(x.shallow_clone(), |x, (i, layer)| {
            let y = x.apply(layer);
            if i < last || self.activate_last { self.activation.apply(&y) } else { y }
        })
    }
}

/// Softmax of attention `scores` over the last dimension with `absent` entities (true,
/// broadcast to `scores`) at exactly zero weight; a row whose every entity is absent gets zeros.
fn masked_softmax(scores: &Tensor, absent: &Tensor) -> Tensor {
    scores.masked_fill(absent, f64::NEG_INFINITY).internal_safe_softmax(-1, Kind::Float)
}

/// Multi-head attention projections (no biases, as in rl-agents): query, key and value
/// `[features, features]` each (saved under those names), their heads the consecutive
/// `features / heads` rows.
#[derive(Debug)]
struct Projections {
    query: nn::Linear,
    key: nn::Linear,
    value: nn::Linear,
    combine: nn::Linear,
    heads: i64,
}

impl Projections {
    fn new(p: &nn::Path<'_>, features: i64, heads: i64) -> Projections {
        let linear = |name: &str| {
            nn::linear(
                p / name,
                features,
                features,
                nn::LinearConfig { bias: false, ..Default::default() },
            )
        };
        Projections {
            query: linear("query"),
            key: linear("key"),
            value: linear("value"),
            combine: linear("combine"),
            heads,
        }
    }

    /// Self-attention of `all` (`[batch, n, features]`, every row queries) with `absent`
    /// (`[batch, n]`): the combined output `[batch, n, features]`. Q, K and V in one matmul
    /// and libtorch's fused scaled dot-product attention.
    fn attend_all(&self, all: &Tensor, absent: &Tensor) -> Tensor {
        let (b, n, f) = all.size3().expect("[batch, entities, features]");
        let weights = Tensor::cat(&[&self.query.ws, &self.key.ws, &self.value.ws], 0);
        // [3, batch, heads, n, features / heads]
        let qkv = all
            .matmul(&weights.tr())
            .view([b, n, 3, self.heads, f / self.heads])
            .permute([2, 0, 3, 1, 4]);
        let present = absent.logical_not().view([b, 1, 1, n]);
        let out = Tensor::scaled_dot_product_attention(
            &qkv.get(0),
            &qkv.get(1),
            &qkv.get(2),
            Some(present),
            0.0,
            false,
            None,
            false,
        );
        out.permute([0, 2, 1, 3]).reshape([b, n, f]).apply(&self.combine)
    }

    /// Attention of one query per batch element, from `ego` (`[batch, features]`), over
    /// `all` (`[batch, n, features]`) with `absent` (`[batch, n]`): the combined output
    /// `[batch, features]` and the weights `[batch, heads, n]`.
    ///
    /// Computed as q·(W_k x) = (W_kᵀ q)·x and Σ w (W_v x) = W_v (Σ w x) per head: the ego's
    /// query goes through the key projection and the weighted sum of the rows through the value
    /// projection once, instead of every row through both.
    fn attend_ego(&self, ego: &Tensor, all: &Tensor, absent: &Tensor) -> (Tensor, Tensor) {
        let (b, n, f) = all.size3().expect("[batch, entities, features]");
        let (h, d) = (self.heads, f / self.heads);
        // [heads, batch, d]
        let query = ego.apply(&self.query).view([b, h, d]).transpose(0, 1);
        // [batch, heads, features]
        let keyed = query.bmm(&self.key.ws.view([h, d, f])).transpose(0, 1);
        let scores = keyed.bmm(&all.transpose(1, 2)) / (d as f64).sqrt();
        let weights = masked_softmax(&scores, &absent.view([b, 1, n]));
        // [heads, batch, d] → [batch, features]
        let mixed = weights.bmm(all).transpose(0, 1);
        let out = mixed.bmm(&self.value.ws.view([h, d, f]).transpose(1, 2));
        (out.transpose(0, 1).reshape([b, f]).apply(&self.combine), weights)
    }
}

/// The attention networks' sizes.
#[derive(Debug, Clone, Copy)]
pub struct AttentionConfig {
    pub features: i64,
    pub embedding: i64,
    pub heads: i64,
    pub output_hidden: i64,
    pub actions: i64,
    /// Adds the self-attention layer where every row queries (multiQ-attention-DQN).
    pub multi_query: bool,
    /// Column of the presence feature.
    pub presence_index: i64,
}

/// The ego-attention Q-network (and its multi-query variant).
#[derive(Debug)]
pub struct EgoAttentionNet {
    ego_embedding: Mlp,
    others_embedding: Mlp,
    self_attention: Option<Projections>,
    ego_attention: Projections,
    norm: nn::LayerNorm,
    output: Mlp,
    presence_index: i64,
}

impl EgoAttentionNet {
    pub fn new(p: &nn::Path<'_>, c: AttentionConfig) -> EgoAttentionNet {
        let e = c.embedding;
        EgoAttentionNet {
            ego_embedding: Mlp::new(
                &(p / "ego_embedding"),
                &[c.features, e, e],
                Activation::Relu,
                true,
            ),
            others_embedding: Mlp::new(
                &(p / "others_embedding"),
                &[c.features, e, e],
                Activation::Relu,
                true,
            ),
            self_attention: c
                .multi_query
                .then(|| Projections::new(&(p / "self_attention"), e, c.heads)),
            ego_attention: Projections::new(&(p / "ego_attention"), e, c.heads),
            norm: nn::layer_norm(p / "norm", vec![e], Default::default()),
            output: Mlp::new(
                &(p / "output"),
                &[e, c.output_hidden, c.output_hidden, c.actions],
                Activation::Relu,
                false,
            ),
            presence_index: c.presence_index,
        }
    }

    /// Q-values `[batch, actions]` and the ego's attention weights `[batch, heads, rows]`.
    pub fn forward_with_attention(&self, x: &Tensor) -> (Tensor, Tensor) {
        let absent = x.select(2, self.presence_index).lt(0.5);
        // Each embedding in whole-batch matmuls on the observation as it lies: the others'
        // MLP over every row, whose ego row then takes the ego's own embedding.
        let ego = x.select(1, 0).apply(&self.ego_embedding);
        let all = x.apply(&self.others_embedding).slice_scatter(&ego.unsqueeze(1), 1, 0, 1, 1);
        let all = match &self.self_attention {
            Some(layer) => (layer.attend_all(&all, &absent) + &all) / 2.0,
            None => all,
        };
        let ego = all.select(1, 0);
        let (out, weights) = self.ego_attention.attend_ego(&ego, &all, &absent);
        let combined = ((out + &ego) / 2.0).apply(&self.norm);
        (combined.apply(&self.output), weights)
    }
}

/// A Q-network of either kind.
#[derive(Debug)]
pub enum QNet {
    /// On the flattened observation.
    Mlp(Mlp),
    Attention(Box<EgoAttentionNet>),
}

impl QNet {
    /// The study's MLP: (rows × features) → 128 → 128 → actions, ReLU.
    pub fn mlp(p: &nn::Path<'_>, rows: i64, features: i64, hidden: &[i64], actions: i64) -> QNet {
        let mut sizes = vec![rows * features];
        sizes.extend_from_slice(hidden);
        sizes.push(actions);
        QNet::Mlp(Mlp::new(p, &sizes, Activation::Relu, false))
    }

    pub fn attention(p: &nn::Path<'_>, config: AttentionConfig) -> QNet {
        QNet::Attention(Box::new(EgoAttentionNet::new(p, config)))
    }

    /// Q-values `[batch, actions]` of observations `[batch, rows, features]`.
    pub fn forward(&self, x: &Tensor) -> Tensor {
        match self {
            QNet::Mlp(mlp) => x.flatten(1, -1).apply(mlp),
            QNet::Attention(net) => net.forward_with_attention(x).0,
        }
    }

    /// The ego's attention weights per head `[batch, heads, rows]` (attention networks).
    pub fn attention_weights(&self, x: &Tensor) -> Option<Tensor> {
        match self {
            QNet::Mlp(_) => None,
            QNet::Attention(net) => Some(net.forward_with_attention(x).1),
        }
    }
}

/// The actor-critic of A2C and PPO (stable-baselines3's MlpPolicy): separate policy and value
/// MLPs on the flattened observation, tanh.
#[derive(Debug)]
pub struct ActorCritic {
    policy: Mlp,
    value: Mlp,
}

impl ActorCritic {
    pub fn new(p: &nn::Path<'_>, inputs: i64, hidden: &[i64], actions: i64) -> ActorCritic {
        let sizes = |out: i64| {
            let mut s = vec![inputs];
            s.extend_from_slice(hidden);
            s.push(out);
            s
        };
        ActorCritic {
            policy: Mlp::new(&(p / "policy"), &sizes(actions), Activation::Tanh, false),
            value: Mlp::new(&(p / "value"), &sizes(1), Activation::Tanh, false),
        }
    }

    /// Action logits `[batch, actions]` and state values `[batch]`.
    pub fn forward(&self, x: &Tensor) -> (Tensor, Tensor) {
        let flat = x.flatten(1, -1);
        (flat.apply(&self.policy), flat.apply(&self.value).squeeze_dim(1))
    }
}

/// The number of trainable parameters in `vs`.
pub fn parameter_count(vs: &nn::VarStore) -> i64 {
    vs.trainable_variables().iter().map(Tensor::numel).map(|n| n as i64).sum()
}
