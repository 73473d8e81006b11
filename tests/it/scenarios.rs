//! Scenario files: the shipped ones validate; each class of bad input gets its own error that
//! names the file, the key (and line) and what is accepted.

use cosim::scenario::{Action, Order, ReferenceFrame, SpeedMeasure};

use crate::support::{assert_mentions, load, load_error, variant};

#[test]
fn shipped_scenarios_validate_with_the_studys_numbers() {
    let i = load("intersection");
    let s = &i.scenario;
    assert_eq!(s.actions.set, [Action::Slower, Action::Idle, Action::Faster]);
    assert_eq!(s.actions.target_speeds_mps, [0.0, 4.5, 9.0]);
    assert_eq!((s.reward.collision, s.reward.high_speed, s.reward.arrived), (-5.0, 1.0, 1.0));
    assert_eq!(s.reward.high_speed_by, SpeedMeasure::TopTarget);
    assert_eq!(
        (s.episode.time_limit_s, s.episode.decision_period_s, s.episode.end_on_success),
        (13.0, 1.0, true)
    );
    assert_eq!(s.steps_per_decision(), 10);
    assert_eq!((s.ego.start_distance_m, s.ego.goal_distance_m), (51.0, 25.0));
    // The south approach lane ends 11 m before the centre, 2 m right of the axis: the point
    // 51 m from the centre lies 149 m along the 189 m lane, 40 m before its stop line.
    assert!((i.start_lane_pos_m - 149.0).abs() < 0.05, "{}", i.start_lane_pos_m);

    let r = load("roundabout");
    let s = &r.scenario;
    assert_eq!(
        s.actions.set,
        [Action::LaneLeft, Action::Idle, Action::LaneRight, Action::Faster, Action::Slower]
    );
    assert_eq!(s.actions.target_speeds_mps, [0.0, 8.0, 16.0]);
    assert_eq!((s.reward.collision, s.reward.high_speed, s.reward.lane_change), (-1.0, 0.5, -0.05));
    assert_eq!(s.reward.normalize_from, Some([-1.05, 1.0]));
    assert_eq!(s.ego.route.last().map(String::as_str), Some("north_out"));
    assert_eq!((s.episode.time_limit_s, s.episode.end_on_success), (13.0, false));
    assert_eq!((s.ego.start_distance_m, s.ego.goal_distance_m), (50.0, 10.0));

    for o in [&i.scenario.observation, &r.scenario.observation] {
        assert_eq!((o.vehicles, o.features.len()), (15, 7));
        assert_eq!(
            (o.perception_radius_m, o.position_range_m, o.velocity_range_mps),
            (180.0, 100.0, 20.0)
        );
        assert_eq!(
            (o.frame, o.order, o.clip, o.see_behind),
            (ReferenceFrame::Absolute, Order::Shuffled, true, false)
        );
    }
}

#[test]
fn overrides_change_values_before_validation() {
    let path = crate::support::scenario_path("intersection");
    let overrides =
        ["traffic.density=1.5", "observation.order=sorted", "actions.target_speeds_mps=[0, 5, 10]"]
            .map(|o| o.parse().unwrap());
    let s = cosim::scenario::Scenario::load(&path, &overrides).unwrap().scenario;
    assert_eq!(s.traffic.density, 1.5);
    assert_eq!(s.observation.order, Order::Sorted);
    assert_eq!(s.actions.target_speeds_mps, [0.0, 5.0, 10.0]);
}

#[test]
fn toml_syntax_error_names_file_and_line() {
    let (_dir, path) = variant("intersection", |t| t.replace("density = 1.0", "density = = 1.0"));
    let err = load_error(&path, &[]);
    assert_mentions(&err, &["intersection.toml", "line 14"]);
}

#[test]
fn unknown_key_is_refused_with_the_accepted_keys() {
    let (_dir, path) = variant("intersection", |t| t.replace("density = 1.0", "densty = 1.0"));
    let err = load_error(&path, &[]);
    assert_mentions(&err, &["intersection.toml", "line 14", "unknown field `densty`", "density"]);
}

