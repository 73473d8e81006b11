//! A generated scenario measured before it is used (`cosim scenario new`, `cosim run --net`):
//! its traffic alone for an hour (sustainable: the backlog does not grow; safe: no collision),
//! then SUMO's own driver as the ego (the safe reference: at most 1 % collisions, success in
//! most) and the other scripted policies on fixed seeds. Where it fails, the causes it can
//! identify are removed and the scenario measured again, a bounded number of times: contacts
//! of the junction check on the network's geometry (a vehicle standing on the junction
//! touched by one passing it, as on imported junctions whose left-turners wait with a corner
//! in the oncoming lane) get a tolerance; where SUMO's driver hits the challenger, the
//! challenger is removed; otherwise the demand is lowered (`traffic.density`).

use super::error::StudyError;
use std::path::Path;
use std::time::Instant;

use crate::agent::baseline::Baseline;
use crate::agent::policy::Policy;
use crate::backend::BackendKind;
use crate::config::Override;
use crate::env::outcome::Outcome;
use crate::metrics::{EpisodeRecord, Rates};
use crate::scenario::{LoadedScenario, Scenario};
use crate::study::eval::{Protocol, evaluate};
use cosim_core::env::CHALLENGER;
use cosim_core::env::cause::STOPPED_MPS;
use cosim_core::metrics::summary::collision_kinds;
use cosim_core::sumo::headless;

/// What a calibrated scenario must show.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criteria {
    /// Simulated seconds of traffic alone after the warm-up (an hour).
    pub traffic_s: f64,
    /// Episodes of each scripted policy (at least 100 for the SUMO driver's rates to mean 1 %).
    pub episodes: u64,
    pub max_sumo_collision_pct: f64,
    pub min_sumo_success_pct: f64,
    /// Vehicles the backlog (waiting for insertion or still in the network) may grow by
    /// between the half hour and the hour, at least: a quarter of its size at the half hour
    /// where that is more (its ordinary ups and downs).
    pub backlog_slack: u64,
    /// Tries, each with the demand lowered by [`Criteria::demand_factor`].
    pub tries: usize,
    pub demand_factor: f64,
}

impl Default for Criteria {
    fn default() -> Self {
        Criteria {
            traffic_s: 3600.0,
            episodes: 100,
            max_sumo_collision_pct: 1.0,
            min_sumo_success_pct: 50.0,
            backlog_slack: 10,
            tries: 4,
            demand_factor: 0.6,
        }
    }
}

/// How far two vehicles' shapes may overlap on a junction before SUMO's junction check calls
/// it a collision, where the calibration found the network's geometry to be the cause
/// (`--collision.check-junctions.mingap`). On the RESCO cologne1 junction (an OpenStreetMap
/// import), a left-turner waiting at its internal junction has a front corner about 0.2 m into
/// the oncoming lane; physical crashes overlap far more within a step.
pub const JUNCTION_TOLERANCE_M: f64 = 0.3;

/// The seed of every calibration run (its episodes are the test protocol's of this seed).
pub const SEED: u64 = 1;

/// The traffic alone, without the ego, measured at the half hour and the hour.
#[derive(Debug, Clone, PartialEq)]
pub struct TrafficCheck {
    pub inserted: u64,
    pub arrived: u64,
    /// Waiting for insertion, or inserted and not arrived, at the half hour and the hour.
    pub backlog_half: u64,
    pub backlog_end: u64,
    pub collisions: u64,
    /// Arrivals per simulated minute in the second half hour (the traffic's steady state).
    pub per_minute: f64,
    /// Junction collisions whose victim stood.
    pub standing_junction_contacts: u64,
    /// Simulated seconds after the warm-up.
    pub seconds: f64,
}

/// One measurement of the scenario at one demand.
#[derive(Debug, Clone)]
pub struct Try {
    pub density: f64,
    pub challenger: bool,
    /// [`JUNCTION_TOLERANCE_M`] applied.
    pub junction_tolerance: bool,
    pub traffic: TrafficCheck,
    /// Each scripted policy's rates (SUMO's driver last; the others only where it passed),
    /// once the traffic passed.
    pub policies: Vec<(Baseline, Rates)>,
    /// The conditions it failed, each with the value measured.
    pub failed: Vec<String>,
    /// SUMO's driver collided with the challenger.
    pub hit_challenger: bool,
    /// Of the collisions (the traffic's alone, then SUMO's driver's), those on a junction
    /// whose victim stood: the signature of the junction check on the network's geometry.
    pub collisions: u64,
    pub standing_junction_contacts: u64,
}

impl Try {
    /// The geometry looks like the cause: most collisions are junction contacts with a
    /// standing vehicle.
    fn geometry_suspected(&self) -> bool {
        self.collisions > 0 && 2 * self.standing_junction_contacts >= self.collisions
    }
}

/// The calibration: every try, the last one deciding.
#[derive(Debug, Clone)]
pub struct Calibration {
    pub tries: Vec<Try>,
    pub wall_s: f64,
}

