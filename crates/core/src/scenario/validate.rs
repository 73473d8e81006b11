//! A scenario checked against its network before anything runs: each table's keys in the
//! file's order, every error naming the key, its line and what is accepted; and what the check
//! measures on the way (the ego's start position, its path and its vType's limits).

use std::collections::{BTreeMap, BTreeSet, HashSet};
use std::path::PathBuf;

use super::{LoadedScenario, Scenario, SpeedMeasure};
use crate::config::{ConfigError, Loaded};
use crate::sumo::args::MANAGED_OPTIONS;
use crate::sumo::demand;
use crate::sumo::net::Net;
use crate::sumo::xml;

/// SUMO's default acceleration and deceleration of a passenger car, m/s².
const SUMO_DEFAULT_ACCEL_MPS2: f64 = 2.6;
const SUMO_DEFAULT_DECEL_MPS2: f64 = 4.5;

/// Validates a scenario read from its file (paths already resolved).
pub(super) fn validate(loaded: &Loaded<Scenario>) -> Result<LoadedScenario, ConfigError> {
    let check = Check { loaded, s: &loaded.value };
    check.name()?;
    let net = check.sumo()?;
    let sumo_additional = check.traffic()?;
    check.episode()?;
    let start_lane_pos_m = check.ego(&net)?;
    let (ego_accel_mps2, ego_decel_mps2) = check.vtypes(&net)?;
    let ego = &check.s.ego;
    let ego_path =
        net.route_path(&ego.route, start_lane_pos_m, ego.goal_distance_m).ok_or_else(|| {
            loaded.invalid(
                "ego.route",
                format!(
                    "its edges are connected, but no lane of one leads to the next in {}",
                    net.path.display()
                ),
            )
        })?;
    check.actions()?;
    check.reward()?;
    check.observation(&net)?;
    check.safety()?;
    Ok(LoadedScenario {
        scenario: check.s.clone(),
        path: loaded.path.clone(),
        net,
        start_lane_pos_m,
        ego_path,
        ego_accel_mps2,
        ego_decel_mps2,
        sumo_additional,
    })
}

/// The checks of one scenario file.
struct Check<'a> {
    loaded: &'a Loaded<Scenario>,
    s: &'a Scenario,
}