#[test]
fn wrong_type_is_refused() {
    let (_dir, path) =
        variant("intersection", |t| t.replace("vehicles = 15", "vehicles = \"many\""));
    let err = load_error(&path, &[]);
    let text = std::fs::read_to_string(&path).unwrap();
    let line = text.lines().position(|l| l.starts_with("vehicles = ")).unwrap() + 1;
    assert_mentions(
        &err,
        &["intersection.toml", &format!("line {line}"), "vehicles", "expected usize"],
    );
}

#[test]
fn unknown_action_lists_the_accepted_ones() {
    let (_dir, path) = variant("intersection", |t| t.replace("\"FASTER\"]", "\"TURBO\"]"));
    let err = load_error(&path, &[]);
    assert_mentions(&err, &["TURBO", "LANE_LEFT", "IDLE", "FASTER", "SLOWER"]);
}

#[test]
fn out_of_range_number_names_key_and_line() {
    let (_dir, path) =
        variant("intersection", |t| t.replace("anomalous_share = 0.0", "anomalous_share = 1.5"));
    let err = load_error(&path, &[]);
    assert_mentions(
        &err,
        &["intersection.toml:15", "traffic.anomalous_share", "1.5", "from 0 to 1"],
    );

    let (_dir, path) = variant("intersection", |t| {
        t.replace("decision_period_s = 1.0", "decision_period_s = 0.25")
    });
    let err = load_error(&path, &[]);
    assert_mentions(&err, &["episode.decision_period_s", "whole number of SUMO steps"]);

    let (_dir, path) = variant("intersection", |t| t.replace("[0.0, 4.5, 9.0]", "[0.0, 9.0, 4.5]"));
    assert_mentions(&load_error(&path, &[]), &["actions.target_speeds_mps", "ascending"]);

    // The [safety] table, absent from the shipped files, from the command line.
    let path = crate::support::scenario_path("intersection");
    let err = load_error(&path, &["safety.serious_ttc_s=4"]);
    assert_mentions(&err, &["safety.serious_ttc_s", "4 s", "safety.conflict_ttc_s", "3 s"]);
    assert_mentions(
        &load_error(&path, &["safety.hard_braking_mps2=-1"]),
        &["safety.hard_braking_mps2"],
    );
}

#[test]
fn missing_files_are_named() {
    let (_dir, path) =
        variant("intersection", |t| t.replace("intersection.net.xml", "nowhere.net.xml"));
    assert_mentions(&load_error(&path, &[]), &["sumo.net", "nowhere.net.xml", "does not exist"]);
    let (_dir, path) =
        variant("roundabout", |t| t.replace("roundabout.rou.xml", "nowhere.rou.xml"));
    assert_mentions(&load_error(&path, &[]), &["sumo.routes", "nowhere.rou.xml", "does not exist"]);
    let missing = crate::support::root().join("scenarios/nowhere.toml");
    assert_mentions(&load_error(&missing, &[]), &["cannot read", "nowhere.toml"]);
}

#[test]
fn malformed_net_is_reported_with_its_path() {
    let (dir, path) = variant("intersection", |t| t);
    let net = dir.path().join("broken.net.xml");
    std::fs::write(&net, "<net><edge id=\"a\"><lane id=\"a_0\" index=\"0\"></net>").unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let nets =
        format!("{}/intersection.net.xml", crate::support::root().join("sumo_nets").display());
    std::fs::write(&path, text.replace(&nets, &net.display().to_string())).unwrap();
    assert_mentions(&load_error(&path, &[]), &["sumo.net", "broken.net.xml"]);
}

