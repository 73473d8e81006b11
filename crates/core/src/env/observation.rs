//! The V×F kinematic observation (docs/design.md, "Observation"): the ego's row first, then the
//! nearest other vehicles within the perception radius, each `[presence, x, y, vx, vy, cos_h,
//! sin_h]` (in the scenario's feature order), normalised and clipped; absent rows all zero; the
//! ego-only features (the light ahead, the time left) in the ego's row. The SUMO ids of the rows
//! travel beside the numbers.

use rand::seq::SliceRandom;

use crate::backend::VehicleState;
use crate::scenario::{BEHIND_CUT_M, Feature, Nearness, ObservationSpec, Order, ReferenceFrame};
use crate::sumo::net::{Lane, Net, edge_of};

/// The light ahead of the ego (the `signal` features).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NextSignal {
    /// Red or yellow: anything but green (`G`, `g`) or off (`O`, `o`).
    pub stop: bool,
    /// From the ego's front bumper to the stop line, metres.
    pub distance_m: f64,
}

/// The light at the end of the ego's edge on the way into the next edge of `route`, from the
/// network's fixed-time programme at `time_s` (after a step of `step_s`); `None` on a
/// junction, on the last edge, or where no light controls the way.
pub fn next_signal(
    net: &Net,
    route: &[String],
    ego: &VehicleState,
    time_s: f64,
    step_s: f64,
) -> Option<NextSignal> {
    let here = route.iter().position(|e| e == edge_of(&ego.lane))?;
    let next = route.get(here + 1)?;
    let (tl, index) = net.signal_on_way(&ego.lane, next)?;
    let state = net.signals.get(tl)?.state_at(time_s, step_s, index)?;
    let length = net.lane(&ego.lane)?.length;
    Some(NextSignal {
        stop: !matches!(state, b'G' | b'g' | b'O' | b'o'),
        distance_m: (length - ego.lane_position).max(0.0),
    })
}

/// What only the ego's row carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EgoOnly {
    /// The light ahead (the `signal` features), where there is one.
    pub signal: Option<NextSignal>,
    /// The share of the episode's time limit still to run, within [0, 1] (`time_left`).
    pub time_left: f64,
}

impl EgoOnly {
    /// At `elapsed_s` into an episode of `time_limit_s`, with `signal` ahead.
    pub fn at(signal: Option<NextSignal>, elapsed_s: f64, time_limit_s: f64) -> EgoOnly {
        EgoOnly { signal, time_left: (1.0 - elapsed_s / time_limit_s).clamp(0.0, 1.0) }
    }
}

/// One observation: `rows × features` numbers, row-major, and the id behind each row.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    pub rows: usize,
    pub features: usize,
    pub values: Vec<f32>,
    /// The vehicle behind each row (`None` for an absent row).
    pub ids: Vec<Option<String>>,
}

impl Observation {
    pub fn row(&self, i: usize) -> &[f32] {
        &self.values[i * self.features..(i + 1) * self.features]
    }
}

/// A vehicle's kinematics in the net's frame: the centre of its body (SUMO reports the front
/// bumper), its velocity components and heading, from SUMO's navigational angle (0 = north,
/// clockwise): heading φ = π/2 − θ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
    pub cos_h: f64,
    pub sin_h: f64,
}

impl Kinematics {
    pub fn of(v: &VehicleState) -> Kinematics {
        let phi = std::f64::consts::FRAC_PI_2 - v.angle.to_radians();
        let (sin_h, cos_h) = phi.sin_cos();
        let half = v.length / 2.0;
        Kinematics {
            x: v.x - half * cos_h,
            y: v.y - half * sin_h,
            vx: v.speed * cos_h,
            vy: v.speed * sin_h,
            cos_h,
            sin_h,
        }
    }
}

