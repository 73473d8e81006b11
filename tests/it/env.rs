//! JunctionEnv on real SUMO: scripted, deterministic episodes for each outcome, the exact
//! reward of a scripted episode, the observation's geometry, and reproducibility.

use cosim::backend::BackendKind;
use cosim::env::outcome::Outcome;
use cosim::env::{JunctionEnv, Step};
use cosim::scenario::{Action, Scenario};

use crate::support::scenario_path;

pub fn make_env(name: &str, overrides: &[&str], backend: BackendKind) -> JunctionEnv {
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
    let mut env = make_env(
        "intersection",
        &["traffic.density=0", "traffic.challenger=false"],
        BackendKind::Traci,
    );
    let steps = episode(&mut env, 1, Action::Faster);
    assert_eq!(outcome(&steps), Outcome::Success, "{:?}", steps.last().unwrap().info);
    // The intersection's success ends the episode.
    assert!(steps.last().unwrap().terminated && !steps.last().unwrap().truncated);
    assert!(steps.len() < 13, "{} decisions", steps.len());
}

#[test]
fn the_roundabout_episode_runs_on_after_arrival_and_pays_each_decision_on_the_goal() {
    let mut env = make_env(
        "roundabout",
        &["traffic.density=0", "traffic.challenger=false"],
        BackendKind::Traci,
    );
    let steps = episode(&mut env, 1, Action::Faster);
    assert_eq!(outcome(&steps), Outcome::Success, "{:?}", steps.last().unwrap().info);
    assert_eq!(steps.len(), 13, "the episode runs to the time limit");
    let last = steps.last().unwrap();
    assert!(
        last.truncated && !last.terminated,
        "success judged at the final decision, by the time limit"
    );
    let on_goal: Vec<usize> = steps
        .iter()
        .enumerate()
        .filter(|(_, s)| s.info.terms.arrived > 0.0)
        .map(|(i, _)| i)
        .collect();
    assert!(on_goal.len() >= 2, "several decisions on the goal: {on_goal:?}");
    assert_eq!(*on_goal.last().unwrap(), 12, "the ego stays on its goal to the end");
    for &i in &on_goal {
        // The arrival reward replaces the step's other terms: 1 mapped from [−1.05, 1] is 1.
        assert!((steps[i].reward - 1.0).abs() < 1e-12, "decision {i}: {}", steps[i].reward);
        assert!(steps[i].info.outcome.is_none() || i == 12, "decision {i} ended the episode");
    }
    assert!(
        steps[..on_goal[0]].iter().all(|s| s.reward < 1.0),
        "before arrival the step reward is below 1"
    );
}

#[test]
fn the_lane_change_term_is_paid_for_the_action_whether_or_not_a_lane_is_there() {
    // The roundabout's approach has one lane: LANE_LEFT cannot change anything there.
    let mut env = make_env(
        "roundabout",
        &["traffic.density=0", "traffic.challenger=false"],
        BackendKind::Traci,
    );
    env.reset(5).unwrap();
    let lane_left =
        env.scenario().scenario.actions.set.iter().position(|a| *a == Action::LaneLeft).unwrap();
    let lane = env.ego().unwrap().lane.clone();
    let step = env.step(lane_left).unwrap();
    assert_eq!(step.info.terms.lane_change, -0.05, "on {lane}");
    assert!((step.reward - (0.25 - 0.05 + 1.05) / 2.05).abs() < 1e-12, "{}", step.reward);
}