#[test]
fn ego_route_must_exist_in_the_net() {
    let (_dir, path) = variant("intersection", |t| {
        t.replace("[\"south_in\", \"west_out\"]", "[\"south_in\", \"moon_out\"]")
    });
    let err = load_error(&path, &[]);
    assert_mentions(&err, &["ego.route", "\"moon_out\"", "intersection.net.xml", "west_out"]);

    // Edges that exist but do not connect (no U-turns in the net).
    let (_dir, path) = variant("intersection", |t| {
        t.replace("[\"south_in\", \"west_out\"]", "[\"south_in\", \"south_out\"]")
            .replace("goal_edge = \"west_out\"", "goal_edge = \"south_out\"")
    });
    assert_mentions(
        &load_error(&path, &[]),
        &["ego.route", "\"south_in\" has no connection to \"south_out\""],
    );

    let (_dir, path) = variant("intersection", |t| {
        t.replace("goal_edge = \"west_out\"", "goal_edge = \"east_out\"")
    });
    assert_mentions(&load_error(&path, &[]), &["ego.goal_edge", "east_out", "not on ego.route"]);

    let (_dir, path) = variant("intersection", |t| {
        t.replace("start_distance_m = 51.0", "start_distance_m = 600.0")
    });
    assert_mentions(
        &load_error(&path, &[]),
        &["ego.start_distance_m", "600 m from the junction centre"],
    );

    let (_dir, path) =
        variant("intersection", |t| t.replace("vtype = \"ego\"", "vtype = \"spaceship\""));
    assert_mentions(&load_error(&path, &[]), &["ego.vtype", "spaceship", "car", "anomalous"]);
}

#[test]
fn bad_overrides_are_refused() {
    let path = crate::support::scenario_path("roundabout");
    let err = load_error(&path, &["traffic.densty=2"]);
    assert_mentions(&err, &["roundabout.toml", "--set traffic.densty=2", "unknown field `densty`"]);
    let err = load_error(&path, &["traffic.density=lots"]);
    assert_mentions(&err, &["--set traffic.density=lots", "density"]);
    let err = load_error(&path, &["name.inner=1"]);
    assert_mentions(&err, &["name is a value, not a table"]);
    assert!("no-equals-sign".parse::<cosim::config::Override>().is_err());
}

#[test]
fn options_cosim_manages_may_not_be_repeated() {
    let (_dir, path) =
        variant("roundabout", |t| t.replace("extra_args = []", "extra_args = [\"--seed\", \"7\"]"));
    assert_mentions(&load_error(&path, &[]), &["sumo.extra_args", "--seed", "set by cosim"]);
}

#[test]
fn sumo_args_always_carry_the_comparability_flags() {
    let args = load("roundabout").sumo_args(7).to_args();
    let joined = args.join(" ");
    assert_mentions(
        &joined,
        &[
            "--step-length 0.1",
            "--seed 7",
            "--scale 1",
            "--no-step-log true",
            "--collision.action warn",
            "--collision.check-junctions true",
            "--collision.mingap-factor 0",
            "--time-to-teleport -1",
            "roundabout.net.xml",
            "roundabout.rou.xml",
            // The vType file, or its copy carrying `traffic.anomalous_share`.
            "roundabout.vtypes.add",
        ],
    );
    assert!(!joined.contains("--random"));
}

