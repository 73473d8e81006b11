//! The ego's surrogate safety measures: the extremes read after every decision are those of
//! SUMO's own SSM record of the same drive (its XML output, written when the simulation
//! closes), where a reading at the end alone misses close calls; and the scripted policies
//! order on the scorecard as they should.

use cosim::backend::{BackendKind, Control, VehicleState};
use cosim::env::safety::{SSM_MEASURES, SsmExtremes, box_ttc_s, ssm_extra_time_s};
use cosim::metrics::summary::SCORECARD;
use cosim::metrics::{EpisodeRecord, Place, RunLabels};
use cosim::scenario::Action;

use crate::env::{episode, make_env};
use crate::support::load;

/// Every `value="…"` of the `tag` elements in SUMO's SSM output (NA left out).
fn values(xml: &str, tag: &str) -> Vec<f64> {
    let open = format!("<{tag} ");
    xml.split(&open)
        .skip(1)
        .filter_map(|element| {
            let value = element.split("value=\"").nth(1)?.split('"').next()?;
            value.parse().ok()
        })
        .collect()
}

/// A blind drive towards the intersection (right of way ignored): 9 m/s for a few seconds,
/// then standing until 18 s have passed, the device read each second; the last reading alone, the extremes
/// over all, and SUMO's SSM output; `None` where the ego collided or left within the drive
/// (its device then ends between two readings).
fn drive(kind: BackendKind, seed: u64) -> Option<(SsmExtremes, SsmExtremes, String)> {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("ssm.xml");
    let extra_time = ssm_extra_time_s(1.0).to_string();
    let args = load("intersection").sumo_args(seed).with([
        "--device.ssm.explicit",
        "ego",
        "--device.ssm.measures",
        SSM_MEASURES,
        "--device.ssm.extratime",
        extra_time.as_str(),
        "--device.ssm.file",
        file.to_str().unwrap(),
    ]);
    let mut backend = kind.open().unwrap();
    backend.load(&args).unwrap();
    backend.step(30.0).unwrap();
    backend
        .apply(&[
            Control::AddVehicle {
                id: "ego".into(),
                route: vec!["south_in".into(), "west_out".into()],
                vtype: "ego".into(),
                depart_lane: "best".into(),
                depart_pos: 100.0,
                depart_speed: 6.0,
            },
            Control::SetSpeedMode { id: "ego".into(), mode: 32 },
        ])
        .unwrap();
    let (mut last, mut over_all, mut whole) =
        (SsmExtremes::default(), SsmExtremes::default(), true);
    for k in 1..=18 {
        let speed = if k <= 2 + seed % 4 { 9.0 } else { 0.0 };
        backend.apply(&[Control::SetSpeed { id: "ego".into(), speed }]).unwrap();
        let report = backend.step(30.0 + k as f64).unwrap();
        if report.colliding.iter().chain(&report.arrived).any(|id| id == "ego") {
            whole = false;
            break;
        }
        last = SsmExtremes::default();
        last.read(backend.as_mut(), "ego").unwrap();
        over_all.read(backend.as_mut(), "ego").unwrap();
    }
    backend.close().unwrap();
    let xml = std::fs::read_to_string(&file).unwrap();
    whole.then_some((last, over_all, xml))
}

#[test]
fn the_extremes_read_after_every_decision_are_those_of_sumos_own_ssm_record() {
    let (mut compared, mut missed_at_the_end) = (0, 0);
    for kind in [BackendKind::Traci, BackendKind::Native] {
        for seed in 0..12 {
            let Some((last, over_all, xml)) = drive(kind, seed) else { continue };
            let min = |v: Vec<f64>| v.into_iter().reduce(f64::min);
            let max = |v: Vec<f64>| v.into_iter().reduce(f64::max);
            let close = |a: Option<f64>, b: Option<f64>| match (a, b) {
                (Some(a), Some(b)) => (a - b).abs() < 0.006,
                _ => false,
            };
            // SUMO writes the encounters that were conflicts (TTC below 3 s, PET below 2 s,
            // DRAC above 3 m/s²): an extreme past the threshold is one of them.
            missed_at_the_end += usize::from(last != over_all);
            let case = format!("{kind:?} seed {seed}: read {over_all:?}\n{xml}");
            if over_all.min_ttc_s.is_some_and(|t| t < 3.0) {
                assert!(close(over_all.min_ttc_s, min(values(&xml, "minTTC"))), "TTC, {case}");
                compared += 1;
            }
            if over_all.max_drac_mps2.is_some_and(|d| d > 3.0) {
                assert!(
                    close(over_all.max_drac_mps2, max(values(&xml, "maxDRAC"))),
                    "DRAC, {case}"
                );
            }
            if over_all.min_pet_s.is_some_and(|t| t < 2.0) {
                assert!(close(over_all.min_pet_s, min(values(&xml, "PET"))), "PET, {case}");
            }
        }
    }
    assert!(compared >= 4, "drives with a conflict to compare: {compared}");
    assert!(missed_at_the_end > 0, "no drive whose extreme had ended before its end");
}

