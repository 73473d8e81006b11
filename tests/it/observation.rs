//! The observation's geometry and the reward function on hand-made inputs.

use cosim::backend::VehicleState;
use cosim::env::observation::{EgoOnly, Kinematics, observe};
use cosim::env::reward::{Decision, reward};
use cosim::scenario::{Order, ReferenceFrame};
use rand::SeedableRng;

use crate::support::load;

fn vehicle(id: &str, x: f64, y: f64, speed: f64, angle: f64) -> VehicleState {
    VehicleState {
        id: id.into(),
        x,
        y,
        speed,
        angle,
        lane: "l_0".into(),
        lane_index: 0,
        lane_position: 0.0,
        length: 5.0,
        width: 1.8,
        distance: 0.0,
    }
}

fn rng() -> rand_chacha::ChaCha8Rng {
    rand_chacha::ChaCha8Rng::seed_from_u64(7)
}

const EPS: f64 = 1e-12;

/// No light ahead, the whole time limit to run.
const START: EgoOnly = EgoOnly { signal: None, time_left: 1.0 };

#[test]
fn front_bumper_becomes_the_centre_and_headings_point_the_right_way() {
    // (angle, expected heading unit vector): SUMO's 0 is north, clockwise.
    for (angle, (c, s)) in
        [(0.0, (0.0, 1.0)), (90.0, (1.0, 0.0)), (180.0, (0.0, -1.0)), (270.0, (-1.0, 0.0))]
    {
        let k = Kinematics::of(&vehicle("v", 10.0, 20.0, 4.0, angle));
        assert!((k.cos_h - c).abs() < EPS && (k.sin_h - s).abs() < EPS, "{angle}: {k:?}");
        // The centre is half a length (2.5 m) behind the front bumper.
        assert!(
            (k.x - (10.0 - 2.5 * c)).abs() < EPS && (k.y - (20.0 - 2.5 * s)).abs() < EPS,
            "{angle}: {k:?}"
        );
        assert!((k.vx - 4.0 * c).abs() < EPS && (k.vy - 4.0 * s).abs() < EPS, "{angle}: {k:?}");
    }
}

#[test]
fn rows_are_normalised_clipped_ordered_and_padded() {
    let mut config = load("intersection").scenario.observation;
    config.order = Order::Sorted;
    let ego = vehicle("ego", 0.0, -60.0, 9.0, 0.0);
    let others = [
        vehicle("far", 150.0, -60.0, 20.0, 90.0), // 150 m east: beyond ±100 m, clipped
        vehicle("near", 10.0, -60.0, 40.0, 270.0), // 10 m east, heading west at 40 m/s
        vehicle("gone", 0.0, 200.0, 0.0, 0.0),    // 260 m away: out of the 180 m radius
        ego.clone(),                              // the ego itself is not repeated
    ];
    let obs = observe(&config, [0.0, 0.0], START, None, &ego, &others, &mut rng());
    assert_eq!((obs.rows, obs.features), (15, 7));
    assert_eq!(obs.ids[..3], [Some("ego".into()), Some("near".into()), Some("far".into())]);
    assert!(obs.ids[3..].iter().all(Option::is_none));
    let ego_row = obs.row(0);
    assert_eq!(ego_row[0], 1.0);
    assert!((ego_row[2] as f64 - (-62.5 / 100.0)).abs() < 1e-6, "{ego_row:?}");
    assert!((ego_row[4] as f64 - 9.0 / 20.0).abs() < 1e-6);
    let near = obs.row(1);
    assert!((near[1] as f64 - 0.125).abs() < 1e-6, "x = (10 + 2.5) / 100: {near:?}");
    assert_eq!(near[3], -1.0, "vx = -40 m/s clipped to -1");
    assert_eq!(obs.row(2)[1], 1.0, "x = 152.5 m clipped to 1");
    assert!(obs.values[3 * 7..].iter().all(|v| *v == 0.0), "absent rows are all zero");
}