#[test]
fn the_tasks_have_the_studys_geometry() {
    // Roundabout (highway-env's roundabout-v0 as the study ran it): the ego starts about 20 m
    // before the ring's yield line, the ring's lanes run at radii of about 20 and 24 m, and
    // its path to 10 m along the north exit is about 85 m: 10.6 s at IDLE (8 m/s).
    let r = load("roundabout");
    assert!(
        (r.ego_path.approach_m - 20.0).abs() <= 2.0,
        "roundabout approach {:.1} m",
        r.ego_path.approach_m
    );
    assert!(
        (r.ego_path.length_m - 85.0).abs() <= 5.0,
        "roundabout path {:.1} m",
        r.ego_path.length_m
    );
    let idle = r.free_road_time_s(8.0).unwrap();
    assert!((idle - 10.6).abs() <= 0.7, "roundabout at IDLE {idle:.1} s");
    assert!(r.free_road_time_s(16.0).unwrap() < 7.0 && r.free_road_time_s(0.0).is_none());
    let mut radii: Vec<f64> = r
        .net
        .edges
        .values()
        .filter(|e| e.id.starts_with("ring_"))
        .flat_map(|e| {
            e.lanes
                .iter()
                .map(|l| l.shape.iter().map(|p| p.0.hypot(p.1)).sum::<f64>() / l.shape.len() as f64)
        })
        .collect();
    radii.sort_by(f64::total_cmp);
    let (inner, outer) = (radii[0], radii[radii.len() - 1]);
    assert!(
        (inner - 20.0).abs() <= 1.5 && (outer - 24.0).abs() <= 1.5,
        "ring lane radii {inner:.1} and {outer:.1} m"
    );
    assert_eq!(r.scenario.episode.time_limit_s, 13.0);
    // Intersection (intersection-v0): the ego starts 40 m before the junction at 9 m/s and
    // succeeds 25 m along the exit, each within 5 m.
    let i = load("intersection");
    assert!(
        (i.ego_path.approach_m - 40.0).abs() <= 5.0,
        "intersection approach {:.1} m",
        i.ego_path.approach_m
    );
    assert!((i.scenario.ego.goal_distance_m - 25.0).abs() <= 5.0);
    assert_eq!(i.scenario.ego.start_speed_mps, 9.0);
    let top = i.free_road_time_s(9.0).unwrap();
    assert!(
        top < i.scenario.episode.time_limit_s,
        "the goal is within reach at the top speed: {top:.1} s"
    );
    for lane in i.net.edges.values().filter(|e| !e.is_internal()).flat_map(|e| &e.lanes) {
        assert!((lane.speed - 10.0).abs() < 1e-6, "{}: speed limit {} m/s", lane.id, lane.speed);
    }
}

#[test]
fn the_studys_exit_lane_goal_has_its_hole_and_the_default_does_not() {
    use cosim::scenario::Goal;
    let r = load("roundabout");
    assert_eq!(r.scenario.episode.goal, Goal::Reached);
    let along = [5.0, 10.0, 16.9, 17.0, 20.0, 26.9, 27.0, 60.0];
    let arrived = |goal: Goal| along.map(|p| goal.arrived(p, 10.0));
    assert_eq!(arrived(Goal::Reached), [false, true, true, true, true, true, true, true]);
    // highway-env: 10 m along the 17 m exit curve, or 10 m along the straight after it.
    assert_eq!(arrived(Goal::StudyExitLanes), [false, true, true, false, false, false, true, true]);
    let (_dir, path) =
        variant("roundabout", |t| t.replace("goal = \"reached\"", "goal = \"study_exit_lanes\""));
    let hole = cosim::scenario::Scenario::load(&path, &[]).unwrap();
    assert_eq!(hole.scenario.episode.goal, Goal::StudyExitLanes);
}

#[test]
fn the_challenger_is_present_in_the_share_of_episodes_the_scenario_says() {
    use cosim::env::challenger_present;
    use cosim::scenario::Scenario;
    let path = crate::support::scenario_path("intersection");
    let with = |p: &str| Scenario::load(&path, &[p.parse().unwrap()]).unwrap();
    let share = |s: &cosim::scenario::LoadedScenario| {
        (0..4000u64).filter(|&seed| challenger_present(s, seed)).count() as f64 / 4000.0
    };
    // The study's shares: about half the intersection's episodes, every roundabout episode.
    assert_eq!(crate::support::load("intersection").scenario.traffic.challenger_probability, 0.45);
    assert_eq!(crate::support::load("roundabout").scenario.traffic.challenger_probability, 1.0);
    let half = with("traffic.challenger_probability=0.5");
    assert!((share(&half) - 0.5).abs() < 0.03, "{}", share(&half));
    assert_eq!(share(&with("traffic.challenger_probability=1.0")), 1.0);
    assert_eq!(share(&with("traffic.challenger=false")), 0.0);
    let message = load_error(&path, &["traffic.challenger_probability=1.5"]);
    assert_mentions(&message, &["traffic.challenger_probability", "1.5", "from 0 to 1"]);
}