impl Check<'_> {
    fn bad(&self, key: &str, message: impl Into<String>) -> Result<(), ConfigError> {
        Err(self.loaded.invalid(key, message))
    }

    fn positive(&self, key: &str, v: f64) -> Result<(), ConfigError> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            self.bad(key, format!("{v} must be a number > 0"))
        }
    }

    fn non_negative(&self, key: &str, v: f64) -> Result<(), ConfigError> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            self.bad(key, format!("{v} must be a number >= 0"))
        }
    }

    fn finite(&self, key: &str, v: f64) -> Result<(), ConfigError> {
        if v.is_finite() { Ok(()) } else { self.bad(key, format!("{v} must be a finite number")) }
    }

    fn name(&self) -> Result<(), ConfigError> {
        let name = &self.s.name;
        if name.trim().is_empty() || name.contains(['/', ' ']) {
            self.bad(
                "name",
                format!("{name:?} must be a non-empty name without spaces or slashes"),
            )?;
        }
        Ok(())
    }

    /// `[sumo]`; the network, loaded.
    fn sumo(&self) -> Result<Net, ConfigError> {
        let f = &self.s.sumo;
        if !(f.step_length_s.is_finite() && f.step_length_s > 0.0 && f.step_length_s <= 1.0) {
            self.bad(
                "sumo.step_length_s",
                format!("{} must be in (0, 1] seconds", f.step_length_s),
            )?;
        }
        for (key, files) in [("sumo.routes", &f.routes), ("sumo.additional", &f.additional)] {
            for file in files.iter().filter(|file| !file.is_file()) {
                self.bad(key, format!("file {} does not exist", file.display()))?;
            }
        }
        let managed =
            |a: &&String| MANAGED_OPTIONS.contains(&a.split('=').next().unwrap_or_default());
        if let Some(opt) = f.extra_args.iter().find(managed) {
            self.bad(
                "sumo.extra_args",
                format!(
                    "{opt} is set by cosim itself (from the scenario and the run's seed); remove it"
                ),
            )?;
        }
        if f.routes.is_empty() {
            self.bad("sumo.routes", "needs at least one route file (the demand)")?;
        }
        if !f.net.is_file() {
            self.bad("sumo.net", format!("file {} does not exist", f.net.display()))?;
        }
        Net::load(&f.net).map_err(|e| self.loaded.invalid("sumo.net", e.to_string()))
    }

    /// `[traffic]`; the additional files SUMO is given (see `LoadedScenario::sumo_additional`).
    fn traffic(&self) -> Result<Vec<PathBuf>, ConfigError> {
        let t = &self.s.traffic;
        self.non_negative("traffic.density", t.density)?;
        if !(0.0..=1.0).contains(&t.challenger_probability) {
            self.bad(
                "traffic.challenger_probability",
                format!("{} must be a probability from 0 to 1", t.challenger_probability),
            )?;
        }
        if !(0.0..=1.0).contains(&t.anomalous_share) {
            self.bad(
                "traffic.anomalous_share",
                format!("{} must be a share from 0 to 1", t.anomalous_share),
            )?;
        }
        let sumo_additional =
            demand::with_anomalous_share(&self.s.sumo.additional, t.anomalous_share)
                .map_err(|e| self.loaded.invalid("traffic.anomalous_share", e.to_string()))?;
        self.non_negative("traffic.warmup_s", t.warmup_s)?;
        self.non_negative("traffic.warmup_jitter_s", t.warmup_jitter_s)?;
        self.positive("traffic.challenger_speed_mps", t.challenger_speed_mps)?;
        if t.pool_size < 2 {
            self.bad(
                "traffic.pool_size",
                format!(
                    "{} must be 2 or more (half for training, half for test seeds)",
                    t.pool_size
                ),
            )?;
        }
        Ok(sumo_additional)
    }

    /// `[episode]`.
    fn safety(&self) -> Result<(), ConfigError> {
        let s = &self.s.safety;
        self.positive("safety.conflict_ttc_s", s.conflict_ttc_s)?;
        self.positive("safety.serious_ttc_s", s.serious_ttc_s)?;
        self.positive("safety.hard_braking_mps2", s.hard_braking_mps2)?;
        if s.serious_ttc_s > s.conflict_ttc_s {
            self.bad(
                "safety.serious_ttc_s",
                format!(
                    "{} s is above safety.conflict_ttc_s ({} s): a serious conflict is the closer one",
                    s.serious_ttc_s, s.conflict_ttc_s
                ),
            )?;
        }
        Ok(())
    }

    fn episode(&self) -> Result<(), ConfigError> {
        let (e, step_s) = (&self.s.episode, self.s.sumo.step_length_s);
        self.positive("episode.time_limit_s", e.time_limit_s)?;
        self.positive("episode.decision_period_s", e.decision_period_s)?;
        let steps = e.decision_period_s / step_s;
        if (steps - steps.round()).abs() > 1e-6 || steps.round() < 1.0 {
            self.bad(
                "episode.decision_period_s",
                format!(
                    "{} s is not a whole number of SUMO steps of {step_s} s (sumo.step_length_s)",
                    e.decision_period_s
                ),
            )?;
        }
        Ok(())
    }

    /// `[ego]`'s route, goal and start; the start's position on the route's first lane.
    fn ego(&self, net: &Net) -> Result<f64, ConfigError> {
        self.ego_route(net)?;
        let ego = &self.s.ego;
        let goal = net.edge(&ego.goal_edge).expect("checked: on the route, so in the net");
        let goal_len = goal.lanes.iter().map(|l| l.length).fold(f64::INFINITY, f64::min);
        let d = ego.goal_distance_m;
        if !(d.is_finite() && d >= 0.0 && d <= goal_len) {
            self.bad(
                "ego.goal_distance_m",
                format!(
                    "{d} m must be from 0 to the length of {:?} ({goal_len:.2} m)",
                    ego.goal_edge
                ),
            )?;
        }
        self.non_negative("ego.start_speed_mps", ego.start_speed_mps)?;
        self.positive("ego.start_distance_m", ego.start_distance_m)?;
        let first = net.edge(&ego.route[0]).expect("checked: in the net");
        let [cx, cy] = self.s.sumo.junction_centre_m;
        self.finite("sumo.junction_centre_m", cx)?;
        self.finite("sumo.junction_centre_m", cy)?;
        first
            .lanes
            .first()
            .and_then(|lane| lane.position_at_distance_from((cx, cy), ego.start_distance_m))
            .ok_or_else(|| {
                self.loaded.invalid(
                    "ego.start_distance_m",
                    format!(
                        "no point of edge {:?} (the route's first) is {} m from the junction \
                         centre ({cx}, {cy})",
                        first.id, ego.start_distance_m
                    ),
                )
            })
    }

    /// The ego's route: edges of the network, each connected to the next, the goal on it.
    fn ego_route(&self, net: &Net) -> Result<(), ConfigError> {
        let ego = &self.s.ego;
        if ego.route.is_empty() {
            self.bad("ego.route", "needs at least one edge")?;
        }
        for edge in ego.route.iter().filter(|edge| net.edge(edge).is_none()) {
            let known: Vec<&str> = net.normal_edge_ids().collect();
            self.bad(
                "ego.route",
                format!(
                    "edge {edge:?} is not in {}; its edges are: {}",
                    net.path.display(),
                    known.join(", ")
                ),
            )?;
        }
        for pair in ego.route.windows(2).filter(|pair| !net.connected(&pair[0], &pair[1])) {
            self.bad(
                "ego.route",
                format!(
                    "edge {:?} has no connection to {:?} in {}",
                    pair[0],
                    pair[1],
                    net.path.display()
                ),
            )?;
        }
        if !ego.route.contains(&ego.goal_edge) {
            self.bad(
                "ego.goal_edge",
                format!("{:?} is not on ego.route {:?}", ego.goal_edge, ego.route),
            )?;
        }
        Ok(())
    }

    /// The ego's and the challenger's vTypes defined by the files; the ego's acceleration and
    /// deceleration (SUMO's defaults where it sets none).
    fn vtypes(&self, net: &Net) -> Result<(f64, f64), ConfigError> {
        let (f, t, ego) = (&self.s.sumo, &self.s.traffic, &self.s.ego);
        let vtypes = vtypes(f.additional.iter().chain(&f.routes))
            .map_err(|e| self.loaded.invalid("sumo.additional", e.to_string()))?;
        let listed = || vtypes.keys().map(String::as_str).collect::<Vec<_>>().join(", ");
        let Some(ego_type) = vtypes.get(&ego.vtype) else {
            return Err(self.loaded.invalid(
                "ego.vtype",
                format!(
                    "{:?} is not defined in sumo.additional or sumo.routes; they define: {}",
                    ego.vtype,
                    listed()
                ),
            ));
        };
        if t.challenger && !vtypes.contains_key(&t.challenger_vtype) {
            self.bad(
                "traffic.challenger_vtype",
                format!("{:?} is not defined; the files define: {}", t.challenger_vtype, listed()),
            )?;
        }
        if t.challenger && net.crossing_entries(&ego.route[0]).is_empty() {
            self.bad(
                "traffic.challenger",
                format!(
                    "no other edge with a way straight on enters the junction at the end of \
                     {:?}: set it to false",
                    ego.route[0]
                ),
            )?;
        }
        let limit = |key: &str, default: f64| {
            let value = ego_type.get(key).and_then(|v| v.parse::<f64>().ok());
            value.filter(|v| *v > 0.0).unwrap_or(default)
        };
        Ok((limit("accel", SUMO_DEFAULT_ACCEL_MPS2), limit("decel", SUMO_DEFAULT_DECEL_MPS2)))
    }

    /// `[actions]`.
    fn actions(&self) -> Result<(), ConfigError> {
        let a = &self.s.actions;
        if a.set.is_empty() {
            self.bad(
                "actions.set",
                "needs at least one action (LANE_LEFT, IDLE, LANE_RIGHT, FASTER, SLOWER)",
            )?;
        }
        let mut seen = HashSet::new();
        if let Some(dup) = a.set.iter().find(|x| !seen.insert(**x)) {
            self.bad("actions.set", format!("{dup:?} is listed twice"))?;
        }
        if a.target_speeds_mps.is_empty() {
            self.bad("actions.target_speeds_mps", "needs at least one speed")?;
        }
        for &v in &a.target_speeds_mps {
            self.non_negative("actions.target_speeds_mps", v)?;
        }
        if a.target_speeds_mps.windows(2).any(|w| w[0] >= w[1]) {
            self.bad(
                "actions.target_speeds_mps",
                format!("{:?} must be strictly ascending", a.target_speeds_mps),
            )?;
        }
        Ok(())
    }

    /// `[reward]`.
    fn reward(&self) -> Result<(), ConfigError> {
        let r = &self.s.reward;
        for (key, v) in [
            ("reward.collision", r.collision),
            ("reward.high_speed", r.high_speed),
            ("reward.lane_change", r.lane_change),
            ("reward.arrived", r.arrived),
        ] {
            self.finite(key, v)?;
        }
        let range = |[lo, hi]: [f64; 2]| lo.is_finite() && hi.is_finite() && lo < hi;
        match (r.high_speed_by, r.high_speed_range_mps) {
            (SpeedMeasure::Speed, None) => self.bad(
                "reward.high_speed_range_mps",
                "is required when reward.high_speed_by = \"speed\" (for example [7.0, 9.0])",
            )?,
            (_, Some([lo, hi])) if !range([lo, hi]) => self.bad(
                "reward.high_speed_range_mps",
                format!("[{lo}, {hi}] must be [low, high] with low < high"),
            )?,
            _ => {}
        }
        if let Some([lo, hi]) = r.normalize_from
            && !range([lo, hi])
        {
            self.bad(
                "reward.normalize_from",
                format!("[{lo}, {hi}] must be [low, high] with low < high"),
            )?;
        }
        Ok(())
    }

    /// `[observation]`.
    fn observation(&self, net: &Net) -> Result<(), ConfigError> {
        let o = &self.s.observation;
        if !(1..=1024).contains(&o.vehicles) {
            self.bad(
                "observation.vehicles",
                format!("{} must be from 1 to 1024 rows", o.vehicles),
            )?;
        }
        let mut seen = BTreeSet::new();
        if o.features.is_empty() {
            self.bad("observation.features", "needs at least one feature")?;
        }
        if let Some(dup) = o.features.iter().find(|x| !seen.insert(format!("{x:?}"))) {
            self.bad("observation.features", format!("{dup:?} is listed twice"))?;
        }
        if o.features.iter().any(|f| f.is_signal()) {
            self.fixed_time_signals(net)?;
        }
        self.positive("observation.perception_radius_m", o.perception_radius_m)?;
        self.positive("observation.position_range_m", o.position_range_m)?;
        self.positive("observation.velocity_range_mps", o.velocity_range_mps)
    }

    /// The signal features come from fixed-time programmes: every light on the ego's way has one.
    fn fixed_time_signals(&self, net: &Net) -> Result<(), ConfigError> {
        for pair in self.s.ego.route.windows(2) {
            let lane = net.edge(&pair[0]).and_then(|e| e.lanes.first()).map(|l| l.id.as_str());
            let light = lane.and_then(|lane| net.signal_on_way(lane, &pair[1]));
            let kind = light
                .and_then(|(tl, _)| net.signals.get(tl))
                .map(|p| p.kind.as_str())
                .filter(|kind| *kind != "static");
            if let Some(kind) = kind {
                self.bad(
                    "observation.features",
                    format!(
                        "signal and signal_distance come from the network's fixed-time \
                         programmes, but light {:?} on the ego's way is {kind:?}; leave them out",
                        light.map_or("", |(tl, _)| tl)
                    ),
                )?;
            }
        }
        Ok(())
    }
}

/// Every vType (and vTypeDistribution) defined in `files`, by id, with its attributes.
fn vtypes<'a>(
    files: impl Iterator<Item = &'a PathBuf>,
) -> Result<BTreeMap<String, BTreeMap<String, String>>, xml::XmlError> {
    let mut types = BTreeMap::new();
    for file in files {
        xml::read_elements(file, |el| {
            if (el.name == "vType" || el.name == "vTypeDistribution")
                && let Some(id) = el.attr("id")
            {
                types.insert(id.to_owned(), el.attrs.clone().into_iter().collect());
            }
        })?;
    }
    Ok(types)
}
