//! The ego's surrogate safety measures from SUMO's SSM device: which measures it is asked
//! for, and each episode's extremes. The device reports, on request, the extremes of its
//! *active* encounters only, and drops an encounter [`SSM_EXTRA_TIME_S`] after it ended; so
//! the extremes are read after every decision and folded over the episode (a reading at the
//! end alone misses every close call that ended earlier). With `safety.per_step`, every
//! simulation step of a decision is followed, for the time exposed to a low TTC (TET, TIT)
//! and the ego's jerk and braking ([`ExposureMeter`]), from the vehicles as SUMO reports them.

use super::action::EGO;
use super::observation::Kinematics;
use crate::backend::{Backend, BackendError, VehicleState};
pub use crate::scenario::{CONFLICT_TTC_S, HARD_BRAKING_MPS2, SERIOUS_TTC_S, Safety};

/// The measures the ego's SSM device computes.
pub const SSM_MEASURES: &str = "TTC DRAC PET MDRAC";

/// How long SUMO's SSM device keeps an encounter after it ended (its default), seconds;
/// episodes read the device more often than this ([`ssm_extra_time_s`]).
pub const SSM_EXTRA_TIME_S: f64 = 5.0;

/// The device's parameters read after a decision, in [`SsmExtremes::fold`]'s order.
const KEYS: [&str; 4] =
    ["device.ssm.minTTC", "device.ssm.minPET", "device.ssm.maxDRAC", "device.ssm.maxMDRAC"];

/// The SSM device's extra time for a decision period: SUMO's default, or longer where a
/// decision lasts as long, so that no encounter is dropped between two readings.
pub fn ssm_extra_time_s(decision_period_s: f64) -> f64 {
    SSM_EXTRA_TIME_S.max(2.0 * decision_period_s)
}

/// An episode's extreme surrogate safety measures; `None` where no encounter defined one.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SsmExtremes {
    /// Time to collision, seconds.
    pub min_ttc_s: Option<f64>,
    /// Post-encroachment time, seconds.
    pub min_pet_s: Option<f64>,
    /// Deceleration rate to avoid a crash, m/s².
    pub max_drac_mps2: Option<f64>,
    /// DRAC with the driver's reaction time (SUMO's default 1 s), m/s².
    pub max_mdrac_mps2: Option<f64>,
}

impl SsmExtremes {
    /// Reads `vehicle`'s SSM device now and folds its active encounters' extremes in.
    pub fn read(&mut self, backend: &mut dyn Backend, vehicle: &str) -> Result<(), BackendError> {
        let values = backend.vehicle_parameters(vehicle, &KEYS)?;
        let value = |i: usize| {
            values
                .get(i)
                .and_then(|v| v.as_deref()?.parse::<f64>().ok())
                .filter(|v| v.is_finite() && *v >= 0.0)
        };
        self.fold([value(0), value(1), value(2), value(3)]);
        Ok(())
    }

    /// Folds one reading in (TTC, PET, DRAC, MDRAC, as [`KEYS`]).
    pub fn fold(&mut self, [ttc, pet, drac, mdrac]: [Option<f64>; 4]) {
        let keep =
            |old: Option<f64>, new: Option<f64>, better: fn(f64, f64) -> f64| match (old, new) {
                (Some(a), Some(b)) => Some(better(a, b)),
                (a, b) => a.or(b),
            };
        self.min_ttc_s = keep(self.min_ttc_s, ttc, f64::min);
        self.min_pet_s = keep(self.min_pet_s, pet, f64::min);
        self.max_drac_mps2 = keep(self.max_drac_mps2, drac, f64::max);
        self.max_mdrac_mps2 = keep(self.max_mdrac_mps2, mdrac, f64::max);
    }
}

/// The time to collision of two vehicles held at their headings and speeds, their shapes
/// the rectangles SUMO gives them: the first time ≥ 0 at which the rectangles overlap
/// (0 where they already do), `None` where they never would. Exact for rectangles moving
/// without turning: they overlap exactly while their projections on each of the four edge
/// directions overlap.
pub fn box_ttc_s(a: &VehicleState, b: &VehicleState) -> Option<f64> {
    let (a, b) = (Moving::of(a), Moving::of(b));
    let (d, w) = (sub(b.centre, a.centre), sub(b.velocity, a.velocity));
    let (mut enter, mut exit) = (f64::NEG_INFINITY, f64::INFINITY);
    for axis in [a.forward, a.left(), b.forward, b.left()] {
        let reach = a.half_extent(axis) + b.half_extent(axis);
        let (gap, closing) = (dot(d, axis), dot(w, axis));
        if closing.abs() < 1e-12 {
            if gap.abs() > reach {
                return None;
            }
            continue;
        }
        let (t1, t2) = ((-reach - gap) / closing, (reach - gap) / closing);
        enter = enter.max(t1.min(t2));
        exit = exit.min(t1.max(t2));
    }
    (enter <= exit && exit >= 0.0).then_some(enter.max(0.0))
}

/// A vehicle as a rectangle: its centre, unit heading, half sizes and velocity, in the
/// network's frame.
struct Moving {
    centre: [f64; 2],
    forward: [f64; 2],
    half_length: f64,
    half_width: f64,
    velocity: [f64; 2],
}

impl Moving {
    fn of(v: &VehicleState) -> Moving {
        let k = Kinematics::of(v);
        Moving {
            centre: [k.x, k.y],
            forward: [k.cos_h, k.sin_h],
            half_length: v.length / 2.0,
            half_width: v.width / 2.0,
            velocity: [k.vx, k.vy],
        }
    }