#[test]
fn relative_frame_and_shuffled_order() {
    let mut config = load("roundabout").scenario.observation;
    config.frame = ReferenceFrame::Relative;
    config.order = Order::Sorted;
    let ego = vehicle("ego", 0.0, -60.0, 8.0, 0.0);
    let others: Vec<_> = (1..=6)
        .map(|i| vehicle(&format!("v{i}"), 0.0, -60.0 + 10.0 * i as f64, 8.0, 0.0))
        .collect();
    let obs = observe(&config, [0.0, 0.0], START, None, &ego, &others, &mut rng());
    // The ego row stays absolute; the others are relative to it.
    assert!((obs.row(0)[2] as f64 + 0.625).abs() < 1e-6);
    assert!((obs.row(1)[2] as f64 - 0.1).abs() < 1e-6, "{:?}", obs.row(1));
    assert_eq!(obs.row(1)[4], 0.0, "same velocity: relative vy 0");
    config.order = Order::Shuffled;
    let mut rows_taken = std::collections::BTreeSet::new();
    for seed in 0..20 {
        let shuffled = observe(
            &config,
            [0.0, 0.0],
            START,
            None,
            &ego,
            &others,
            &mut rand_chacha::ChaCha8Rng::seed_from_u64(seed),
        );
        assert_eq!(shuffled.ids[0].as_deref(), Some("ego"), "the ego stays first");
        let mut ids: Vec<_> = shuffled.ids[1..].iter().flatten().cloned().collect();
        ids.sort();
        assert_eq!(ids, (1..=6).map(|i| format!("v{i}")).collect::<Vec<_>>(), "the same vehicles");
        for (row, id) in shuffled.ids.iter().enumerate().skip(1) {
            match id {
                Some(id) => {
                    rows_taken.insert(row);
                    let sorted_row = obs.ids.iter().position(|o| o.as_ref() == Some(id)).unwrap();
                    assert_eq!(shuffled.row(row), obs.row(sorted_row), "{id}'s row moves whole");
                }
                None => assert!(
                    shuffled.row(row).iter().all(|v| *v == 0.0),
                    "an empty row stays all zero"
                ),
            }
        }
    }
    // The empty rows are shuffled in with the others (highway-env shuffles rows 1..V): the six
    // vehicles land in rows well past the sixth.
    assert!(rows_taken.iter().any(|&r| r > 6) && rows_taken.len() > 6, "{rows_taken:?}");
}

#[test]
fn vehicles_far_behind_the_ego_are_left_out_unless_it_sees_behind() {
    let mut config = load("intersection").scenario.observation;
    config.order = Order::Sorted;
    // The ego heads north; "behind" is along its heading, centre to centre.
    let ego = vehicle("ego", 0.0, -60.0, 9.0, 0.0);
    let others = [
        vehicle("ahead", 0.0, -30.0, 9.0, 0.0),
        vehicle("beside", 20.0, -60.0, 9.0, 270.0),
        vehicle("close_behind", 0.0, -68.0, 9.0, 0.0),
        vehicle("far_behind", 0.0, -75.0, 9.0, 0.0),
    ];
    let seen = |config: &cosim::scenario::ObservationSpec| {
        let mut ids: Vec<String> =
            observe(config, [0.0, 0.0], START, None, &ego, &others, &mut rng())
                .ids
                .into_iter()
                .flatten()
                .collect();
        ids.sort();
        ids
    };
    assert_eq!(seen(&config), ["ahead", "beside", "close_behind", "ego"]);
    config.see_behind = true;
    assert_eq!(seen(&config), ["ahead", "beside", "close_behind", "ego", "far_behind"]);
}

#[test]
fn only_the_nearest_fill_the_rows() {
    let mut config = load("intersection").scenario.observation;
    config.order = Order::Sorted;
    let ego = vehicle("ego", 0.0, 0.0, 0.0, 0.0);
    let others: Vec<_> =
        (1..=30).map(|i| vehicle(&format!("v{i:02}"), i as f64 * 3.0, 0.0, 0.0, 90.0)).collect();
    let obs = observe(&config, [0.0, 0.0], START, None, &ego, &others, &mut rng());
    let ids: Vec<_> = obs.ids.iter().flatten().cloned().collect();
    assert_eq!(ids.len(), 15);
    assert_eq!(ids[1..], (1..=14).map(|i| format!("v{i:02}")).collect::<Vec<_>>()[..]);
}

#[test]
fn the_ego_only_features_fill_the_egos_row_and_are_bounded() {
    use cosim::env::observation::bounds;
    use cosim::scenario::Feature;
    let mut config = load("roundabout").scenario.observation;
    config.features.push(Feature::TimeLeft);
    let ego = vehicle("ego", 0.0, -40.0, 8.0, 0.0);
    let others = [vehicle("v", 10.0, 0.0, 8.0, 90.0)];
    let at = EgoOnly::at(None, 4.0, 13.0);
    let obs = observe(&config, [0.0, 0.0], at, None, &ego, &others, &mut rng());
    assert!((obs.row(0)[7] as f64 - 9.0 / 13.0).abs() < 1e-6, "{:?}", obs.row(0));
    assert!(obs.values.chunks(8).skip(1).all(|row| row[7] == 0.0), "only the ego's row");
    // Past the limit (a decision that overran it) the clock stays at 0.
    assert_eq!(EgoOnly::at(None, 14.0, 13.0).time_left, 0.0);
    assert_eq!(bounds(&config)[7], (0.0, 1.0));
}