#[test]
fn the_time_left_feature_counts_the_time_limit_down_in_the_egos_row_only() {
    let features =
        r#"observation.features=["presence", "x", "y", "vx", "vy", "cos_h", "sin_h", "time_left"]"#;
    let mut env = make_env("roundabout", &[features], BackendKind::Traci);
    let (obs, _) = env.reset(3).unwrap();
    // The ego is first seen one SUMO step (0.1 s) after its departure, where the clock starts.
    let left_at = |elapsed: f64| (1.0 - elapsed / 13.0) as f32;
    assert_eq!(obs.features, 8);
    assert!((obs.row(0)[7] - left_at(0.1)).abs() < 1e-6, "{:?}", obs.row(0));
    // The same seed again, played to its end.
    let steps = episode(&mut env, 3, Action::Slower);
    assert!(steps.last().unwrap().truncated, "waiting runs to the time limit");
    for step in &steps {
        for row in 1..step.obs.rows {
            assert_eq!(step.obs.row(row)[7], 0.0, "row {row} has no clock");
        }
    }
    let left: Vec<f32> = steps.iter().map(|s| s.obs.row(0)[7]).collect();
    // One decision a second; the last is cut short at the 13 s limit, where the clock is 0.
    let mut expected: Vec<f32> = (1..=12).map(|k| left_at(0.1 + k as f64)).collect();
    expected.push(0.0);
    assert_eq!(left.len(), expected.len(), "{left:?}");
    for (got, want) in left.iter().zip(&expected) {
        assert!((got - want).abs() < 1e-6, "{left:?}");
    }
}

#[test]
fn the_time_limit_is_terminal_for_the_learners_unless_they_bootstrap_through_it() {
    let mut env = make_env(
        "intersection",
        &["traffic.density=0", "traffic.challenger=false"],
        BackendKind::Traci,
    );
    let steps = episode(&mut env, 2, Action::Slower);
    let last = steps.last().unwrap();
    assert_eq!(last.info.outcome, Some(Outcome::Frozen));
    let study = cosim::agent::AgentConfig::default();
    assert!(!study.bootstrap_time_limit, "the study's learners took the time limit as terminal");
    assert!(study.terminal(last), "the time limit ends the value by default");
    assert!(steps[..steps.len() - 1].iter().all(|s| !study.terminal(s)));
    let gymnasium = cosim::agent::AgentConfig { bootstrap_time_limit: true, ..study };
    assert!(!gymnasium.terminal(last), "bootstrapped through the time limit");
    let arrived = episode(&mut env, 1, Action::Faster);
    assert_eq!(arrived.last().unwrap().info.outcome, Some(Outcome::Success));
    assert!(
        gymnasium.terminal(arrived.last().unwrap()),
        "a success that ends the episode is terminal either way"
    );
}

#[test]
fn always_slower_freezes_at_the_time_limit() {
    let mut env = make_env(
        "intersection",
        &["traffic.density=0", "traffic.challenger=false"],
        BackendKind::Traci,
    );
    let steps = episode(&mut env, 2, Action::Slower);
    assert_eq!(outcome(&steps), Outcome::Frozen);
    assert_eq!(steps.len(), 13, "13 decisions of 1 s");
    let last = steps.last().unwrap();
    assert!(last.truncated && !last.terminated);
    assert!(env.ego().unwrap().speed < 0.1, "the ego stopped");
}

#[test]
fn faster_into_priority_traffic_collides_with_a_partner_named() {
    let mut env = make_env("intersection", &["traffic.density=2"], BackendKind::Traci);
    let mut found = None;
    for seed in 0..30 {
        let steps = episode(&mut env, seed, Action::Faster);
        if outcome(&steps) == Outcome::Collision {
            found = Some((seed, steps));
            break;
        }
    }
    let (seed, steps) =
        found.expect("driving FASTER through busy priority traffic collides within 30 seeds");
    let last = steps.last().unwrap();
    assert!(last.terminated && !last.truncated, "seed {seed}");
    let (partner, cause) = last.info.collision.clone().expect("the partner is named");
    assert!(!partner.is_empty() && partner != "ego", "seed {seed}: {partner:?} {cause:?}");
    assert_eq!(last.info.terms.collision, -5.0);
    let summary = env.summary().unwrap();
    assert_eq!(summary.collision_with.as_deref(), Some(partner.as_str()));
    // SUMO's record of it, kept although the contact may have ended within the advance.
    let cause = cause.expect("SUMO's record of the collision is kept");
    assert_eq!(summary.cause.as_ref(), Some(&cause));
    assert!(
        ["collision", "junction", "side", "frontal"].contains(&cause.kind.as_str()),
        "{cause:?}"
    );
    assert!(cause.ego_speed_mps > 0.0 && cause.partner_speed_mps.is_finite(), "{cause:?}");
    assert_eq!(cause.junction().is_some(), cause.lane.starts_with(':'), "{cause:?}");
}

