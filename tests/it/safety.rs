//! The ego's surrogate safety measures: the extremes read after every decision are those of
//! SUMO's own SSM record of the same drive (its XML output, written when the simulation
//! closes), where a reading at the end alone misses close calls; the per-step measures are
//! those recomputed from SUMO's own record of every vehicle at every step (its FCD output),
//! with a TTC found another way; and the scripted policies order on the scorecard as they
//! should.

use std::collections::{BTreeSet, HashMap};

use cosim::backend::{BackendKind, Control, VehicleState};
use cosim::env::EpisodeSummary;
use cosim::env::outcome::Outcome;
use cosim::env::safety::{SSM_MEASURES, SsmExtremes, StepSample, box_ttc_s, ssm_extra_time_s};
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
fn the_per_step_option_changes_no_episode() {
    let mut stepped = make_env("intersection", &["safety.per_step=true"], BackendKind::Traci);
    let mut plain = make_env("intersection", &[], BackendKind::Traci);
    for (seed, action) in (0..6).zip([Action::Slower, Action::Faster].into_iter().cycle()) {
        let steps = episode(&mut stepped, seed, action);
        let again = episode(&mut plain, seed, action);
        let (summary, other) = (stepped.summary().unwrap(), plain.summary().unwrap());
        assert_eq!((summary.outcome, summary.ssm), (other.outcome, other.ssm), "seed {seed}");
        assert_eq!(steps.len(), again.len(), "seed {seed}");
        assert!(summary.exposure.is_some(), "seed {seed}");
        assert!(other.exposure.is_none(), "no per-step measures without safety.per_step");
    }
    stepped.close().unwrap();
    plain.close().unwrap();
}

/// A vehicle at one step of SUMO's own FCD output: id, type, front position, heading (°,
/// clockwise from north) and speed.
struct Probe {
    id: String,
    vtype: String,
    front: [f64; 2],
    angle: f64,
    speed: f64,
}

/// SUMO's FCD output, step by step: (time, the vehicles).
fn fcd_steps(path: &std::path::Path) -> Vec<(f64, Vec<Probe>)> {
    let mut steps: Vec<(f64, Vec<Probe>)> = Vec::new();
    cosim::sumo::xml::read_elements(path, |el| {
        let real = |key: &str| el.attr(key).unwrap().parse::<f64>().unwrap();
        match el.name.as_str() {
            "timestep" => steps.push((real("time"), Vec::new())),
            "vehicle" => steps.last_mut().unwrap().1.push(Probe {
                id: el.attr("id").unwrap().to_owned(),
                vtype: el.attr("type").unwrap().to_owned(),
                front: [real("x"), real("y")],
                angle: real("angle"),
                speed: real("speed"),
            }),
            _ => {}
        }
    })
    .unwrap();
    steps
}

/// Every vType's (length, width) in the scenario's additional files.
fn vtype_sizes(scenario: &cosim::scenario::LoadedScenario) -> HashMap<String, [f64; 2]> {
    let cosim::sumo::args::Inputs::Files { additional, .. } = &scenario.sumo_args(0).inputs else {
        panic!("the intersection loads files");
    };
    let mut sizes = HashMap::new();
    for file in additional {
        cosim::sumo::xml::read_elements(file, |el| {
            if el.name == "vType" {
                let real = |key: &str| el.attr(key).unwrap().parse::<f64>().unwrap();
                sizes.insert(el.attr("id").unwrap().to_owned(), [real("length"), real("width")]);
            }
        })
        .unwrap();
    }
    sizes
}

/// A vehicle's unit heading in the network's frame (SUMO's angle: 0° north, clockwise).
fn heading(p: &Probe) -> [f64; 2] {
    let (sin, cos) = p.angle.to_radians().sin_cos();
    [sin, cos]
}

/// A vehicle's rectangle: its corners, from its front, heading and size.
fn corners(p: &Probe, [length, width]: [f64; 2]) -> [[f64; 2]; 4] {
    let f = heading(p);
    let (l, front) = ([-f[1], f[0]], p.front);
    let at = |along: f64, side: f64| {
        [front[0] - f[0] * along + l[0] * side, front[1] - f[1] * along + l[1] * side]
    };
    [at(0.0, width / 2.0), at(0.0, -width / 2.0), at(length, -width / 2.0), at(length, width / 2.0)]
}

