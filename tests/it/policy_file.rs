//! Policies trained elsewhere (`cosim eval --policy-file`): ONNX files written by
//! scripts/policy_fixtures.py and TorchScript modules traced here with tch, all one linear
//! layer whose weights follow a formula, choose the actions a hand computation of the same
//! weights chooses; files that do not fit the scenario are refused naming both shapes.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use cosim::agent::policy::Policy;
use cosim::env::observation::Observation;
use rand::{RngExt, SeedableRng};

use crate::support::{load, root};

const ROWS: usize = 15;
const FEATURES: usize = 7;
const ACTIONS: usize = 3;

fn fixture(name: &str) -> PathBuf {
    root().join("tests/fixtures/policies").join(name)
}

/// The fixtures' weight of observation element `i` for action `a`, and the bias of `a`.
fn weight(i: usize, a: usize) -> f32 {
    ((7 * i + 3 * a) % 11) as f32 / 10.0 - 0.5
}

fn bias(a: usize) -> f32 {
    a as f32 / 10.0
}

/// The linear layer by hand.
fn hand_scores(x: &[f32], actions: usize) -> Vec<f32> {
    (0..actions)
        .map(|a| bias(a) + x.iter().enumerate().map(|(i, v)| v * weight(i, a)).sum::<f32>())
        .collect()
}

fn hand_action(x: &[f32]) -> usize {
    let scores = hand_scores(x, ACTIONS);
    (0..ACTIONS).fold(0, |best, a| if scores[a] > scores[best] { a } else { best })
}

fn observations(n: usize) -> Vec<Observation> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    (0..n)
        .map(|_| Observation {
            rows: ROWS,
            features: FEATURES,
            values: (0..ROWS * FEATURES).map(|_| rng.random_range(-1.0f32..1.0)).collect(),
            ids: vec![None; ROWS],
        })
        .collect()
}

/// A TorchScript module of the same linear layer, traced with tch on an input of `shape`.
fn traced(dir: &Path, name: &str, shape: &[i64], actions: usize) -> PathBuf {
    let n = ROWS * FEATURES;
    let w: Vec<f32> = (0..n).flat_map(|i| (0..actions).map(move |a| weight(i, a))).collect();
    let w = tch::Tensor::from_slice(&w).view([n as i64, actions as i64]);
    let b = tch::Tensor::from_slice(&(0..actions).map(bias).collect::<Vec<_>>());
    let example = tch::Tensor::zeros(shape, (tch::Kind::Float, tch::Device::Cpu));
    let module = tch::CModule::create_by_tracing(name, "forward", &[example], &mut |inputs| {
        vec![inputs[0].flatten(1, -1).matmul(&w) + &b]
    })
    .unwrap();
    let path = dir.join(format!("{name}.pt"));
    module.save(&path).unwrap();
    path
}

#[test]
fn onnx_and_torchscript_policies_choose_the_hand_computed_actions() {
    let scenario = load("intersection");
    let dir = tempfile::tempdir().unwrap();
    let rows = [1, ROWS as i64, FEATURES as i64];
    let flat = [1, (ROWS * FEATURES) as i64];
    let files = [
        fixture("linear_rows.onnx"),
        fixture("linear_flat_1.onnx"),
        traced(dir.path(), "linear_rows", &rows, ACTIONS),
        traced(dir.path(), "linear_flat", &flat, ACTIONS),
    ];
    let actions = &scenario.scenario.actions.set;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    for file in &files {
        let mut policy = Policy::from_file(file, &scenario, false).unwrap();
        let Policy::External { model, .. } = &policy else { panic!("an external policy") };
        let obs = observations(40);
        for o in &obs {
            let scores = model.scores(&o.values).unwrap();
            for (got, want) in scores.iter().zip(hand_scores(&o.values, ACTIONS)) {
                assert!((got - want).abs() < 1e-4, "{}: {scores:?} against {want}", file.display());
            }
        }
        let chosen: Vec<usize> =
            obs.iter().map(|o| policy.act(actions, o, &mut rng).unwrap()).collect();
        let expected: Vec<usize> = obs.iter().map(|o| hand_action(&o.values)).collect();
        assert_eq!(chosen, expected, "{}", file.display());
        assert!(
            expected.iter().any(|&a| a != expected[0]),
            "the observations call for different actions"
        );
    }
}