#[test]
fn a_collision_of_others_in_the_egos_way_makes_a_frozen_episode_blocked() {
    // Two vehicles timed to meet in the junction while the ego waits south of it: one on the
    // main road, one from the north that ignores right of way.
    let dir = tempfile::tempdir().unwrap();
    let routes = dir.path().join("crash.rou.xml");
    std::fs::write(
        &routes,
        r#"<routes>
    <vType id="reckless_t" sigma="0" speedDev="0" jmIgnoreFoeProb="1" jmIgnoreFoeSpeed="50" jmIgnoreJunctionFoeProb="1" impatience="1"/>
    <vType id="main_t" sigma="0" speedDev="0"/>
    <vehicle id="reckless" type="reckless_t" depart="18" departSpeed="max"><route edges="north_in south_out"/></vehicle>
    <vehicle id="main" type="main_t" depart="18.1" departSpeed="max"><route edges="east_in west_out"/></vehicle>
</routes>"#,
    )
    .unwrap();
    let set_routes = format!("sumo.routes=[\"{}\"]", routes.display());
    let mut env =
        make_env("intersection", &[&set_routes, "traffic.challenger=false"], BackendKind::Traci);
    let steps = episode(&mut env, 1, Action::Slower);
    assert_eq!(
        outcome(&steps),
        Outcome::Blocked,
        "{:?}",
        steps.iter().map(|s| s.info.time_s).collect::<Vec<_>>()
    );
    assert!(steps.last().unwrap().truncated);
    // Which wreck blocked it, and when after the ego's start.
    let blockage = env.summary().unwrap().blockage.clone().expect("the wreck is named");
    assert_eq!(blockage.by, "main,reckless");
    assert!(blockage.after_s >= 0.0 && blockage.after_s <= 13.0, "{blockage:?}");
    assert!(env.summary().unwrap().cause.is_none(), "the ego itself did not collide");
    // The wreck stays where it happened, in the junction, to the episode's end.
    let vehicles = env.vehicles().unwrap();
    for id in ["reckless", "main"] {
        let v = vehicles
            .iter()
            .find(|v| v.id == id)
            .unwrap_or_else(|| panic!("{id} drove off after the crash: {vehicles:?}"));
        assert!(
            v.speed < 0.01 && v.x.hypot(v.y) < 15.0,
            "{id} is not stopped in the junction: {v:?}"
        );
    }
    // Without the crash the same episode is merely frozen.
    let mut calm = make_env(
        "intersection",
        &["traffic.density=0", "traffic.challenger=false"],
        BackendKind::Traci,
    );
    assert_eq!(outcome(&episode(&mut calm, 1, Action::Slower)), Outcome::Frozen);
}

