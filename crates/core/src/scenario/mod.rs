//! A scenario: the SUMO network and demand, the ego's route, start and goal, the episode's
//! horizon, the action set, the reward terms and the observation. Read from
//! `scenarios/*.toml` (every number is in the file; paths are relative to it) and validated
//! against the network before anything runs.

pub mod discover;
pub mod generate;
mod sumo_args;
mod validate;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::config::{self, ConfigError, Loaded, Override};
use crate::sumo::net::{Net, RoutePath};

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name, used in tables and run ids (`intersection`, `roundabout`).
    pub name: String,
    pub sumo: SumoFiles,
    pub traffic: Traffic,
    pub ego: Ego,
    pub episode: Episode,
    pub actions: Actions,
    pub reward: Reward,
    pub observation: ObservationSpec,
    #[serde(default)]
    pub safety: Safety,
}

/// A TTC below which many studies call an encounter a serious conflict, seconds.
pub const SERIOUS_TTC_S: f64 = 1.5;
/// SUMO SSM's default TTC threshold of a conflict, seconds.
pub const CONFLICT_TTC_S: f64 = 3.0;
/// A deceleration from which a braking is hard, m/s² (a common comfort limit).
pub const HARD_BRAKING_MPS2: f64 = 4.0;

/// The safety measures beyond SUMO's SSM extremes (docs/commands.md, "Safety scorecard").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Safety {
    /// Follow every SUMO step of a decision for the time exposed to a low TTC (TET, TIT),
    /// the conflicts and the ego's jerk and braking; off, those columns stay empty. It costs
    /// a decision several advances (docs/performance.md).
    pub per_step: bool,
    /// The TTC threshold of TET, TIT and conflicts, seconds: SUMO SSM's default.
    pub conflict_ttc_s: f64,
    /// The TTC threshold of the serious TET and TIT, seconds.
    pub serious_ttc_s: f64,
    /// A braking this hard or harder counts as hard, m/s².
    pub hard_braking_mps2: f64,
}