#[test]
fn a_sampled_policy_file_draws_its_actions_from_the_softmax_of_its_outputs() {
    let scenario = load("intersection");
    let actions = &scenario.scenario.actions.set;
    let mut policy = Policy::from_file(&fixture("linear_rows.onnx"), &scenario, true).unwrap();
    let obs = &observations(1)[0];
    let logits = hand_scores(&obs.values, ACTIONS);
    let total: f64 = logits.iter().map(|&l| f64::from(l).exp()).sum();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    let draws = 20_000;
    let mut counts = [0usize; ACTIONS];
    for _ in 0..draws {
        counts[policy.act(actions, obs, &mut rng).unwrap()] += 1;
    }
    for a in 0..ACTIONS {
        let p = f64::from(logits[a]).exp() / total;
        let share = counts[a] as f64 / draws as f64;
        assert!((share - p).abs() < 0.02, "action {a}: drawn {share:.3}, softmax {p:.3}");
    }
}

#[test]
fn a_policy_file_that_does_not_fit_is_refused_naming_both_shapes() {
    let scenario = load("intersection");
    let dir = tempfile::tempdir().unwrap();
    let refusal = |file: &Path| match Policy::from_file(file, &scenario, false) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("{} was accepted", file.display()),
    };
    let message = refusal(&fixture("linear_rows_10.onnx"));
    for part in ["linear_rows_10.onnx", "(batch, 10, 7)", "(batch, 15, 7)", "(batch, 105)"] {
        assert!(message.contains(part), "{message}");
    }
    let message = refusal(&fixture("linear_rows_5a.onnx"));
    for part in ["linear_rows_5a.onnx", "(batch, 5)", "3 actions"] {
        assert!(message.contains(part), "{message}");
    }
    let five = traced(dir.path(), "five_actions", &[1, ROWS as i64, FEATURES as i64], 5);
    let message = refusal(&five);
    for part in ["five_actions.pt", "(batch, 5)", "3 actions"] {
        assert!(message.contains(part), "{message}");
    }
    let text = dir.path().join("policy.txt");
    std::fs::write(&text, "weights").unwrap();
    let message = refusal(&text);
    assert!(message.contains("policy.txt") && message.contains("neither an ONNX"), "{message}");
    for (name, format) in [("broken.onnx", "ONNX"), ("broken.pt", "TorchScript")] {
        let broken = dir.path().join(name);
        std::fs::write(&broken, "not a model").unwrap();
        let message = refusal(&broken);
        assert!(message.contains(name) && message.contains(format), "{message}");
        assert!(!message.contains('\n'), "one line, no backtrace: {message}");
    }
}

/// `cosim eval` of 3 intersection episodes with the policy file `file`, into `out`.
fn eval_policy_file(file: &str, out: &Path) -> std::process::Output {
    Command::cargo_bin("cosim")
        .unwrap()
        .args(["-q", "eval", "--episodes", "3", "--scenario"])
        .arg(root().join("scenarios/intersection.toml"))
        .arg("--policy-file")
        .arg(fixture(file))
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn cosim_eval_plays_a_policy_file_with_the_study_protocol() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("eval");
    let run = eval_policy_file("linear_rows.onnx", &out);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "{stdout}{}", String::from_utf8_lossy(&run.stderr));
    assert!(stdout.contains("onnx"), "{stdout}");
    assert!(out.join("episodes.parquet").is_file());
    let refused = eval_policy_file("linear_rows_10.onnx", &dir.path().join("refused"));
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(!refused.status.success() && stderr.contains("(batch, 10, 7)"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}