#[test]
fn the_reward_of_a_scripted_episode_is_the_sum_of_its_terms() {
    let mut env = make_env(
        "intersection",
        &["traffic.density=0", "traffic.challenger=false"],
        BackendKind::Traci,
    );
    // IDLE keeps the top target speed (9 m/s) of the start; SLOWER once, then FASTER back.
    env.reset(4).unwrap();
    let mut steps = Vec::new();
    for k in 0..13 {
        let step = env
            .step(match k {
                1 => 0,
                2 => 2,
                _ => 1,
            })
            .unwrap();
        let done = step.terminated || step.truncated;
        steps.push(step);
        if done {
            break;
        }
    }
    assert_eq!(outcome(&steps), Outcome::Success);
    for (i, s) in steps.iter().enumerate() {
        // The study's intersection reward: +1 in each decision at the top target speed (binary),
        // the arrival reward of 1 instead in the decision that reaches the goal.
        let expected = if i + 1 == steps.len() || i != 1 { 1.0 } else { 0.0 };
        assert_eq!(s.reward, expected, "step {i} at {} m/s", s.info.ego_speed_mps);
        assert_eq!(s.info.terms.collision, 0.0);
    }
    let total: f64 = steps.iter().map(|s| s.reward).sum();
    assert!((env.summary().unwrap().reward - total).abs() < 1e-12);
}

pub fn scripted(env: &mut JunctionEnv, seed: u64) -> (Vec<Step>, Outcome) {
    env.reset(seed).unwrap();
    let n = env.scenario().scenario.actions.set.len();
    let mut steps = Vec::new();
    for k in 0..13 {
        let step = env.step((k * 7 + 3) % n).unwrap();
        let done = step.terminated || step.truncated;
        steps.push(step);
        if done {
            break;
        }
    }
    let outcome = steps.last().unwrap().info.outcome.unwrap_or(Outcome::Frozen);
    (steps, outcome)
}

#[test]
fn the_same_seed_gives_the_same_episode_twice_and_on_every_backend() {
    for name in ["roundabout", "intersection"] {
        let mut traci = make_env(name, &[], BackendKind::Traci);
        let first = scripted(&mut traci, 21);
        let again = scripted(&mut traci, 21);
        assert_eq!(first, again, "{name}: the same seed twice");
        let other = scripted(&mut traci, 22);
        assert_ne!(first.0[0].obs, other.0[0].obs, "{name}: another seed, other traffic");
        let mut libsumo = make_env(name, &[], BackendKind::Libsumo);
        assert_eq!(first, scripted(&mut libsumo, 21), "{name}: libsumo and TraCI");
        drop(libsumo);
        let mut native = make_env(name, &[], BackendKind::Native);
        assert_eq!(first, scripted(&mut native, 21), "{name}: native and TraCI");
        assert!(
            first.0[0].obs.ids.iter().filter(|id| id.is_some()).count() > 2,
            "{name}: traffic in view"
        );
    }
}

#[test]
fn an_action_out_of_range_is_an_error() {
    let mut env = make_env(
        "intersection",
        &["traffic.density=0", "traffic.challenger=false"],
        BackendKind::Traci,
    );
    assert!(matches!(env.step(0), Err(cosim::env::EnvError::NotRunning)));
    env.reset(1).unwrap();
    let err = env.step(3).unwrap_err();
    assert!(
        err.to_string().contains("action 3 is out of range: this scenario has 3 actions"),
        "{err}"
    );
    assert!(env.step(1).is_ok(), "the episode goes on after a bad index");
}

#[test]
fn a_sumo_that_dies_mid_episode_ends_it_as_sim_error_and_the_next_reset_recovers() {
    let mut env = make_env("intersection", &[], BackendKind::Traci);
    env.reset(3).unwrap();
    env.step(1).unwrap();
    let sumo = crate::support::children_named("sumo");
    assert!(!sumo.is_empty(), "the env's SUMO runs as a child");
    std::process::Command::new("kill").args(["-9", &sumo[0].to_string()]).status().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(100));
    let step = env.step(1).unwrap();
    assert_eq!(step.info.outcome, Some(Outcome::SimError));
    assert!(step.truncated && !step.terminated);
    assert_eq!(env.summary().unwrap().outcome, Some(Outcome::SimError));
    // A new SUMO for the next episode.
    env.reset(4).unwrap();
    assert!(env.step(1).is_ok());
}