impl Calibration {
    pub fn passed(&self) -> bool {
        self.tries.last().is_some_and(|t| t.failed.is_empty())
    }

    /// Sets the demand, challenger and junction tolerance of the last try in `scenario`.
    pub fn apply(&self, scenario: &mut Scenario) {
        let last = self.tries.last().expect("a calibration has a try");
        scenario.traffic.density = last.density;
        scenario.traffic.challenger = last.challenger;
        if last.junction_tolerance {
            scenario.sumo.extra_args.extend(tolerance_args());
        }
    }

    /// The lines printed and written at the head of the scenario file.
    pub fn lines(&self, arms: usize) -> Vec<String> {
        let mut lines = Vec::new();
        for (k, t) in self.tries.iter().enumerate() {
            let verdict = if t.failed.is_empty() { "passed".into() } else { t.failed.join("; ") };
            lines.push(format!(
                "calibration try {}: density {} ({}{}), {} veh/min through the junction, {} inserted, \
                 {} arrived, backlog {} → {}, {} traffic collisions in {} s: {verdict}",
                k + 1,
                t.density,
                if t.challenger { "challenger" } else { "no challenger" },
                if t.junction_tolerance {
                    format!(", junction contacts below {JUNCTION_TOLERANCE_M} m overlap ignored")
                } else {
                    String::new()
                },
                round1(t.traffic.per_minute),
                t.traffic.inserted,
                t.traffic.arrived,
                t.traffic.backlog_half,
                t.traffic.backlog_end,
                t.traffic.collisions,
                t.traffic.seconds,
            ));
        }
        if let Some(last) = self.tries.last() {
            if arms > 0 {
                lines.push(format!(
                    "calibration demand: {} of the generated flows, {:.3} veh/s on each of {arms} arms",
                    last.density,
                    last.density * cosim_core::scenario::generate::arm_flow_per_s(arms)
                ));
            }
            if !last.policies.is_empty() {
                let episodes = last.policies[0].1.episodes;
                lines.push(format!(
                    "calibration policies ({episodes} episodes each, seed {SEED}): collision / success / freezing %"
                ));
                for (policy, r) in &last.policies {
                    lines.push(format!(
                        "  {:<7} {:>5.1} / {:>5.1} / {:>5.1}",
                        policy.name(),
                        r.collision,
                        r.success,
                        r.freezing
                    ));
                }
            }
        }
        lines.push(format!(
            "calibration {} in {:.0} s",
            if self.passed() { "passed" } else { "FAILED" },
            self.wall_s
        ));
        lines
    }
}

fn round1(v: f64) -> f64 {
    (v * 10.0).round() / 10.0
}

/// Measures the scenario at `path`; with `adjust`, lowers the demand (and drops the
/// challenger where SUMO's driver hits it) until it passes or the tries run out.
pub fn calibrate(
    path: &Path,
    criteria: &Criteria,
    adjust: bool,
    program: &Path,
) -> Result<Calibration, StudyError> {
    let started = Instant::now();
    let base = Scenario::load(path, &[])?.scenario;
    let (mut density, mut challenger, mut tolerance) =
        (base.traffic.density, base.traffic.challenger, false);
    let mut tries = Vec::new();
    for k in 0..criteria.tries.max(1) {
        let mut extra = base.sumo.extra_args.clone();
        if tolerance {
            extra.extend(tolerance_args());
        }
        let extra = toml::Value::Array(extra.into_iter().map(toml::Value::String).collect());
        let overrides: Vec<Override> = [
            format!("traffic.density={density}"),
            format!("traffic.challenger={challenger}"),
            format!("sumo.extra_args={extra}"),
        ]
        .iter()
        .map(|o| o.parse().map_err(StudyError::Invalid))
        .collect::<Result<_, StudyError>>()?;
        let scenario = Scenario::load(path, &overrides)?;
        let mut t = measure(&scenario, criteria, density, challenger, program)?;
        t.junction_tolerance = tolerance;
        tracing::debug!("calibration try {}: density {density}: {:?}", k + 1, t.failed);
        let passed = t.failed.is_empty();
        let (geometry, hit_challenger) = (t.geometry_suspected(), t.hit_challenger);
        tries.push(t);
        if passed {
            break;
        }
        // The network's geometry is not its demand: a tolerance is tried for its own too.
        if geometry && !tolerance {
            tolerance = true;
        } else if !adjust {
            break;
        } else if hit_challenger && challenger {
            challenger = false;
        } else {
            density = round3(density * criteria.demand_factor);
        }
    }
    Ok(Calibration { tries, wall_s: started.elapsed().as_secs_f64() })
}

/// SUMO's options for [`JUNCTION_TOLERANCE_M`].
fn tolerance_args() -> [String; 2] {
    ["--collision.check-junctions.mingap".into(), format!("-{JUNCTION_TOLERANCE_M}")]
}

fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