/// The scorecard of 40 intersection episodes of always `action`, per-step measures on.
fn scorecard_of(action: Action) -> Vec<Option<f64>> {
    let mut env = make_env("intersection", &["safety.per_step=true"], BackendKind::Traci);
    let labels = RunLabels {
        run_id: "scripted".into(),
        scenario: "intersection".into(),
        algo: format!("{action:?}"),
        backend: "traci".into(),
        phase: "test".into(),
        sumo_version: String::new(),
    };
    let records: Vec<EpisodeRecord> = (0..40)
        .map(|seed| {
            episode(&mut env, seed, action);
            let at = Place { seed, sumo_seed: seed, trial: 0, episode: seed, global_step: 0 };
            EpisodeRecord::new(&labels, at, 0.0, env.summary().unwrap()).unwrap()
        })
        .collect();
    env.close().unwrap();
    let records: Vec<&EpisodeRecord> = records.iter().collect();
    SCORECARD.iter().map(|line| (line.of_trial)(&records)).collect()
}

#[test]
fn scripted_policies_order_on_the_scorecard() {
    let (faster, slower) = (scorecard_of(Action::Faster), scorecard_of(Action::Slower));
    let line = |name: &str| SCORECARD.iter().position(|l| l.column == name).unwrap();
    let pair = |name: &str| (faster[line(name)].unwrap(), slower[line(name)].unwrap());
    let why = format!("faster {faster:?}, slower {slower:?}");
    // Driving on comes close, waiting does not: a TTC below 1.5 s, a PET below 1 s, time
    // spent below 1.5 s. (Below 3 s a waiting ego has them too: a TTC is the follower's as
    // well, and traffic closes up behind a standing ego. DRAC above 3.4 m/s² is too rare in
    // 40 episodes to order.)
    for name in ["near_miss_ttc_1_5", "near_miss_pet_1", "tet_serious"] {
        let (f, s) = pair(name);
        assert!(f > 0.0 && s == 0.0, "{name}: {why}");
    }
    assert_eq!(pair("near_miss_drac_3_4").1, 0.0, "{why}");
    // Waiting brakes twice (to half speed, to a stop), hard; driving on seldom brakes.
    let (f, s) = pair("hard_brakings");
    assert!(f < 0.5 && s >= 1.0, "hard brakings: {why}");
    assert!(pair("max_decel").1 >= 4.0, "{why}");
}

fn car(id: &str, front: [f64; 2], angle: f64, speed: f64) -> VehicleState {
    VehicleState {
        id: id.into(),
        x: front[0],
        y: front[1],
        speed,
        angle,
        lane: String::new(),
        lane_index: 0,
        lane_position: 0.0,
        length: 5.0,
        width: 2.0,
        distance: 0.0,
    }
}

#[test]
fn the_ttc_of_two_rectangles_held_at_their_headings_and_speeds() {
    let close = |a: Option<f64>, b: f64| a.is_some_and(|a| (a - b).abs() < 1e-9);
    // Following on one lane: 20 m from the leader's rear to the follower's front, closing at
    // 5 m/s. (A position is the vehicle's front; 0° is north.)
    let (follower, leader) = (car("f", [0.0, 0.0], 0.0, 10.0), car("l", [0.0, 25.0], 0.0, 5.0));
    assert!(close(box_ttc_s(&follower, &leader), 4.0));
    assert!(close(box_ttc_s(&leader, &follower), 4.0), "the pair's TTC, whoever follows");
    // Opening gap, and oncoming traffic on the next lane (3.5 m apart): never.
    assert_eq!(box_ttc_s(&car("f", [0.0, 0.0], 0.0, 5.0), &car("l", [0.0, 25.0], 0.0, 10.0)), None);
    let oncoming = car("o", [3.5, 40.0], 180.0, 10.0);
    assert_eq!(box_ttc_s(&follower, &oncoming), None);
    // Head-on in one lane: 35 m between the fronts, 5 m + 5 m of cars, closing at 20 m/s.
    let head_on = car("h", [0.0, 35.0], 180.0, 10.0);
    assert!(close(box_ttc_s(&follower, &head_on), 1.75));
    // Crossing: a car heading east whose front is 10 m west of the ego's path, level with the
    // ego's front. The ego (10 m/s north) is clear of it after 0.6 s, before it arrives at 0.9 s.
    let crossing = car("c", [-10.0, 0.0], 90.0, 10.0);
    assert_eq!(box_ttc_s(&follower, &crossing), None);
    // The same car 5 m further north: the ego is still in its way when its front reaches the
    // ego's left side (1 m west of the path's centre), at 0.9 s.
    let crossing = car("c", [-10.0, 5.0], 90.0, 10.0);
    assert!(close(box_ttc_s(&follower, &crossing), 0.9), "{:?}", box_ttc_s(&follower, &crossing));
    // Overlapping already: 0.
    assert!(close(box_ttc_s(&follower, &car("x", [1.0, 2.0], 0.0, 0.0)), 0.0));
}