#[test]
fn the_studys_reward_terms() {
    let i = load("intersection").scenario.reward;
    let r = load("roundabout").scenario.reward;
    let d = |crashed, arrived, lane_change, speed_mps, target_index| Decision {
        crashed,
        arrived,
        lane_change,
        speed_mps,
        target_index,
        top_index: 2,
    };
    // Intersection: −5 collision, +1 when the target speed is the top one, 1 on arrival.
    assert_eq!(
        reward(&i, &d(false, false, false, 8.9, 1)).total,
        0.0,
        "binary: not the top target"
    );
    assert_eq!(
        reward(&i, &d(false, false, false, 3.0, 2)).total,
        1.0,
        "binary: the top target, whatever the speed"
    );
    assert!((reward(&i, &d(true, false, false, 9.0, 2)).total - (-4.0)).abs() < EPS);
    assert!((reward(&i, &d(false, true, false, 3.0, 0)).total - 1.0).abs() < EPS);
    // The linear option: the speed mapped from [7, 9] m/s.
    let linear = cosim::scenario::Reward {
        high_speed_by: cosim::scenario::SpeedMeasure::Speed,
        high_speed_range_mps: Some([7.0, 9.0]),
        ..i.clone()
    };
    assert!((reward(&linear, &d(false, false, false, 8.0, 1)).total - 0.5).abs() < EPS);
    // Roundabout: −1 collision, +0.5 × index/2, −0.05 per lane change, mapped from [−1.05, 1].
    let map = |x: f64| (x + 1.05) / 2.05;
    assert!((reward(&r, &d(false, false, true, 8.0, 1)).total - map(0.25 - 0.05)).abs() < EPS);
    assert!((reward(&r, &d(true, false, true, 0.0, 0)).total - map(-1.05)).abs() < EPS);
    assert!((reward(&r, &d(false, false, false, 16.0, 2)).total - map(0.5)).abs() < EPS);
    let terms = reward(&r, &d(false, false, true, 8.0, 2));
    assert_eq!((terms.collision, terms.high_speed, terms.lane_change), (0.0, 0.5, -0.05));
}

#[test]
fn nearness_is_the_distance_along_the_egos_lane_for_the_order_and_the_cut() {
    use cosim::scenario::Nearness;
    use cosim::sumo::net::Lane;
    // An L-shaped lane: north along x = 0 from y = −100 to 0, then east to x = 50.
    let lane = Lane {
        id: "l_0".into(),
        index: 0,
        length: 150.0,
        speed: 13.9,
        width: 3.2,
        shape: vec![(0.0, -100.0), (0.0, 0.0), (50.0, 0.0)],
    };
    // Projections: beyond the start (extended), on the corner's second leg, beyond the end.
    assert!((lane.longitudinal((1.0, -120.0)) + 20.0).abs() < 1e-9);
    assert!((lane.longitudinal((20.0, 2.0)) - 120.0).abs() < 1e-9);
    assert!((lane.longitudinal((70.0, 0.0)) - 170.0).abs() < 1e-9);
    let mut config = load("intersection").scenario.observation;
    config.order = Order::Sorted;
    config.frame = ReferenceFrame::Absolute;
    // The ego (centre at y = −52.5) heads north; "abreast" is 30 m to its side, level with it
    // along the lane; "ahead" is 12 m up the lane.
    let ego = vehicle("ego", 0.0, -50.0, 9.0, 0.0);
    let others =
        [vehicle("ahead", 0.0, -38.0, 9.0, 0.0), vehicle("abreast", 30.0, -51.0, 9.0, 0.0)];
    let order = |config: &cosim::scenario::ObservationSpec| -> Vec<String> {
        observe(config, [0.0, 0.0], START, Some(&lane), &ego, &others, &mut rng())
            .ids
            .into_iter()
            .flatten()
            .collect()
    };
    assert_eq!(config.nearest, Nearness::Lane, "the study's nearness by default");
    assert_eq!(order(&config)[1..], ["abreast", "ahead"]);
    config.nearest = Nearness::Euclidean;
    assert_eq!(order(&config)[1..], ["ahead", "abreast"]);
    // With one row for the others, the nearer by the key is the one kept.
    config.vehicles = 2;
    assert_eq!(order(&config), ["ego", "ahead"]);
    config.nearest = Nearness::Lane;
    assert_eq!(order(&config), ["ego", "abreast"]);
}