fn measure(
    scenario: &LoadedScenario,
    criteria: &Criteria,
    density: f64,
    challenger: bool,
    program: &Path,
) -> Result<Try, StudyError> {
    let traffic = traffic_alone(scenario, criteria.traffic_s)?;
    let mut failed = Vec::new();
    let slack = criteria.backlog_slack.max(traffic.backlog_half / 4);
    if traffic.backlog_end > traffic.backlog_half + slack {
        failed.push(format!(
            "not sustainable: the backlog (waiting for insertion or in the network) grew from {} to {} vehicles between the half hour and the hour (at most {slack} more)",
            traffic.backlog_half, traffic.backlog_end
        ));
    }
    if traffic.collisions > 0 {
        failed.push(format!(
            "the traffic alone collided {} times in {} s (none accepted)",
            traffic.collisions, criteria.traffic_s
        ));
    }
    let mut t = Try {
        density,
        challenger,
        junction_tolerance: false,
        collisions: traffic.collisions,
        standing_junction_contacts: traffic.standing_junction_contacts,
        traffic,
        policies: Vec::new(),
        failed,
        hit_challenger: false,
    };
    if !t.failed.is_empty() {
        return Ok(t);
    }
    // SUMO's driver first: where it fails, the others are not played.
    let sumo_records = play(scenario, Baseline::Sumo, criteria.episodes, program)?;
    let sumo = Rates::of(&sumo_records);
    let crashed: Vec<&EpisodeRecord> =
        sumo_records.iter().filter(|r| r.outcome == Outcome::Collision).collect();
    t.hit_challenger =
        crashed.iter().any(|r| r.summary.collision_with.as_deref() == Some(CHALLENGER));
    t.collisions += crashed.len() as u64;
    t.standing_junction_contacts += crashed
        .iter()
        .filter_map(|r| r.summary.cause.as_ref())
        .filter(|c| {
            let standing = if c.ego_collider { c.partner_speed_mps } else { c.ego_speed_mps };
            c.kind == "junction" && standing < STOPPED_MPS
        })
        .count() as u64;
    if sumo.collision > criteria.max_sumo_collision_pct {
        let kinds = collision_kinds(&crashed)
            .iter()
            .map(|k| format!("{} × {}", k.collisions, k.label))
            .collect::<Vec<_>>()
            .join(", ");
        let challenger = crashed
            .iter()
            .filter(|r| r.summary.collision_with.as_deref() == Some(CHALLENGER))
            .count();
        t.failed.push(format!(
            "SUMO's driver collided in {:.1} % of {} episodes (at most {} %): {kinds}; {challenger} with the challenger",
            sumo.collision, sumo.episodes, criteria.max_sumo_collision_pct
        ));
    }
    if sumo.success < criteria.min_sumo_success_pct {
        t.failed.push(format!(
            "SUMO's driver succeeded in {:.1} % of {} episodes (at least {} %; frozen {:.1} %, blocked {:.1} %)",
            sumo.success, sumo.episodes, criteria.min_sumo_success_pct, sumo.freezing, sumo.blocked
        ));
    }
    if t.failed.is_empty() {
        for baseline in [Baseline::Idle, Baseline::Faster, Baseline::Slower, Baseline::Random] {
            let records = play(scenario, baseline, criteria.episodes, program)?;
            t.policies.push((baseline, Rates::of(&records)));
        }
    }
    t.policies.push((Baseline::Sumo, sumo));
    Ok(t)
}

/// The scenario's traffic alone for `seconds` after its warm-up, measured at the half way.
fn traffic_alone(scenario: &LoadedScenario, seconds: f64) -> Result<TrafficCheck, StudyError> {
    let args = scenario.sumo_args(SEED);
    let start = scenario.scenario.traffic.warmup_s;
    // One run, its counts read at the half hour and at the end.
    let end = headless::run(&args, start + seconds)?;
    let at = |t: f64| end.counts_at(t).unwrap_or_default();
    let (half, last) = (at(start + seconds / 2.0), at(start + seconds));
    let backlog = |c: headless::Counts| c.waiting + c.inserted.saturating_sub(c.arrived);
    Ok(TrafficCheck {
        inserted: last.inserted,
        arrived: last.arrived,
        backlog_half: backlog(half),
        backlog_end: backlog(last),
        collisions: end.collisions,
        standing_junction_contacts: end
            .collision_records
            .iter()
            .filter(|c| c.kind == "junction" && c.victim_speed_mps < STOPPED_MPS)
            .count() as u64,
        per_minute: last.arrived.saturating_sub(half.arrived) as f64 / (seconds / 2.0 / 60.0),
        seconds,
    })
}

/// `episodes` test episodes of `baseline` on the calibration seed.
fn play(
    scenario: &LoadedScenario,
    baseline: Baseline,
    episodes: u64,
    program: &Path,
) -> Result<Vec<EpisodeRecord>, StudyError> {
    let dir = tempfile::tempdir()?;
    let protocol = Protocol::new(1, episodes, SEED)?;
    let mut policy = Policy::Baseline(baseline);
    let done = evaluate(
        scenario.clone(),
        &mut policy,
        &protocol,
        BackendKind::Traci,
        dir.path(),
        program,
    )?;
    Ok(done.records)
}