#[test]
fn prefetching_gives_the_same_episodes_and_survives_a_seed_it_did_not_prepare() {
    let program = std::path::PathBuf::from(env!("CARGO_BIN_EXE_cosim"));
    let scenario = Scenario::load(&scenario_path("intersection"), &[]).unwrap();
    for kind in BackendKind::ALL {
        // The reference without prefetch; for an in-process kind in a worker, as this
        // process's one simulation of that kind goes to the prefetching environment.
        let reference = kind.open_apart(&program).unwrap();
        let mut plain = JunctionEnv::new(scenario.clone(), reference);
        let mut prefetching = JunctionEnv::prefetching(scenario.clone(), kind, &program).unwrap();
        // 33 was prepared but 40 is asked for: it is started on the spot.
        let seeds = [31, 32, 33, 40, 41];
        for (i, seed) in seeds.into_iter().enumerate() {
            let expected = scripted(&mut plain, seed);
            let prepared = if seed == 40 { 33 } else { seeds.get(i + 1).copied().unwrap_or(seed) };
            let got = scripted(&mut prefetching, seed);
            prefetching.prefetch(prepared);
            assert_eq!(expected, got, "{kind:?}: seed {seed}");
        }
        prefetching.close().unwrap();
        plain.close().unwrap();
    }
}

#[test]
fn a_speed_command_is_sent_only_when_the_target_changes() {
    use cosim::backend::Control;
    use cosim::env::action::Driver;
    let scenario = Scenario::load(&scenario_path("intersection"), &[]).unwrap();
    let actions = &scenario.scenario.actions;
    let ego = cosim::backend::VehicleState {
        id: "ego".into(),
        x: 0.0,
        y: 0.0,
        speed: 9.0,
        angle: 0.0,
        lane: "south_in_0".into(),
        lane_index: 0,
        lane_position: 10.0,
        length: 5.0,
        width: 1.8,
        distance: 0.0,
    };
    let mut driver = Driver::new(actions, 9.0);
    let mut act = |a| driver.act(a, &ego, &scenario.net, 1.0);
    assert_eq!(act(Action::Faster), vec![], "already at the top target");
    assert_eq!(act(Action::Idle), vec![]);
    assert_eq!(act(Action::Slower), vec![Control::SetSpeed { id: "ego".into(), speed: 4.5 }]);
    assert_eq!(act(Action::Slower), vec![Control::SetSpeed { id: "ego".into(), speed: 0.0 }]);
    assert_eq!(act(Action::Slower), vec![], "already at the bottom target");
    assert_eq!(act(Action::Faster), vec![Control::SetSpeed { id: "ego".into(), speed: 4.5 }]);
}

#[test]
fn a_prefetching_env_whose_simulations_are_killed_loses_at_most_the_next_episode() {
    let program = std::path::PathBuf::from(env!("CARGO_BIN_EXE_cosim"));
    let scenario = Scenario::load(&scenario_path("intersection"), &[]).unwrap();
    let mut env = JunctionEnv::prefetching(scenario, BackendKind::Traci, &program).unwrap();
    struct Idle;
    impl cosim::env::Player for Idle {
        fn choose(
            &mut self,
            _: &cosim::env::observation::Observation,
        ) -> Result<usize, cosim::env::EnvError> {
            Ok(1)
        }
    }
    env.play_then(51, Some(52), &mut Idle).unwrap();
    // Both SUMOs go, the one that played and the one that prepared episode 52, once it has
    // (a SUMO killed midway, as while it builds a pool state, is replaced by the start's load).
    env.wait_for_prefetch();
    let sumo = crate::support::children_named("sumo");
    assert_eq!(sumo.len(), 2, "a simulation and its standby: {sumo:?}");
    for pid in sumo {
        std::process::Command::new("kill").args(["-9", &pid.to_string()]).status().unwrap();
    }
    std::thread::sleep(std::time::Duration::from_millis(100));
    env.play_then(52, Some(53), &mut Idle).unwrap();
    assert_eq!(
        env.summary().and_then(|s| s.outcome),
        Some(Outcome::SimError),
        "the prepared episode was on a dead SUMO"
    );
    for seed in 53..56 {
        env.play_then(seed, Some(seed + 1), &mut Idle).unwrap();
        let outcome = env.summary().and_then(|s| s.outcome);
        assert!(outcome.is_some_and(|o| o != Outcome::SimError), "episode {seed}: {outcome:?}");
    }
    env.close().unwrap();
}