    fn left(&self) -> [f64; 2] {
        [-self.forward[1], self.forward[0]]
    }

    /// Half the rectangle's extent along the unit `axis`.
    fn half_extent(&self, axis: [f64; 2]) -> f64 {
        self.half_length * dot(self.forward, axis).abs()
            + self.half_width * dot(self.left(), axis).abs()
    }
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

/// One simulation step of the ego, as the per-step measures saw it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepSample {
    pub time_s: f64,
    pub speed_mps: f64,
    /// The least [`box_ttc_s`] to any vehicle in view; `None` where none is on a collision course.
    pub min_ttc_s: Option<f64>,
}

/// An episode's exposure and comfort from every simulation step (`safety.per_step`):
/// Minderhoud & Bovy's time exposed (TET) and time integrated (TIT) below a TTC threshold,
/// the vehicles the ego came within a conflict's TTC of, and the ego's jerk and braking.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Exposure {
    /// Seconds with the TTC below `safety.conflict_ttc_s`, and Σ (threshold − TTC)·dt, s².
    pub tet_s: f64,
    pub tit_s2: f64,
    /// The same below `safety.serious_ttc_s`.
    pub tet_serious_s: f64,
    pub tit_serious_s2: f64,
    /// Vehicles whose TTC with the ego fell below `safety.conflict_ttc_s`, and below
    /// `safety.serious_ttc_s` (the near misses below each threshold, a vehicle counted once).
    pub conflicts: u32,
    pub serious_conflicts: u32,
    /// The least per-step [`box_ttc_s`], seconds.
    pub min_ttc_s: Option<f64>,
    /// The ego's largest |jerk| and its root mean square over the steps, m/s³.
    pub max_jerk_mps3: f64,
    pub rms_jerk_mps3: f64,
    /// The ego's largest deceleration, m/s² (positive).
    pub max_decel_mps2: f64,
    /// Brakings at `safety.hard_braking_mps2` or harder (each counted once, as it begins).
    pub hard_brakings: u32,
}

/// [`Exposure`] built one simulation step at a time.
#[derive(Debug, Clone, Default)]
pub struct ExposureMeter {
    thresholds: [f64; 2],
    hard_braking_mps2: f64,
    exposure: Exposure,
    samples: Vec<StepSample>,
    accel: Option<f64>,
    jerk_squares: f64,
    jerks: u32,
    /// The vehicles below each threshold so far (conflict, serious).
    conflicting: [std::collections::BTreeSet<String>; 2],
}

impl ExposureMeter {
    pub fn new(safety: &Safety) -> ExposureMeter {
        ExposureMeter {
            thresholds: [safety.conflict_ttc_s, safety.serious_ttc_s],
            hard_braking_mps2: safety.hard_braking_mps2,
            ..ExposureMeter::default()
        }
    }

    /// Adds a step of `dt_s` after which the simulation reports `watched` (the ego first);
    /// a step without the ego (it left, or crashed and was removed) adds nothing.
    pub fn add(&mut self, time_s: f64, dt_s: f64, watched: &[VehicleState]) {
        let Some((ego, others)) = watched.split_first().filter(|(e, _)| e.id == EGO) else {
            return;
        };
        let e = &mut self.exposure;
        let mut min_ttc: Option<f64> = None;
        for other in others {
            let Some(ttc) = box_ttc_s(ego, other) else { continue };
            for (threshold, below) in self.thresholds.iter().zip(&mut self.conflicting) {
                if ttc < *threshold {
                    below.insert(other.id.clone());
                }
            }
            min_ttc = Some(min_ttc.map_or(ttc, |m| m.min(ttc)));
        }
        [e.conflicts, e.serious_conflicts] = self.conflicting.each_ref().map(|s| s.len() as u32);
        if let Some(ttc) = min_ttc {
            e.min_ttc_s = Some(e.min_ttc_s.map_or(ttc, |m| m.min(ttc)));
            let [conflict, serious] = self.thresholds;
            if ttc < conflict {
                (e.tet_s, e.tit_s2) = (e.tet_s + dt_s, e.tit_s2 + (conflict - ttc) * dt_s);
            }
            if ttc < serious {
                e.tet_serious_s += dt_s;
                e.tit_serious_s2 += (serious - ttc) * dt_s;
            }
        }
        if let Some(last) = self.samples.last() {
            let accel = (ego.speed - last.speed_mps) / dt_s;
            e.max_decel_mps2 = e.max_decel_mps2.max(-accel);
            let braking_before = self.accel.is_some_and(|a| a <= -self.hard_braking_mps2);
            if accel <= -self.hard_braking_mps2 && !braking_before {
                e.hard_brakings += 1;
            }
            if let Some(before) = self.accel {
                let jerk = (accel - before) / dt_s;
                e.max_jerk_mps3 = e.max_jerk_mps3.max(jerk.abs());
                self.jerk_squares += jerk * jerk;
                self.jerks += 1;
                e.rms_jerk_mps3 = (self.jerk_squares / f64::from(self.jerks)).sqrt();
            }
            self.accel = Some(accel);
        }
        self.samples.push(StepSample { time_s, speed_mps: ego.speed, min_ttc_s: min_ttc });
    }

    pub fn exposure(&self) -> Exposure {
        self.exposure
    }

    /// Every step added, in order: the log the measures come from.
    pub fn samples(&self) -> &[StepSample] {
        &self.samples
    }
}