/// Whether two convex quadrilaterals overlap: a corner of one inside the other, or two edges
/// crossing (no projections, unlike cosim's own test).
fn overlap(a: &[[f64; 2]; 4], b: &[[f64; 2]; 4]) -> bool {
    let cross = |o: [f64; 2], p: [f64; 2], q: [f64; 2]| {
        (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0])
    };
    let inside = |poly: &[[f64; 2]; 4], q: [f64; 2]| {
        let sides: Vec<f64> = (0..4).map(|i| cross(poly[i], poly[(i + 1) % 4], q)).collect();
        sides.iter().all(|s| *s >= 0.0) || sides.iter().all(|s| *s <= 0.0)
    };
    let crossing = |p: [f64; 2], q: [f64; 2], r: [f64; 2], s: [f64; 2]| {
        cross(p, q, r) * cross(p, q, s) < 0.0 && cross(r, s, p) * cross(r, s, q) < 0.0
    };
    a.iter().any(|&q| inside(b, q))
        || b.iter().any(|&q| inside(a, q))
        || (0..4).any(|i| (0..4).any(|j| crossing(a[i], a[(i + 1) % 4], b[j], b[(j + 1) % 4])))
}

/// The first time at which the two rectangles touch, by ray casting (no projections, unlike
/// cosim's own test): 0 where they overlap already, else the first time a corner of either,
/// moving with the pair's relative velocity, meets an edge of the other (translating convex
/// shapes first touch corner to edge).
fn cast_ttc_s(a: (&Probe, [f64; 2]), b: (&Probe, [f64; 2])) -> Option<f64> {
    let (pa, pb) = (corners(a.0, a.1), corners(b.0, b.1));
    if overlap(&pa, &pb) {
        return Some(0.0);
    }
    let velocity = |p: &Probe| heading(p).map(|h| h * p.speed);
    let (va, vb) = (velocity(a.0), velocity(b.0));
    let w = [vb[0] - va[0], vb[1] - va[1]];
    let cross = |u: [f64; 2], v: [f64; 2]| u[0] * v[1] - u[1] * v[0];
    // The time at which `p + w·t` crosses the segment `q`–`r`.
    let hit = |p: [f64; 2], w: [f64; 2], q: [f64; 2], r: [f64; 2]| {
        let e = [r[0] - q[0], r[1] - q[1]];
        let denominator = cross(w, e);
        if denominator.abs() < 1e-12 {
            return None;
        }
        let d = [q[0] - p[0], q[1] - p[1]];
        let (t, s) = (cross(d, e) / denominator, cross(d, w) / denominator);
        (t >= 0.0 && (0.0..=1.0).contains(&s)).then_some(t)
    };
    let casts = |from: &[[f64; 2]; 4], w: [f64; 2], onto: &[[f64; 2]; 4]| -> Vec<f64> {
        let edges = |p: [f64; 2]| (0..4).filter_map(move |i| hit(p, w, onto[i], onto[(i + 1) % 4]));
        from.iter().flat_map(|&p| edges(p)).collect()
    };
    casts(&pb, w, &pa).into_iter().chain(casts(&pa, [-w[0], -w[1]], &pb)).reduce(f64::min)
}

/// One intersection episode of always `action` with SUMO's FCD output on, per-step measures
/// on: the episode's summary, its step log, SUMO's record and the vTypes' sizes.
fn recorded_episode(seed: u64, action: Action) -> (EpisodeSummary, Vec<StepSample>, Record) {
    let dir = tempfile::tempdir().unwrap();
    let fcd = dir.path().join("fcd.xml");
    let extra = format!(
        "sumo.extra_args=[\"--time-to-impatience\", \"0\", \"--fcd-output\", {:?}, \"--precision\", \"6\"]",
        fcd.to_str().unwrap()
    );
    let overrides = ["safety.per_step=true", "traffic.start=warmup", extra.as_str()];
    let mut env = make_env("intersection", &overrides, BackendKind::Traci);
    episode(&mut env, seed, action);
    let (summary, log) = (env.summary().unwrap().clone(), env.step_samples().to_vec());
    let sizes = vtype_sizes(env.scenario());
    env.close().unwrap();
    (summary, log, Record { steps: fcd_steps(&fcd), sizes })
}

/// SUMO's FCD output of a drive, and the vTypes' (length, width).
struct Record {
    steps: Vec<(f64, Vec<Probe>)>,
    sizes: HashMap<String, [f64; 2]>,
}

/// One step as recomputed from SUMO's record: the ego's speed, the least TTC and the
/// vehicles below each threshold (3 s, 1.5 s).
struct Recomputed {
    speed: f64,
    min_ttc: Option<f64>,
    below: [Vec<String>; 2],
}

impl Record {
    /// The steps at the simulation times `times` (TraCI's, after each step), with the vehicles
    /// within `radius` of the ego. SUMO labels a step's output with the time the step began,
    /// one step length before TraCI's.
    fn recompute(&self, times: &[f64], dt: f64, radius: f64) -> Vec<Option<Recomputed>> {
        let step_at = |t: f64| self.steps.iter().find(|(at, _)| (at + dt - t).abs() < 1e-6);
        let size = |p: &Probe| self.sizes[&p.vtype];
        times
            .iter()
            .map(|&t| {
                let vehicles = &step_at(t)?.1;
                let ego = vehicles.iter().find(|v| v.id == "ego")?;
                let mut step =
                    Recomputed { speed: ego.speed, min_ttc: None, below: Default::default() };
                for other in vehicles.iter().filter(|v| v.id != "ego") {
                    let gap = (other.front[0] - ego.front[0]).hypot(other.front[1] - ego.front[1]);
                    let Some(ttc) = cast_ttc_s((ego, size(ego)), (other, size(other)))
                        .filter(|_| gap <= radius)
                    else {
                        continue;
                    };
                    for (threshold, below) in [3.0, 1.5].iter().zip(&mut step.below) {
                        if ttc < *threshold {
                            below.push(other.id.clone());
                        }
                    }
                    step.min_ttc = Some(step.min_ttc.map_or(ttc, |m| m.min(ttc)));
                }
                Some(step)
            })
            .collect()
    }
}