#[test]
fn the_per_step_measures_are_those_of_the_episodes_step_log_and_change_no_episode() {
    let dt = 0.1;
    let mut stepped = make_env("intersection", &["safety.per_step=true"], BackendKind::Traci);
    let mut plain = make_env("intersection", &[], BackendKind::Traci);
    let (mut braked, mut exposed) = (0, 0);
    for (seed, action) in (0..6).zip([Action::Slower, Action::Faster].into_iter().cycle()) {
        let steps = episode(&mut stepped, seed, action);
        let again = episode(&mut plain, seed, action);
        let (summary, other) = (stepped.summary().unwrap().clone(), plain.summary().unwrap());
        assert_eq!((summary.outcome, summary.ssm), (other.outcome, other.ssm), "seed {seed}");
        assert_eq!(steps.len(), again.len(), "seed {seed}");
        assert!(other.exposure.is_none(), "no per-step measures without safety.per_step");
        let e = summary.exposure.expect("per-step measures");
        // Recomputed from the log: Minderhoud & Bovy's sums, speeds differenced twice.
        let log = stepped.step_samples();
        let (mut tet, mut tit, mut tet_serious) = (0.0, 0.0, 0.0);
        for ttc in log.iter().filter_map(|s| s.min_ttc_s) {
            if ttc < 3.0 {
                (tet, tit) = (tet + dt, tit + (3.0 - ttc) * dt);
            }
            if ttc < 1.5 {
                tet_serious += dt;
            }
        }
        let accel: Vec<f64> =
            log.windows(2).map(|w| (w[1].speed_mps - w[0].speed_mps) / dt).collect();
        let jerk: Vec<f64> = accel.windows(2).map(|w| (w[1] - w[0]) / dt).collect();
        let hard =
            (0..accel.len()).filter(|&i| accel[i] <= -4.0 && (i == 0 || accel[i - 1] > -4.0));
        let near = |a: f64, b: f64| (a - b).abs() < 1e-9;
        let why = format!("seed {seed} {action:?}: {e:?}");
        assert!(
            near(e.tet_s, tet) && near(e.tit_s2, tit) && near(e.tet_serious_s, tet_serious),
            "{why}"
        );
        let max_decel = accel.iter().fold(0.0f64, |m, a| m.max(-a));
        let max_jerk = jerk.iter().fold(0.0f64, |m, j| m.max(j.abs()));
        let rms = if jerk.is_empty() {
            0.0
        } else {
            (jerk.iter().map(|j| j * j).sum::<f64>() / jerk.len() as f64).sqrt()
        };
        assert!(
            near(e.max_decel_mps2, max_decel)
                && near(e.max_jerk_mps3, max_jerk)
                && near(e.rms_jerk_mps3, rms),
            "{why}"
        );
        assert_eq!(e.hard_brakings as usize, hard.count(), "{why}");
        let least = log.iter().filter_map(|s| s.min_ttc_s).reduce(f64::min);
        assert_eq!(e.min_ttc_s, least, "{why}");
        // The log has every simulation step from the ego's first observation on.
        let span = log.last().unwrap().time_s - log[0].time_s;
        assert!(
            near(span, dt * (log.len() - 1) as f64)
                || summary.outcome == Some(cosim::env::outcome::Outcome::Collision),
            "{why}"
        );
        braked += usize::from(e.hard_brakings > 0);
        exposed += usize::from(e.tet_s > 0.0);
    }
    assert!(braked > 0 && exposed > 0, "episodes that brake hard and that spend time below 3 s");
    stepped.close().unwrap();
    plain.close().unwrap();
}
