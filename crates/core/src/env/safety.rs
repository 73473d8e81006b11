//! The ego's surrogate safety measures from SUMO's SSM device: which measures it is asked
//! for, and each episode's extremes. The device reports, on request, the extremes of its
//! *active* encounters only, and drops an encounter [`SSM_EXTRA_TIME_S`] after it ended; so
//! the extremes are read after every decision and folded over the episode (a reading at the
//! end alone misses every close call that ended earlier).

use crate::backend::{Backend, BackendError};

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
