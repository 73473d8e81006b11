//! The ego's surrogate safety measures: the extremes read after every decision are those of
//! SUMO's own SSM record of the same drive (its XML output, written when the simulation
//! closes), where a reading at the end alone misses close calls; and the scripted policies
//! order on the scorecard as they should.

use cosim::backend::{BackendKind, Control};
use cosim::env::safety::{SSM_MEASURES, SsmExtremes, ssm_extra_time_s};
use cosim::metrics::summary::NEAR_MISSES;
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

#[test]
fn scripted_policies_order_on_the_scorecard() {
    // Share of 40 intersection episodes per policy with each near miss (collisions apart).
    let shares = |action: Action| -> Vec<usize> {
        let mut env = make_env("intersection", &[], BackendKind::Traci);
        let mut counts = vec![0; NEAR_MISSES.len()];
        for seed in 0..40 {
            episode(&mut env, seed, action);
            let summary = env.summary().unwrap().clone();
            if summary.outcome == Some(cosim::env::outcome::Outcome::Collision) {
                continue;
            }
            for (count, measure) in counts.iter_mut().zip(&NEAR_MISSES) {
                *count += usize::from((measure.came_close)(&summary.ssm));
            }
        }
        env.close().unwrap();
        counts
    };
    let (faster, slower) = (shares(Action::Faster), shares(Action::Slower));
    // TTC below 1.5 s and PET below 1 s: driving on comes close, waiting does not. (Below 3 s
    // a waiting ego has them too: SSM's TTC is the follower's as well, and traffic closes up
    // behind a standing ego. DRAC above 3.4 m/s² is too rare in 40 episodes to order.)
    for i in [0, 2] {
        assert!(
            faster[i] > slower[i],
            "{}: faster {faster:?}, slower {slower:?}",
            NEAR_MISSES[i].label
        );
    }
    assert_eq!((slower[0], slower[3]), (0, 0), "slower never comes that close: {slower:?}");
}