#[test]
fn a_challenger_comes_from_another_entry_timed_to_meet_the_ego_at_the_junction() {
    for name in ["intersection", "roundabout"] {
        let always = "traffic.challenger_probability=1.0";
        let mut env = make_env(name, &["traffic.density=0", always], BackendKind::Traci);
        let mut entries = std::collections::BTreeSet::new();
        for seed in 0..8 {
            let (obs, _) = env.reset(seed).unwrap();
            assert!(
                obs.ids.iter().flatten().any(|id| id == "challenger"),
                "{name} {seed}: the challenger is observed"
            );
            let vehicles = env.vehicles().unwrap();
            let challenger = vehicles
                .iter()
                .find(|v| v.id == "challenger")
                .expect("the challenger is in the network");
            let ego = env.ego().unwrap().clone();
            let scenario = env.scenario();
            let edge = cosim::env::action::edge_of(&challenger.lane).to_owned();
            assert!(
                edge != scenario.scenario.ego.route[0] && !edge.starts_with(':'),
                "{name} {seed}: on {edge}"
            );
            let lane = scenario.net.lane(&challenger.lane).unwrap();
            // Both reach the junction at about the same time, each at its speed now.
            let theirs = (lane.length - challenger.lane_position) / challenger.speed;
            let ours =
                (scenario.net.lane(&ego.lane).unwrap().length - ego.lane_position) / ego.speed;
            assert!(
                (theirs - ours).abs() < 1.0,
                "{name} {seed}: challenger {theirs:.2} s, ego {ours:.2} s from the junction"
            );
            entries.insert(edge);
        }
        if name == "intersection" {
            assert!(entries.len() >= 2, "the arm is drawn per episode: {entries:?}");
        } else {
            assert_eq!(
                entries.into_iter().collect::<Vec<_>>(),
                ["ring_west_south"],
                "it comes round the ring towards the ego's entry"
            );
        }
    }
}

#[test]
fn the_outcome_rule_settles_every_combination_of_its_inputs_as_documented() {
    use cosim::env::outcome::{Ending, Outcome, settle};
    for bits in 0u8..64 {
        let bit = |i: u8| bits & (1 << i) != 0;
        let e = Ending {
            crashed: bit(0),
            at_goal: bit(1),
            out_of_time: bit(2),
            ego_gone: bit(3),
            blocked: bit(4),
            end_on_success: bit(5),
        };
        let over = e.out_of_time || e.ego_gone;
        // The rule as docs/design.md ("Outcomes") and the scenario keys state it.
        let expected = if e.crashed {
            (Some(Outcome::Collision), true)
        } else if e.at_goal && (e.end_on_success || e.ego_gone) {
            (Some(Outcome::Success), true)
        } else if e.at_goal && e.out_of_time {
            (Some(Outcome::Success), false)
        } else if over && e.blocked {
            (Some(Outcome::Blocked), false)
        } else if over {
            (Some(Outcome::Frozen), false)
        } else {
            (None, false)
        };
        let settled = settle(e);
        assert_eq!(settled, expected, "{e:?}");
        // An episode ends exactly when an outcome is settled: terminated, or else truncated.
        assert!(!settled.1 || settled.0.is_some(), "{e:?}");
        assert!(settled.0.is_none() || settled.0.unwrap().counts_in_rates(), "{e:?}");
    }
}
