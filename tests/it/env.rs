//! JunctionEnv on real SUMO: scripted, deterministic episodes for each outcome, the exact
//! reward of a scripted episode, the observation's geometry, and reproducibility.

use cosim::backend::BackendKind;
use cosim::env::outcome::Outcome;
use cosim::env::{JunctionEnv, Step};
use cosim::scenario::{Action, Scenario};

use crate::support::scenario_path;

pub fn env(name: &str, overrides: &[&str], backend: BackendKind) -> JunctionEnv {
    let overrides: Vec<_> = overrides.iter().map(|o| o.parse().unwrap()).collect();
    let scenario = Scenario::load(&scenario_path(name), &overrides).unwrap();
    JunctionEnv::new(scenario, backend.open().unwrap())
}

/// Runs one episode always choosing `action`; returns every step.
pub fn episode(env: &mut JunctionEnv, seed: u64, action: Action) -> Vec<Step> {
    env.reset(seed).unwrap();
    let index = env.scenario().scenario.actions.set.iter().position(|a| *a == action).unwrap();
    let mut steps = Vec::new();
    loop {
        let step = env.step(index).unwrap();
        let done = step.terminated || step.truncated;
        steps.push(step);
        if done {
            return steps;
        }
        assert!(steps.len() < 100, "an episode that never ends");
    }
}

fn outcome(steps: &[Step]) -> Outcome {
    steps.last().unwrap().info.outcome.unwrap()
}

#[test]
fn faster_on_an_empty_road_succeeds() {
    for name in ["intersection", "roundabout"] {
        let mut env = env(name, &["traffic.density=0.0001"], BackendKind::Traci);
        let steps = episode(&mut env, 1, Action::Faster);
        assert_eq!(outcome(&steps), Outcome::Success, "{name}: {:?}", steps.last().unwrap().info);
        assert!(steps.last().unwrap().terminated && !steps.last().unwrap().truncated);
        assert!(steps.len() <= 13, "{name}: {} decisions", steps.len());
    }
}

#[test]
fn always_slower_freezes_at_the_time_limit() {
    let mut env = env("intersection", &["traffic.density=0.0001"], BackendKind::Traci);
    let steps = episode(&mut env, 2, Action::Slower);
    assert_eq!(outcome(&steps), Outcome::Frozen);
    assert_eq!(steps.len(), 13, "13 decisions of 1 s");
    let last = steps.last().unwrap();
    assert!(last.truncated && !last.terminated);
    assert!(env.ego().unwrap().speed < 0.1, "the ego stopped");
}