#[test]
fn the_per_step_measures_are_those_recomputed_from_sumos_own_record_of_the_episode() {
    let scenario = load("intersection").scenario;
    let (dt, radius) = (0.1, scenario.observation.perception_radius_m);
    let (mut exposed, mut serious, mut braked) = (0, 0, 0);
    let actions = [Action::Faster, Action::Idle, Action::Slower];
    for (seed, action) in (0..6).zip(actions.into_iter().cycle()) {
        let (summary, log, record) = recorded_episode(seed, action);
        let e = summary.exposure.expect("per-step measures");
        let why = format!("seed {seed} {action:?}: cosim {e:?}");
        let times: Vec<f64> = log.iter().map(|s| s.time_s).collect();
        let steps: Vec<Recomputed> =
            record.recompute(&times, dt, radius).into_iter().flatten().collect();
        assert_eq!(steps.len(), times.len(), "SUMO's record has every step of the log: {why}");
        // The log has every simulation step from the ego's first observation on, up to a crash.
        let gaps = times.windows(2).filter(|w| (w[1] - w[0] - dt).abs() > 1e-6).count();
        assert!(gaps == 0 || summary.outcome == Some(Outcome::Collision), "{why}");
        let (mut tet, mut tit, mut tet_serious, mut tit_serious) = (0.0, 0.0, 0.0, 0.0);
        for ttc in steps.iter().filter_map(|s| s.min_ttc) {
            if ttc < 3.0 {
                (tet, tit) = (tet + dt, tit + (3.0 - ttc) * dt);
            }
            if ttc < 1.5 {
                (tet_serious, tit_serious) = (tet_serious + dt, tit_serious + (1.5 - ttc) * dt);
            }
        }
        let distinct =
            |k: usize| steps.iter().flat_map(|s| &s.below[k]).collect::<BTreeSet<_>>().len();
        let least = steps.iter().filter_map(|s| s.min_ttc).reduce(f64::min);
        let accel: Vec<f64> = steps.windows(2).map(|w| (w[1].speed - w[0].speed) / dt).collect();
        let jerk: Vec<f64> = accel.windows(2).map(|w| (w[1] - w[0]) / dt).collect();
        let near = |a: f64, b: f64, tol: f64| (a - b).abs() < tol;
        assert!(
            near(e.tet_s, tet, 1e-9) && near(e.tet_serious_s, tet_serious, 1e-9),
            "TET {tet} {tet_serious}, {why}"
        );
        assert!(
            near(e.tit_s2, tit, 1e-4) && near(e.tit_serious_s2, tit_serious, 1e-4),
            "TIT {tit} {tit_serious}, {why}"
        );
        assert_eq!(
            (e.conflicts as usize, e.serious_conflicts as usize),
            (distinct(0), distinct(1)),
            "{why}"
        );
        match (e.min_ttc_s, least) {
            (Some(a), Some(b)) => assert!(near(a, b, 1e-4), "least TTC {b}, {why}"),
            (a, b) => assert_eq!(a, b, "least TTC, {why}"),
        }
        let max_decel = accel.iter().fold(0.0f64, |m, a| m.max(-a));
        let max_jerk = jerk.iter().fold(0.0f64, |m, j| m.max(j.abs()));
        let rms = (jerk.iter().map(|j| j * j).sum::<f64>() / jerk.len().max(1) as f64).sqrt();
        assert!(near(e.max_decel_mps2, max_decel, 1e-3), "max decel {max_decel}, {why}");
        assert!(
            near(e.max_jerk_mps3, max_jerk, 1e-2) && near(e.rms_jerk_mps3, rms, 1e-2),
            "jerk {max_jerk} {rms}, {why}"
        );
        let hard =
            (0..accel.len()).filter(|&i| accel[i] <= -4.0 && (i == 0 || accel[i - 1] > -4.0));
        assert_eq!(e.hard_brakings as usize, hard.count(), "{why}");
        exposed += usize::from(tet > 0.0);
        serious += distinct(1);
        braked += e.hard_brakings;
    }
    assert!(
        exposed > 0 && serious > 0 && braked > 0,
        "episodes below 3 s, vehicles below 1.5 s, hard brakings: {exposed}, {serious}, {braked}"
    );
}