impl Default for Safety {
    fn default() -> Self {
        Safety {
            per_step: false,
            conflict_ttc_s: CONFLICT_TTC_S,
            serious_ttc_s: SERIOUS_TTC_S,
            hard_braking_mps2: HARD_BRAKING_MPS2,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SumoFiles {
    /// The network (`.net.xml`).
    pub net: PathBuf,
    /// The junction's centre in the network's frame, metres: the ego's start distance and the
    /// observation's absolute positions are measured from it. The shipped networks have it at
    /// the origin; imported ones sit far from theirs.
    #[serde(default)]
    pub junction_centre_m: [f64; 2],
    /// Demand files (`.rou.xml`).
    pub routes: Vec<PathBuf>,
    /// Additional files: vehicle types (the `traffic` distribution and the ego's type).
    pub additional: Vec<PathBuf>,
    /// SUMO's `--step-length`, seconds.
    pub step_length_s: f64,
    /// Further SUMO options, appended as they are.
    #[serde(default)]
    pub extra_args: Vec<String>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Traffic {
    /// Demand multiplier, SUMO's `--scale` (1 = the route files as written).
    pub density: f64,
    /// Share of drivers drawn as the `anomalous` type (ignores right of way), 0 to 1.
    pub anomalous_share: f64,
    /// Simulated seconds of traffic before the ego is inserted.
    pub warmup_s: f64,
    /// Each episode's warm-up is longer by a draw from [0, this) seconds (whole SUMO steps,
    /// from the episode's seed), so that fixed-time lights meet the ego in every phase.
    #[serde(default)]
    pub warmup_jitter_s: f64,
    /// A challenger inserted as the ego starts (the study's "anomalous vehicle"): on another
    /// edge entering the ego's first junction (another arm; on a roundabout, the ring coming
    /// towards the ego's entry), going straight on, placed so that at `challenger_speed_mps`
    /// it reaches the junction when the ego does at its start speed.
    #[serde(default = "yes")]
    pub challenger: bool,
    /// The share of episodes that have it (drawn from each episode's seed). The study's
    /// intersection drew its arm from all four, the ego's own included (where the start
    /// clearance removed it), and dropped it within 15 m of another vehicle: it existed in
    /// about half of the episodes; its roundabout's always did.
    #[serde(default = "always")]
    pub challenger_probability: f64,
    #[serde(default = "challenger_speed")]
    pub challenger_speed_mps: f64,
    /// Its vType (an ordinary driver by default).
    #[serde(default = "challenger_vtype")]
    pub challenger_vtype: String,
    /// How an episode's traffic starts.
    #[serde(default)]
    pub start: TrafficStart,
    /// States in the scenario's pool (`start = "pool"`): half for training seeds, half for
    /// test seeds.
    #[serde(default = "pool_size")]
    pub pool_size: u32,
    /// The seed the pool's states are drawn with.
    #[serde(default)]
    pub pool_seed: u64,
}

/// How an episode's traffic starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrafficStart {
    /// The simulation loaded with the episode's seed and run for `warmup_s` (cosim's starts
    /// before pools, and the figures measured then).
    Warmup,
    /// A saved state of the scenario's pool (each one a warm-up's traffic, saved once, the
    /// first time an episode needs it), loaded with the episode's seed: the same traffic as
    /// warm-up starts, at the cost of a state load (the env's pool module).
    #[default]
    Pool,
}

/// The study's test protocol (100 trials of 100 episodes a model) starts each test episode
/// from a state of its own, and training reuses a state, with another seed, after 10 000
/// episodes. States are built only as episodes first need them.
fn pool_size() -> u32 {
    20_000
}

fn always() -> f64 {
    1.0
}

fn challenger_speed() -> f64 {
    8.0
}

fn challenger_vtype() -> String {
    "car".into()
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ego {
    /// The ego's vType id (defined in one of the additional or route files).
    pub vtype: String,
    /// The ego's route, as edge ids of the net.
    pub route: Vec<String>,
    /// Start: straight-line distance of the ego's front bumper from the junction centre
    /// (`sumo.junction_centre_m`), on the first lane of its route.
    pub start_distance_m: f64,
    pub start_speed_mps: f64,
    /// Success: the ego is at least `goal_distance_m` along `goal_edge`.
    pub goal_edge: String,
    pub goal_distance_m: f64,
    /// Whether the ego stops at red and yellow lights (SUMO brakes it for them; right of way
    /// is still the policy's to keep). Only signalised junctions have lights.
    #[serde(default = "yes")]
    pub obey_signals: bool,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Episode {
    /// Simulated seconds from the ego's departure after which the episode is truncated.
    pub time_limit_s: f64,
    /// Seconds between decisions; a whole number of SUMO steps. The action is held between.
    pub decision_period_s: f64,
    /// Whether reaching the goal ends the episode (the study's intersection). When false (the
    /// study's roundabout) the episode runs to the time limit, each decision on the goal pays
    /// the arrival reward, and success is judged at the final decision: a collision after
    /// arrival is a collision.
    #[serde(default = "yes")]
    pub end_on_success: bool,
    /// Where the ego counts as arrived (for the reward and for success).
    #[serde(default)]
    pub goal: Goal,
}

/// highway-env's roundabout exit: a 17 m curve (a sine lane of 0.2 × 85 m) before the
/// straight exit road.
pub const STUDY_EXIT_CURVE_M: f64 = 17.0;

/// Where the ego counts as arrived.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Goal {
    /// At least `ego.goal_distance_m` along `ego.goal_edge`.
    #[default]
    Reached,
    /// As the study's roundabout judged it (highway-env's `has_arrived`): on an exit lane and at
    /// least `goal_distance_m` along *that* lane, the exit being a [`STUDY_EXIT_CURVE_M`] curve
    /// then a straight road; so an ego between 17 and 17 + `goal_distance_m` metres along the
    /// goal edge is not arrived (the study's hole: such an ego is neither paid nor a success).
    StudyExitLanes,
}

impl Goal {
    /// Whether an ego `position_m` along the goal edge has arrived, the goal `distance_m` along.
    pub fn arrived(self, position_m: f64, distance_m: f64) -> bool {
        match self {
            Goal::Reached => position_m >= distance_m,
            Goal::StudyExitLanes => {
                (distance_m..STUDY_EXIT_CURVE_M).contains(&position_m)
                    || position_m >= STUDY_EXIT_CURVE_M + distance_m
            }
        }
    }
}

fn yes() -> bool {
    true
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum Action {
    LaneLeft,
    Idle,
    LaneRight,
    Faster,
    Slower,
}

impl Action {
    /// Its name in scenario files (and highway-env's `ACTIONS_ALL`).
    pub fn name(self) -> &'static str {
        match self {
            Action::LaneLeft => "LANE_LEFT",
            Action::Idle => "IDLE",
            Action::LaneRight => "LANE_RIGHT",
            Action::Faster => "FASTER",
            Action::Slower => "SLOWER",
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Actions {
    /// The discrete actions, in the order of the agent's action indices.
    pub set: Vec<Action>,
    /// FASTER and SLOWER move the target-speed index over these speeds, ascending.
    pub target_speeds_mps: Vec<f64>,
}

/// How the high-speed reward term measures speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedMeasure {
    /// The ego's speed mapped linearly from `high_speed_range_mps` to [0, 1], clipped.
    Speed,
    /// The target-speed index divided by the highest index.
    TargetIndex,
    /// 1 when the target-speed index is the highest one, else 0 (the study's intersection).
    TopTarget,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reward {
    /// Reward of the decision in which the ego collides.
    pub collision: f64,
    /// Weight of the high-speed term, measured as `high_speed_by` says.
    pub high_speed: f64,
    pub high_speed_by: SpeedMeasure,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub high_speed_range_mps: Option<[f64; 2]>,
    /// Reward of each decision whose action is LANE_LEFT or LANE_RIGHT, whether or not a lane
    /// was there to change to (as the study paid it).
    pub lane_change: f64,
    /// Reward of the decision in which the ego reaches its goal.
    pub arrived: f64,
    /// When set, each decision's reward is mapped linearly from this range to [0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normalize_from: Option<[f64; 2]>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Feature {
    Presence,
    X,
    Y,
    Vx,
    Vy,
    CosH,
    SinH,
    /// The ego's row only: 1 when the light at the end of its edge, on its way, shows red or
    /// yellow (anything but green), else 0 (other rows 0).
    Signal,
    /// The ego's row only: the distance to that light's stop line over `position_range_m`,
    /// clipped to 1; 1 without a light ahead (other rows 0).
    SignalDistance,
    /// The ego's row only: the share of the episode's time limit still to run, 1 at the ego's
    /// departure and 0 at the limit (other rows 0). Not the study's: its observation had no
    /// clock. A learner that cannot see the time limit it is stopped by takes one more
    /// decision of waiting to be worth more than going now (docs/experiments.md).
    TimeLeft,
}

impl Feature {
    pub fn is_signal(self) -> bool {
        matches!(self, Feature::Signal | Feature::SignalDistance)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceFrame {
    /// Positions from the junction centre (`sumo.junction_centre_m`), in the net's axes.
    Absolute,
    /// Other vehicles' positions and velocities relative to the ego.
    Relative,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Order {
    /// Other vehicles nearest first (by [`Nearness`]).
    Sorted,
    /// The rows after the ego's (the empty ones with them) in a random order each decision, as
    /// highway-env shuffles them.
    Shuffled,
}

/// What "nearest" means for the order of the rows and for which vehicles are kept when more
/// are in range than there are rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Nearness {
    /// |longitudinal distance along the ego's lane| (highway-env's `lane_distance_to`, which
    /// the study's code sorted and cut by), the lane's ends extended; vehicles behind are
    /// told by it too.
    #[default]
    Lane,
    /// Straight-line distance between centres; behind, along the ego's heading.
    Euclidean,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObservationSpec {
    /// Rows V: the ego first, then up to V − 1 other vehicles.
    pub vehicles: usize,
    /// Columns F, in this order.
    pub features: Vec<Feature>,
    /// Other vehicles farther than this from the ego are not observed, metres.
    pub perception_radius_m: f64,
    /// x and y are divided by this (metres) ...
    pub position_range_m: f64,
    /// ... and vx, vy by this (m/s) ...
    pub velocity_range_mps: f64,
    /// ... then clipped to [−1, 1] when `clip` is set.
    pub clip: bool,
    pub frame: ReferenceFrame,
    pub order: Order,
    /// How nearness is measured for the order and the cut.
    #[serde(default)]
    pub nearest: Nearness,
    /// Whether vehicles more than [`BEHIND_CUT_M`] behind the ego along its heading are
    /// observed (highway-env's `see_behind`; the study ran with false).
    #[serde(default)]
    pub see_behind: bool,
}

/// Without `see_behind`, vehicles farther than this behind the ego (centre to centre, along
/// its heading) are left out: highway-env's two vehicle lengths.
pub const BEHIND_CUT_M: f64 = 10.0;

/// A scenario read from its file, validated, with every path resolved.
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    pub scenario: Scenario,
    /// The file it came from.
    pub path: PathBuf,
    pub net: Net,
    /// The ego's lane position (metres) on the first lane of its route at the start.
    pub start_lane_pos_m: f64,
    /// The ego's path from its start to its goal.
    pub ego_path: RoutePath,
    /// The ego vType's acceleration and deceleration (SUMO's defaults where it sets none), m/s².
    pub ego_accel_mps2: f64,
    pub ego_decel_mps2: f64,
    /// The additional files SUMO is given: the scenario's, with the vType file replaced by a
    /// copy carrying `traffic.anomalous_share` where that is not 0 (made once, at load).
    pub sumo_additional: Vec<PathBuf>,
}

impl LoadedScenario {
    /// One line on what the scenario asks: its route, start, actions and observation.
    pub fn describe(&self) -> String {
        let s = &self.scenario;
        format!(
            "{}: ego {} from lane position {:.1} m, {} actions, {}×{} observation",
            s.name,
            s.ego.route.join(" → "),
            self.start_lane_pos_m,
            s.actions.set.len(),
            s.observation.vehicles,
            s.observation.features.len(),
        )
    }

    /// The ego's task in figures: its path from start to goal, the way to its first junction,
    /// and the free-road time to the goal at each target speed.
    pub fn describe_ego_path(&self) -> String {
        let times: Vec<String> = (self.scenario.actions.target_speeds_mps.iter())
            .map(|&v| match self.free_road_time_s(v) {
                Some(t) => format!("{v} m/s {t:.1} s"),
                None => format!("{v} m/s never"),
            })
            .collect();
        format!(
            "{}: {:.1} m from start to goal, {:.1} m to the first junction; free-road time to \
             the goal (limit {} s): {}",
            self.scenario.name,
            self.ego_path.length_m,
            self.ego_path.approach_m,
            self.scenario.episode.time_limit_s,
            times.join(", ")
        )
    }

    /// Seconds from the start to the goal on a free road holding target speed `target_mps`
    /// from the first decision on: from the start speed to the target within the ego's
    /// acceleration limits, then at the target. `None` for a target of 0 (never there).
    pub fn free_road_time_s(&self, target_mps: f64) -> Option<f64> {
        let (v0, length) = (self.scenario.ego.start_speed_mps, self.ego_path.length_m);
        if target_mps <= 0.0 {
            return None;
        }
        let rate = if target_mps >= v0 { self.ego_accel_mps2 } else { self.ego_decel_mps2 };
        let ramp_s = (target_mps - v0).abs() / rate;
        let ramp_m = (v0 + target_mps) / 2.0 * ramp_s;
        if ramp_m >= length {
            // There before the target is reached: solve length = v0·t ± rate·t²/2.
            let a = if target_mps >= v0 { rate } else { -rate };
            return Some((-v0 + (v0 * v0 + 2.0 * a * length).sqrt()) / a);
        }
        Some(ramp_s + (length - ramp_m) / target_mps)
    }
}

impl Scenario {
    /// Reads, overrides and validates a scenario file.
    pub fn load(path: &Path, overrides: &[Override]) -> Result<LoadedScenario, ConfigError> {
        let mut loaded: Loaded<Scenario> = config::load(path, overrides)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let files = &mut loaded.value.sumo;
        files.net = dir.join(&files.net);
        for f in files.routes.iter_mut().chain(files.additional.iter_mut()) {
            *f = dir.join(&*f);
        }
        validate::validate(&loaded)
    }

    /// Seconds of the decision period as a whole number of SUMO steps.
    pub fn steps_per_decision(&self) -> usize {
        (self.episode.decision_period_s / self.sumo.step_length_s).round() as usize
    }
}
