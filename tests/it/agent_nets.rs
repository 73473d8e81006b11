//! The study's networks: parameter counts, attention masks, permutation invariance, and
//! checkpoints that reload to the same outputs.

use cosim::agent::nets::{ActorCritic, AttentionConfig, QNet, parameter_count};
use tch::nn::VarStore;
use tch::{Device, Kind, Tensor};

const ROWS: i64 = 15;
const FEATURES: i64 = 7;

fn attention_config(multi_query: bool) -> AttentionConfig {
    AttentionConfig {
        features: FEATURES,
        embedding: 64,
        heads: 2,
        output_hidden: 64,
        actions: 3,
        multi_query,
        presence_index: 0,
    }
}

fn networks() -> Vec<(&'static str, VarStore, QNet)> {
    tch::manual_seed(0);
    let make = |name, build: &dyn Fn(&VarStore) -> QNet| {
        let vs = VarStore::new(Device::Cpu);
        let net = build(&vs);
        (name, vs, net)
    };
    vec![
        make("mlp", &|vs| QNet::mlp(&vs.root(), ROWS, FEATURES, &[128, 128], 3)),
        make("attention", &|vs| QNet::attention(&vs.root(), attention_config(false))),
        make("multiq", &|vs| QNet::attention(&vs.root(), attention_config(true))),
    ]
}

/// A batch of observations with `present` rows present (presence 1, random features) and the
/// rest all zero.
fn observations(batch: i64, present: i64) -> Tensor {
    let x = Tensor::rand([batch, ROWS, FEATURES], (Kind::Float, Device::Cpu)) * 2.0 - 1.0;
    let presence = Tensor::cat(
        &[
            Tensor::ones([batch, present, 1], (Kind::Float, Device::Cpu)),
            Tensor::zeros([batch, ROWS - present, 1], (Kind::Float, Device::Cpu)),
        ],
        1,
    );
    let x = Tensor::cat(&[presence.shallow_clone(), x.narrow(2, 1, FEATURES - 1)], 2);
    x * presence
}

#[test]
fn parameter_counts_match_the_studys_architectures() {
    let counts: Vec<(&str, i64)> =
        networks().iter().map(|(name, vs, _)| (*name, parameter_count(vs))).collect();
    assert_eq!(counts, [("mlp", 30_467), ("attention", 34_371), ("multiq", 50_755)]);
    let vs = VarStore::new(Device::Cpu);
    let _ = ActorCritic::new(&vs.root(), ROWS * FEATURES, &[64, 64], 3);
    // Policy 105→64→64→3 and value 105→64→64→1.
    assert_eq!(parameter_count(&vs), (105 * 64 + 64 + 64 * 64 + 64) * 2 + (64 * 3 + 3) + (64 + 1));
}

#[test]
fn absent_rows_get_exactly_zero_attention() {
    for (name, _vs, net) in networks().into_iter().skip(1) {
        let x = observations(4, 5);
        let weights = net.attention_weights(&x).unwrap();
        assert_eq!(weights.size(), [4, 2, ROWS], "{name}: [batch, heads, rows]");
        let absent = weights.narrow(2, 5, ROWS - 5);
        assert_eq!(
            absent.abs().max().double_value(&[]),
            0.0,
            "{name}: absent rows weigh exactly 0"
        );
        let sums = weights.sum_dim_intlist(-1, false, Kind::Float);
        assert!(
            (sums - 1.0).abs().max().double_value(&[]) < 1e-6,
            "{name}: each head's weights sum to 1"
        );
    }
}

#[test]
fn attention_q_values_ignore_the_order_of_the_other_vehicles() {
    let x = observations(3, 9);
    // Reverse rows 1..15 (the others, absent ones included); the ego stays first.
    let order: Vec<i64> = std::iter::once(0).chain((1..ROWS).rev()).collect();
    let permuted = x.index_select(1, &Tensor::from_slice(&order));
    for (name, _vs, net) in networks() {
        let difference = (net.forward(&x) - net.forward(&permuted)).abs().max().double_value(&[]);
        if name == "mlp" {
            assert!(difference > 1e-4, "the MLP does see the order");
        } else {
            assert!(difference < 1e-5, "{name}: {difference}");
        }
    }
}

#[test]
fn a_saved_network_reloads_to_identical_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let x = observations(2, 6);
    for (name, vs, net) in networks() {
        let path = dir.path().join(format!("{name}.safetensors"));
        vs.save(&path).unwrap();
        tch::manual_seed(123);
        let mut fresh = VarStore::new(Device::Cpu);
        let reloaded = match name {
            "mlp" => QNet::mlp(&fresh.root(), ROWS, FEATURES, &[128, 128], 3),
            other => QNet::attention(&fresh.root(), attention_config(other == "multiq")),
        };
        assert!(net.forward(&x) != reloaded.forward(&x), "{name}: a fresh network differs");
        fresh.load(&path).unwrap();
        assert_eq!(net.forward(&x), reloaded.forward(&x), "{name}: identical after loading");
    }
}