/// Builds the observation from the ego and the vehicles around it (`others` may include the
/// ego and vehicles beyond the radius: they are left out here, as are vehicles more than
/// [`BEHIND_CUT_M`] behind the ego unless `see_behind`). Absolute positions are measured from
/// `centre`, the junction's; `ego_only` holds what only the ego's row carries;
/// `ego_lane` the lane the ego is on, along which nearness is measured (straight-line where it
/// is unknown or the scenario says so). `rng` shuffles rows 1.. (empty rows included) when the
/// scenario asks for it.
pub fn observe(
    config: &ObservationSpec,
    centre: [f64; 2],
    ego_only: EgoOnly,
    ego_lane: Option<&Lane>,
    ego: &VehicleState,
    others: &[VehicleState],
    rng: &mut impl rand::Rng,
) -> Observation {
    let (rows, features) = (config.vehicles, config.features.len());
    let mut obs =
        Observation { rows, features, values: vec![0.0; rows * features], ids: vec![None; rows] };
    let me = Kinematics::of(ego);
    let lane = ego_lane.filter(|_| config.nearest == Nearness::Lane);
    let my_along = lane.map(|l| l.longitudinal((me.x, me.y)));
    // Signed distance ahead of the ego: along its lane, or along its heading.
    let ahead = |k: &Kinematics| match (lane, my_along) {
        (Some(l), Some(mine)) => l.longitudinal((k.x, k.y)) - mine,
        _ => (k.x - me.x) * me.cos_h + (k.y - me.y) * me.sin_h,
    };
    // Each vehicle in range with its sort key (distance along the lane, or straight-line),
    // each measure computed once.
    let mut near: Vec<(f64, &VehicleState, Kinematics)> = others
        .iter()
        .filter(|v| v.id != ego.id)
        .filter_map(|v| {
            let k = Kinematics::of(v);
            let distance = ((k.x - me.x).powi(2) + (k.y - me.y).powi(2)).sqrt();
            if distance > config.perception_radius_m {
                return None;
            }
            let along = ahead(&k);
            let key = if lane.is_some() { along.abs() } else { distance };
            (config.see_behind || along >= -BEHIND_CUT_M).then_some((key, v, k))
        })
        .collect();
    near.sort_by(|a, b| a.0.total_cmp(&b.0).then_with(|| a.1.id.cmp(&b.1.id)));
    near.truncate(rows.saturating_sub(1));
    // Which row each vehicle takes: in order, or a permutation of all rows after the ego's
    // (the empty rows shuffled in with the others).
    let mut slots: Vec<usize> = (1..rows).collect();
    if config.order == Order::Shuffled {
        slots.shuffle(rng);
    }
    let centre =
        Kinematics { x: centre[0], y: centre[1], vx: 0.0, vy: 0.0, cos_h: 0.0, sin_h: 0.0 };
    write_row(&mut obs, 0, config, &ego.id, me, centre);
    let origin = if config.frame == ReferenceFrame::Relative { me } else { centre };
    for ((_, v, k), row) in near.into_iter().zip(slots) {
        write_row(&mut obs, row, config, &v.id, k, origin);
    }
    for (j, feature) in config.features.iter().enumerate() {
        obs.values[j] = match (feature, ego_only.signal) {
            (Feature::Signal, Some(light)) => f32::from(u8::from(light.stop)),
            (Feature::Signal, None) => 0.0,
            (Feature::SignalDistance, Some(light)) => {
                (light.distance_m / config.position_range_m).min(1.0) as f32
            }
            (Feature::SignalDistance, None) => 1.0,
            (Feature::TimeLeft, _) => ego_only.time_left as f32,
            _ => continue,
        };
    }
    obs
}

/// Each feature's range in an observation of `config` (low, high): presence, cos and sin as
/// they are; positions and velocities within [−1, 1] when clipped, unbounded otherwise; the
/// ego-only features within [0, 1].
pub fn bounds(config: &ObservationSpec) -> Vec<(f32, f32)> {
    let scaled = if config.clip { (-1.0, 1.0) } else { (f32::NEG_INFINITY, f32::INFINITY) };
    config
        .features
        .iter()
        .map(|feature| match feature {
            Feature::Presence | Feature::Signal | Feature::SignalDistance | Feature::TimeLeft => {
                (0.0, 1.0)
            }
            Feature::X | Feature::Y | Feature::Vx | Feature::Vy => scaled,
            Feature::CosH | Feature::SinH => (-1.0, 1.0),
        })
        .collect()
}

fn write_row(
    obs: &mut Observation,
    row: usize,
    config: &ObservationSpec,
    id: &str,
    k: Kinematics,
    o: Kinematics,
) {
    let (p, v) = (config.position_range_m, config.velocity_range_mps);
    let scale = |value: f64, range: f64| {
        let s = value / range;
        if config.clip { s.clamp(-1.0, 1.0) } else { s }
    };
    for (j, feature) in config.features.iter().enumerate() {
        let value = match feature {
            Feature::Presence => 1.0,
            Feature::X => scale(k.x - o.x, p),
            Feature::Y => scale(k.y - o.y, p),
            Feature::Vx => scale(k.vx - o.vx, v),
            Feature::Vy => scale(k.vy - o.vy, v),
            Feature::CosH => k.cos_h,
            Feature::SinH => k.sin_h,
            // The ego's row has them (`observe`); nobody else's light or clock is observed.
            Feature::Signal | Feature::SignalDistance | Feature::TimeLeft => 0.0,
        };
        obs.values[row * obs.features + j] = value as f32;
    }
    obs.ids[row] = Some(id.to_owned());
}
