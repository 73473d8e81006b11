//! [`JunctionEnv`]: one ego vehicle at a junction full of SUMO traffic, in the gymnasium
//! shape — `reset(seed) -> (obs, info)`, `step(action) -> Step { obs, reward, terminated,
//! truncated, info }` — on either backend, for any scenario file.
//!
//! An episode: load the simulation with the episode's SUMO seed, let the traffic run for the
//! warm-up (or, with `traffic.start = "pool"`, load a saved warm-up's state from the
//! scenario's [`pool`] instead), insert the ego at its start (its own vType, an SSM device),
//! wait until it has really departed, then one decision per decision period until collision,
//! success or the time limit (counted from the ego's departure).

pub mod action;
mod advance;
pub mod cause;
pub mod observation;
pub mod outcome;
pub mod pool;
mod prefetch;
pub mod reward;
pub mod safety;
pub mod seeds;
pub mod trace;
pub mod vector;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::backend::{Backend, BackendError, BackendKind, Control, StepReport, VehicleState};
use crate::scenario::{Action, LoadedScenario, TrafficStart};
use crate::sumo::SumoArgs;
use action::{Driver, EGO, edge_of};
use cause::{Blockage, CollisionCause, ego_collision};
use observation::{Observation, observe};
use outcome::Outcome;
use prefetch::Standby;
use reward::{Decision, RewardTerms, reward};

/// The ego's speed mode: acceleration and deceleration limits kept, safe speed and right of
/// way dropped (bits 1, 2 and 5): nothing in SUMO stops it from driving into a conflict.
pub const EGO_SPEED_MODE: i32 = 0b10_0110;
/// The same, braking for red and yellow lights (bit 4; `ego.obey_signals`).
pub const EGO_SPEED_MODE_OBEYING_SIGNALS: i32 = EGO_SPEED_MODE | 0b1_0000;
/// The ego's lane-change mode: strategic changes to follow its route unless they conflict
/// with a commanded change; commanded changes executed without regard to others.
pub const EGO_LANE_CHANGE_MODE: i32 = 0b01;
/// How long the ego may wait for its start to be free before reset gives up, seconds.
pub const MAX_INSERTION_WAIT_S: f64 = 60.0;
/// Vehicles on the ego's first edge within this distance (lane positions) of its start are
/// removed as it is inserted, as highway-env clears 20 m around its ego.
pub const START_CLEARANCE_M: f64 = 20.0;

#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    #[error(transparent)]
    Backend(#[from] BackendError),
    #[error("action {index} is out of range: this scenario has {count} actions ({names})")]
    BadAction { index: usize, count: usize, names: String },
    #[error("step() before reset(), or after the episode ended: call reset()")]
    NotRunning,
    #[error("the episode has not ended: it has no outcome yet")]
    NotEnded,
    #[error(
        "the ego could not be inserted at {pos:.1} m on {edge:?} within {MAX_INSERTION_WAIT_S} s of \
         simulated time (its start stayed occupied after the vehicles near it were removed)"
    )]
    EgoNotInserted { edge: String, pos: f64 },
    /// The player could not choose an action (a policy file that failed to run).
    #[error("the policy could not choose an action: {0}")]
    Player(String),
    #[error(transparent)]
    Pool(#[from] pool::PoolError),
}

impl EnvError {
    /// Whether a reset that failed so ended its episode before its first decision, as an
    /// episode of its own (no_start, or sim_error for a lost simulation) that runs record and
    /// go on from; other errors are mistakes of the caller or the set-up.
    pub fn ends_before_start(&self) -> bool {
        self.unstarted_outcome().is_some()
    }

    fn unstarted_outcome(&self) -> Option<Outcome> {
        match self {
            EnvError::EgoNotInserted { .. } => Some(Outcome::NoStart),
            // A simulation lost while it loaded the traffic, or built the pool state to load.
            EnvError::Backend(e) | EnvError::Pool(pool::PoolError::Backend(e)) if e.is_lost() => {
                Some(Outcome::SimError)
            }
            _ => None,
        }
    }
}

/// Whatever plays whole episodes ([`JunctionEnv::play`]): a fixed policy, or a learner.
pub trait Player {
    /// Starts an episode of `seed` (players that draw random numbers seed them from it).
    fn begin(&mut self, _seed: u64) {}
    /// The action for this observation.
    fn choose(&mut self, obs: &Observation) -> Result<usize, EnvError>;
    /// Sees each decision's outcome (learners learn here).
    fn learn(&mut self, _obs: &Observation, _action: usize, _step: &Step) {}
}

/// A whole episode played: its SUMO seed and its summary (with its outcome).
#[derive(Debug, Clone, PartialEq)]
pub struct Played {
    pub sumo_seed: u64,
    pub summary: EpisodeSummary,
}

/// What `reset` reports beside the first observation.
#[derive(Debug, Clone, PartialEq)]
pub struct ResetInfo {
    pub seed: u64,
    pub sumo_seed: u64,
    /// Simulated time of the ego's departure.
    pub departure_s: f64,
}

/// What one decision reports beside the observation.
#[derive(Debug, Clone, PartialEq)]
pub struct StepInfo {
    pub action: Action,
    pub terms: RewardTerms,
    pub time_s: f64,
    /// Set in the last step of an episode.
    pub outcome: Option<Outcome>,
    /// The ego's collision partner, and how it happened where SUMO recorded it.
    pub collision: Option<(String, Option<CollisionCause>)>,
    pub ego_speed_mps: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    pub obs: Observation,
    pub reward: f64,
    /// A collision, or a success that ends the episode: it ended by itself (no bootstrap).
    pub terminated: bool,
    /// The time limit (or a lost simulation) cut the episode short, whatever outcome it
    /// settled (bootstrap only with `agent.bootstrap_time_limit`).
    pub truncated: bool,
    pub info: StepInfo,
}

/// Per-episode figures, for the episodes table.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EpisodeSummary {
    pub steps: u32,
    pub sim_time_s: f64,
    pub reward: f64,
    pub outcome: Option<Outcome>,
    pub collision_with: Option<String>,
    pub mean_speed_mps: f64,
    pub distance_m: f64,
    /// The extremes of SUMO's SSM device on the ego over the episode.
    pub ssm: safety::SsmExtremes,
    /// Exposure and comfort from every simulation step, with `safety.per_step`.
    pub exposure: Option<safety::Exposure>,
    /// Vehicles other than the ego and its collision partner that were in a collision during
    /// the episode: collisions among the other traffic (0 where none crashed).
    pub other_collisions: u32,
    /// How the ego's collision happened, where SUMO recorded it.
    pub cause: Option<CollisionCause>,
    /// The first wreck of other vehicles that blocked the ego's way, whatever the outcome.
    pub blockage: Option<Blockage>,
}

impl Episode {
    /// Counts the vehicles of the advance's collisions other than the ego and its partner.
    fn count_others(&mut self, report: &StepReport, partner: Option<&str>) {
        let others =
            report.colliding.iter().filter(|id| *id != EGO && Some(id.as_str()) != partner);
        self.others_collided.extend(others.cloned());
        self.summary.other_collisions = self.others_collided.len() as u32;
    }

    /// Adds a decision of `reward`, `elapsed` seconds after the ego's departure, to the
    /// summary.
    fn count_step(&mut self, reward: f64, elapsed: f64) {
        let sum = &mut self.summary;
        sum.steps += 1;
        sum.reward += reward;
        self.speed_sum += self.ego.speed;
        sum.mean_speed_mps = self.speed_sum / sum.steps as f64;
        sum.distance_m = self.ego.distance;
        sum.sim_time_s = elapsed;
    }
}

struct Episode {
    driver: Driver,
    departure_s: f64,
    now_s: f64,
    ego: VehicleState,
    obs: Observation,
    seed: u64,
    /// Every decision's controls and the times its advance went from and to, for a replay
    /// ([`advance`]).
    decisions: Vec<advance::Decision>,
    summary: EpisodeSummary,
    speed_sum: f64,
    /// The per-step measures, with `safety.per_step`.
    meter: Option<safety::ExposureMeter>,
    /// The vehicles counted in `summary.other_collisions`.
    others_collided: std::collections::BTreeSet<String>,
}

pub struct JunctionEnv {
    scenario: LoadedScenario,
    backend: Box<dyn Backend>,
    rng: ChaCha8Rng,
    episode: Option<Episode>,
    /// SUMO's own driver model drives the ego; actions are ignored.
    sumo_drives: bool,
    /// A second simulation where the next episode's start is prepared meanwhile.
    standby: Option<Standby>,
    /// The summary of an episode whose reset failed before its first decision.
    unstarted: Option<EpisodeSummary>,
}

/// The SUMO seed of an episode, from the run's seed: portable (ChaCha8), so the same seed
/// gives the same traffic on every machine and backend.
pub fn sumo_seed(seed: u64) -> u64 {
    use rand::RngExt;
    ChaCha8Rng::seed_from_u64(seed).random_range(0..i32::MAX as u64)
}

impl JunctionEnv {
    pub fn new(scenario: LoadedScenario, backend: Box<dyn Backend>) -> JunctionEnv {
        JunctionEnv {
            scenario,
            backend,
            rng: ChaCha8Rng::seed_from_u64(0),
            episode: None,
            sumo_drives: false,
            standby: None,
            unstarted: None,
        }
    }

    /// An environment on a backend of `kind` that prefetches where the machine has two CPUs or
    /// more: its simulation on this thread's CPU, the standby's on another. With libsumo and
    /// native the standby runs in a worker process started from `program` (the cosim binary),
    /// as they hold one simulation per process; so does the active one of a second such
    /// environment in one process.
    pub fn prefetching(
        scenario: LoadedScenario,
        kind: BackendKind,
        program: &std::path::Path,
    ) -> Result<JunctionEnv, BackendError> {
        let active = prefetch::open_here_or_apart(kind, program)?;
        let Some(cpus) = crate::exec::cpu::prefetch_pair() else {
            return Ok(JunctionEnv::new(scenario, active));
        };
        let standby = kind.open_apart(program)?;
        Ok(JunctionEnv::new(scenario, active).with_standby(standby, cpus))
    }

    /// An environment on a backend of `kind` without a standby: in this process where it holds
    /// no simulation of an in-process kind yet, else in a worker started from `program`.
    pub fn alone(
        scenario: LoadedScenario,
        kind: BackendKind,
        program: &std::path::Path,
    ) -> Result<JunctionEnv, BackendError> {
        Ok(JunctionEnv::new(scenario, prefetch::open_here_or_apart(kind, program)?))
    }

    /// Adds a standby simulation: [`JunctionEnv::prefetch`] then prepares the next episode's
    /// start (load, warm-up, the ego's insertion) there, on a thread of its own, while the
    /// current episode runs; `reset` takes it over when it is that episode's. `cpus` are the
    /// CPUs the current backend's and the standby's simulations run on (the thread driving a
    /// simulation is pinned to its CPU). Episodes are the same with or without.
    pub fn with_standby(
        mut self,
        standby: Box<dyn Backend>,
        cpus: [Option<usize>; 2],
    ) -> JunctionEnv {
        self.standby = Some(Standby::new(self.scenario.clone(), standby, cpus));
        self
    }

    /// Starts preparing the episode of `seed` on the standby simulation, if there is one and
    /// it is free; the next `reset(seed)` then only takes it over.
    pub fn prefetch(&mut self, seed: u64) {
        if let Some(standby) = self.standby.as_mut() {
            standby.prepare(seed, self.sumo_drives);
        }
    }

    /// Blocks until the standby has prepared the episode [`JunctionEnv::prefetch`] asked for
    /// (at once without a standby or a request): for measurements and tests that need the
    /// standby idle.
    pub fn wait_for_prefetch(&mut self) {
        if let Some(standby) = self.standby.as_mut() {
            standby.wait();
        }
    }

    /// Lets SUMO's own driver model drive the ego (with its safety checks and right of way):
    /// the safe reference. Actions are then ignored.
    pub fn with_sumo_driver(mut self) -> JunctionEnv {
        self.sumo_drives = true;
        self
    }

    pub fn scenario(&self) -> &LoadedScenario {
        &self.scenario
    }

    /// The SUMO command line of an episode: the scenario's, with an SSM device on the ego and
    /// SUMO's warnings off.
    pub fn sumo_args(&self, sumo_seed: u64) -> SumoArgs {
        episode_args(&self.scenario, sumo_seed)
    }

    /// Starts an episode: the traffic of `seed`, the ego at its start, the first observation.
    /// With a standby simulation, the start prepared there is taken when it is this seed's.
    /// A reset that fails so that the episode ends before it starts
    /// ([`EnvError::ends_before_start`]) leaves that episode's summary in [`Self::summary`].
    pub fn reset(&mut self, seed: u64) -> Result<(Observation, ResetInfo), EnvError> {
        let reset = self.start(seed);
        if let Err(e) = &reset {
            self.unstarted = e.unstarted_outcome().map(|outcome| EpisodeSummary {
                outcome: Some(outcome),
                ..EpisodeSummary::default()
            });
        }
        reset
    }

    fn start(&mut self, seed: u64) -> Result<(Observation, ResetInfo), EnvError> {
        self.episode = None;
        self.unstarted = None;
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        let sumo_seed = sumo_seed(seed);
        let prepared = match self.standby.as_mut() {
            Some(standby) => standby.take(seed, &mut self.backend),
            None => None,
        };
        let Start { departure_s, report } = match prepared {
            Some(start) => start?,
            None => start_episode(self.backend.as_mut(), &self.scenario, self.sumo_drives, seed)?,
        };
        let s = &self.scenario.scenario;
        let driver = Driver::new(&s.actions, s.ego.start_speed_mps);
        let ego = report.watched.first().filter(|v| v.id == EGO).cloned().ok_or_else(|| {
            EnvError::Backend(BackendError::Lost(
                "the ego vanished right after its departure".into(),
            ))
        })?;
        let obs = observe(
            &s.observation,
            s.sumo.junction_centre_m,
            ego_only(&self.scenario, &ego, report.time, departure_s),
            self.scenario.net.lane(&ego.lane),
            &ego,
            &report.watched,
            &mut self.rng,
        );
        self.episode = Some(Episode {
            driver,
            departure_s,
            now_s: report.time,
            seed,
            decisions: Vec::new(),
            ego,
            obs: obs.clone(),
            summary: EpisodeSummary::default(),
            meter: s.safety.per_step.then(|| {
                // From the first step the ego is watched on.
                let mut meter = safety::ExposureMeter::new(&s.safety);
                meter.add(report.time, s.sumo.step_length_s, &report.watched);
                meter
            }),
            speed_sum: 0.0,
            others_collided: Default::default(),
        });
        Ok((obs, ResetInfo { seed, sumo_seed, departure_s }))
    }

    /// One decision: the action held for the decision period, then what it led to — the
    /// reward, the outcome ([`outcome::settle`]), the collision's cause, the observation.
    pub fn step(&mut self, action_index: usize) -> Result<Step, EnvError> {
        let (action, advanced) = self.decide(action_index)?;
        let report = match advanced {
            Ok(report) => report,
            Err(e) if e.is_lost() => return Ok(self.end_lost(action, e)),
            Err(e) => return Err(e.into()),
        };
        let crashed = report.colliding.iter().any(|id| id == EGO);
        let collision = crashed.then(|| self.collision_cause(&report));
        let s = &self.scenario.scenario;
        let episode = self.episode.as_mut().expect("running: decided above");
        episode.now_s = report.time;
        let ego_now = report.watched.first().filter(|v| v.id == EGO).cloned();
        if let Some(ego) = &ego_now {
            episode.ego = ego.clone();
        }
        let ego = &episode.ego;
        let at_goal = report.arrived.iter().any(|id| id == EGO)
            || (edge_of(&ego.lane) == s.ego.goal_edge
                && s.episode.goal.arrived(ego.lane_position, s.ego.goal_distance_m));
        let elapsed = report.time - episode.departure_s;
        if episode.summary.blockage.is_none() {
            episode.summary.blockage = obstruction(&report, &episode.ego, &s.ego.route)
                .map(|by| Blockage { by, after_s: elapsed });
        }
        let terms = reward(
            &s.reward,
            &Decision {
                crashed,
                arrived: at_goal,
                // The study paid the lane-change term for the action, whether or not a lane
                // was there.
                lane_change: matches!(action, Action::LaneLeft | Action::LaneRight),
                speed_mps: episode.ego.speed,
                target_index: episode.driver.target_index(),
                top_index: episode.driver.top_index(),
            },
        );
        let (outcome, terminated) = outcome::settle(outcome::Ending {
            crashed,
            at_goal,
            out_of_time: elapsed >= s.episode.time_limit_s - 1e-6,
            ego_gone: ego_now.is_none(),
            blocked: episode.summary.blockage.is_some(),
            end_on_success: s.episode.end_on_success,
        });
        if ego_now.is_some() {
            match episode.summary.ssm.read(self.backend.as_mut(), EGO) {
                Ok(()) => {}
                Err(e) if e.is_lost() => return Ok(self.end_lost(action, e)),
                Err(e) => return Err(e.into()),
            }
        }
        let partner = collision.as_ref().map(|c| c.0.as_str());
        episode.count_others(&report, partner);
        episode.count_step(terms.total, elapsed);
        let obs = self.observe_after(&report, ego_now.as_ref());
        let ego_speed_mps = self.episode.as_ref().expect("running").ego.speed;
        let info = StepInfo {
            action,
            terms,
            time_s: report.time,
            outcome,
            collision: collision.clone(),
            ego_speed_mps,
        };
        let step = Step {
            obs,
            reward: terms.total,
            terminated,
            truncated: outcome.is_some() && !terminated,
            info,
        };
        if let Some(outcome) = outcome {
            let episode = self.episode.as_mut().expect("running");
            episode.summary.outcome = Some(outcome);
            if let Some((partner, cause)) = collision {
                episode.summary.collision_with = Some(partner);
                episode.summary.cause = cause;
            }
        }
        Ok(step)
    }

    /// The action of `action_index`, applied for one decision period (the driver's controls,
    /// or none where SUMO drives), and the simulation's report of the advance; the decision is
    /// recorded for a replay.
    fn decide(
        &mut self,
        action_index: usize,
    ) -> Result<(Action, Result<StepReport, BackendError>), EnvError> {
        let s = &self.scenario.scenario;
        let episode = self.episode.as_mut().ok_or(EnvError::NotRunning)?;
        let action = episode.driver.action(action_index).ok_or_else(|| EnvError::BadAction {
            index: action_index,
            count: s.actions.set.len(),
            names: s.actions.set.iter().map(|a| format!("{a:?}")).collect::<Vec<_>>().join(", "),
        })?;
        let period = s.episode.decision_period_s;
        let controls = if self.sumo_drives {
            Vec::new()
        } else {
            episode.driver.act(action, &episode.ego, &self.scenario.net, period)
        };
        let target = episode.now_s + period;
        let decision = advance::Decision { controls, from_s: episode.now_s, to_s: target };
        let backend = self.backend.as_mut();
        let advanced = backend.apply(&decision.controls).and_then(|()| match &mut episode.meter {
            Some(meter) => {
                let step_s = s.sumo.step_length_s;
                let mut each = |r: &StepReport| meter.add(r.time, step_s, &r.watched);
                advance::stepwise(backend, decision.from_s, target, step_s, &mut each)
            }
            None => backend.step(target),
        });
        if let Some(meter) = &episode.meter {
            episode.summary.exposure = Some(meter.exposure());
        }
        episode.decisions.push(decision);
        Ok((action, advanced))
    }

    /// The ego's collision partner and cause: SUMO's record of it, or where the advance's last
    /// step does not hold it, the one the replay of the episode finds ([`advance`]).
    fn collision_cause(&mut self, report: &StepReport) -> (String, Option<CollisionCause>) {
        let episode = self.episode.as_ref().expect("running");
        match ego_collision(report, EGO) {
            (partner, None) => advance::replayed_collision(
                self.backend.as_mut(),
                &self.scenario,
                self.sumo_drives,
                episode.seed,
                &episode.decisions,
            )
            .unwrap_or((partner, None)),
            recorded => recorded,
        }
    }

    /// The observation after an advance: of the ego where it is still in the simulation, else
    /// the last one.
    fn observe_after(&mut self, report: &StepReport, ego: Option<&VehicleState>) -> Observation {
        let s = &self.scenario.scenario;
        let episode = self.episode.as_mut().expect("running");
        if let Some(ego) = ego {
            episode.obs = observe(
                &s.observation,
                s.sumo.junction_centre_m,
                ego_only(&self.scenario, ego, report.time, episode.departure_s),
                self.scenario.net.lane(&ego.lane),
                ego,
                &report.watched,
                &mut self.rng,
            );
        }
        episode.obs.clone()
    }

    /// Plays one whole episode of `seed` with `player`. A simulation lost during the reset,
    /// or a start that stays occupied, ends the episode before any step (`sim_error`,
    /// `no_start`): it is played all the same, with that outcome.
    pub fn play(&mut self, seed: u64, player: &mut impl Player) -> Result<Played, EnvError> {
        self.play_then(seed, None, player)
    }

    /// [`JunctionEnv::play`], with the start of episode `next` prepared meanwhile on the
    /// standby simulation (if there is one).
    pub fn play_then(
        &mut self,
        seed: u64,
        next: Option<u64>,
        player: &mut impl Player,
    ) -> Result<Played, EnvError> {
        let reset = self.reset(seed);
        if let Some(next) = next {
            self.prefetch(next);
        }
        let (mut obs, info) = match reset {
            Ok(reset) => reset,
            Err(e) if e.ends_before_start() => {
                tracing::warn!("episode {seed} ended before its start: {e}");
                return Ok(Played {
                    sumo_seed: sumo_seed(seed),
                    summary: self.finished_summary()?,
                });
            }
            Err(e) => return Err(e),
        };
        loop {
            let action = player.choose(&obs)?;
            let step = self.step(action)?;
            player.learn(&obs, action, &step);
            if step.terminated || step.truncated {
                return Ok(Played { sumo_seed: info.sumo_seed, summary: self.finished_summary()? });
            }
            obs = step.obs;
        }
    }

    /// The summary of the episode that just ended (also of one that ended before it started),
    /// its outcome set; [`EnvError::NotEnded`] while it runs or before any.
    pub fn finished_summary(&self) -> Result<EpisodeSummary, EnvError> {
        self.summary().filter(|s| s.outcome.is_some()).cloned().ok_or(EnvError::NotEnded)
    }

    /// Every vehicle in the network now (for pictures).
    pub fn vehicles(&mut self) -> Result<Vec<VehicleState>, EnvError> {
        Ok(self.backend.vehicles()?)
    }

    /// The summary of the current (or just ended) episode, also of one that ended before it
    /// started.
    pub fn summary(&self) -> Option<&EpisodeSummary> {
        self.episode.as_ref().map(|e| &e.summary).or(self.unstarted.as_ref())
    }

    /// The ego's state after the last decision.
    pub fn ego(&self) -> Option<&VehicleState> {
        self.episode.as_ref().map(|e| &e.ego)
    }

    /// The current (or last) episode's simulation steps as the per-step measures saw them
    /// (`safety.per_step`; empty without).
    pub fn step_samples(&self) -> &[safety::StepSample] {
        self.episode.as_ref().and_then(|e| e.meter.as_ref()).map_or(&[], |m| m.samples())
    }

    pub fn target_speed(&self) -> Option<f64> {
        self.episode.as_ref().map(|e| e.driver.target_speed())
    }

    fn end_lost(&mut self, action: Action, e: BackendError) -> Step {
        tracing::warn!("simulation lost mid-episode: {e}");
        let episode = self.episode.as_mut().expect("running");
        episode.summary.outcome = Some(Outcome::SimError);
        Step {
            obs: episode.obs.clone(),
            reward: 0.0,
            terminated: false,
            truncated: true,
            info: StepInfo {
                action,
                terms: RewardTerms::default(),
                time_s: episode.now_s,
                outcome: Some(Outcome::SimError),
                collision: None,
                ego_speed_mps: episode.ego.speed,
            },
        }
    }

    pub fn close(&mut self) -> Result<(), EnvError> {
        self.episode = None;
        // The current simulation first: it may have been started by the standby's thread, and
        // a SUMO dies with the thread that started it.
        let closed = self.backend.close();
        if let Some(mut standby) = self.standby.take() {
            standby.close()?;
        }
        Ok(closed?)
    }
}

/// The SUMO command line of an episode: the scenario's, with an SSM device on the ego and
/// SUMO's warnings off.
pub fn episode_args(scenario: &LoadedScenario, sumo_seed: u64) -> SumoArgs {
    let args = scenario.sumo_args(sumo_seed);
    let extra_time = safety::ssm_extra_time_s(scenario.scenario.episode.decision_period_s);
    let extra_time = extra_time.to_string();
    // SUMO's warnings (every collision, every emergency brake) would drown the progress
    // output, and libsumo prints them straight to stderr: the tables record what matters.
    args.with([
        "--no-warnings",
        "true",
        "--device.ssm.explicit",
        EGO,
        "--device.ssm.measures",
        safety::SSM_MEASURES,
        "--device.ssm.extratime",
        extra_time.as_str(),
        "--device.ssm.file",
        "/dev/null",
    ])
}

/// An episode's start on a simulation: what `reset` does before the first observation.
pub struct Start {
    pub departure_s: f64,
    /// The first report with the watch on.
    pub report: StepReport,
}

/// Loads the traffic of `seed`, lets it run for the warm-up, inserts the ego at its start and
/// waits for its departure, takes over its driving (unless SUMO drives) and watches it: the
/// one way an episode starts (the environment's resets, its standby, and `cosim bench`).
pub fn start_episode(
    backend: &mut dyn Backend,
    scenario: &LoadedScenario,
    sumo_drives: bool,
    seed: u64,
) -> Result<Start, EnvError> {
    let s = &scenario.scenario;
    let step = s.sumo.step_length_s;
    let mut now = load_traffic(backend, scenario, seed)?;
    let start_edge = s.ego.route[0].as_str();
    let mut controls: Vec<Control> = backend
        .vehicles()?
        .into_iter()
        .filter(|v| {
            edge_of(&v.lane) == start_edge
                && (v.lane_position - scenario.start_lane_pos_m).abs() < START_CLEARANCE_M
        })
        .map(|v| Control::Remove { id: v.id })
        .collect();
    controls.push(Control::AddVehicle {
        id: EGO.into(),
        route: s.ego.route.clone(),
        vtype: s.ego.vtype.clone(),
        depart_lane: "first".into(),
        depart_pos: scenario.start_lane_pos_m,
        depart_speed: s.ego.start_speed_mps,
    });
    backend.apply(&controls)?;
    let deadline = now + MAX_INSERTION_WAIT_S;
    let departure_s = loop {
        let report = backend.step(now + step)?;
        now = report.time;
        if report.departed.iter().any(|id| id == EGO) {
            break now;
        }
        if now >= deadline {
            return Err(EnvError::EgoNotInserted {
                edge: s.ego.route[0].clone(),
                pos: scenario.start_lane_pos_m,
            });
        }
    };
    if challenger_present(scenario, seed) {
        backend.apply(&[challenger(scenario, seed)])?;
    }
    if !sumo_drives {
        backend.apply(&[
            Control::SetSpeedMode {
                id: EGO.into(),
                mode: if s.ego.obey_signals {
                    EGO_SPEED_MODE_OBEYING_SIGNALS
                } else {
                    EGO_SPEED_MODE
                },
            },
            Control::SetLaneChangeMode { id: EGO.into(), mode: EGO_LANE_CHANGE_MODE },
            Control::SetSpeed {
                id: EGO.into(),
                speed: Driver::new(&s.actions, s.ego.start_speed_mps).target_speed(),
            },
        ])?;
    }
    backend.watch(EGO, s.observation.perception_radius_m)?;
    // One SUMO step so that the first observation comes from the watch.
    let report = backend.step(now + step)?;
    Ok(Start { departure_s, report })
}

/// Loads episode `seed`'s traffic as the scenario starts it (`traffic.start`): a load with the
/// episode's seed and the warm-up, or the pool's state for the seed loaded with it; then the
/// episode's extra warm-up. Returns the simulated time, when the ego is inserted.
fn load_traffic(
    backend: &mut dyn Backend,
    scenario: &LoadedScenario,
    seed: u64,
) -> Result<f64, EnvError> {
    let t = &scenario.scenario.traffic;
    let args = match t.start {
        TrafficStart::Warmup => episode_args(scenario, sumo_seed(seed)),
        TrafficStart::Pool => {
            let state = pool::pool_of(scenario)?.state_of(backend, scenario, seed)?;
            pool::start_args(scenario, sumo_seed(seed), &state)
        }
    };
    backend.load(&args)?;
    let jitter = warmup_jitter_s(scenario, seed);
    if t.start == TrafficStart::Pool && jitter == 0.0 {
        // The state was saved at the end of the warm-up.
        return Ok(t.warmup_s);
    }
    Ok(backend.step(t.warmup_s + jitter)?.time)
}

/// Episode `seed`'s extra warm-up ([`crate::scenario::Traffic::warmup_jitter_s`]), whole steps.
fn warmup_jitter_s(scenario: &LoadedScenario, seed: u64) -> f64 {
    use rand::RngExt;
    let s = &scenario.scenario;
    let steps = (s.traffic.warmup_jitter_s / s.sumo.step_length_s).floor() as u64;
    if steps == 0 {
        return 0.0;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x3a7e_5100_0000_0000);
    rng.random_range(0..steps) as f64 * s.sumo.step_length_s
}

/// What the ego's row carries at `time_s` of an episode that departed at `departure_s`: the
/// light ahead (looked up only where the observation has the signal features) and the time left.
fn ego_only(
    scenario: &LoadedScenario,
    ego: &VehicleState,
    time_s: f64,
    departure_s: f64,
) -> observation::EgoOnly {
    let s = &scenario.scenario;
    let signal = if s.observation.features.iter().any(|f| f.is_signal()) {
        observation::next_signal(&scenario.net, &s.ego.route, ego, time_s, s.sumo.step_length_s)
    } else {
        None
    };
    observation::EgoOnly::at(signal, time_s - departure_s, s.episode.time_limit_s)
}

/// The id of the challenger vehicle ([`crate::scenario::Traffic::challenger`]).
pub const CHALLENGER: &str = "challenger";

/// Whether episode `seed` has a challenger: the scenario's `traffic.challenger`, drawn with
/// `traffic.challenger_probability` from the seed (a stream of its own, so that where it is 1
/// every episode's challenger is the one it always was).
pub fn challenger_present(scenario: &LoadedScenario, seed: u64) -> bool {
    use rand::RngExt;
    let t = &scenario.scenario.traffic;
    let p = t.challenger_probability;
    t.challenger
        && (p >= 1.0 || ChaCha8Rng::seed_from_u64(seed ^ 0x9e5e_9ce0_0000_0000).random::<f64>() < p)
}

/// The challenger of episode `seed`: on another edge entering the ego's first junction (drawn
/// with the episode's own random numbers), going straight on, placed so that at its speed it
/// reaches the junction when the ego does at its start speed.
fn challenger(scenario: &LoadedScenario, seed: u64) -> Control {
    use rand::seq::IndexedRandom;
    let s = &scenario.scenario;
    let net = &scenario.net;
    let entries = net.crossing_entries(&s.ego.route[0]);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xc4a1_1e9e_0000_0000);
    let (edge, next) =
        *entries.choose(&mut rng).expect("validated: another entry with a way straight on");
    let ego_speed = s.ego.start_speed_mps.max(1.0);
    let lane_length = edge.lanes.first().map_or(0.0, |l| l.length);
    let to_junction = (s.traffic.challenger_speed_mps * scenario.ego_path.approach_m / ego_speed)
        .clamp(1.0, (lane_length - 1.0).max(1.0));
    Control::AddVehicle {
        id: CHALLENGER.into(),
        route: vec![edge.id.clone(), next.to_owned()],
        vtype: s.traffic.challenger_vtype.clone(),
        depart_lane: "first".into(),
        depart_pos: (lane_length - to_junction).max(0.0),
        depart_speed: s.traffic.challenger_speed_mps,
    }
}

/// The wreck of two other vehicles that blocks the ego's way, named by its vehicles, if one
/// does: one of them is on an edge of the ego's route it has not yet left, or on a junction
/// before its last edge.
fn obstruction(report: &StepReport, ego: &VehicleState, route: &[String]) -> Option<String> {
    let mut others: Vec<&String> = report.colliding.iter().filter(|id| *id != EGO).collect();
    if others.len() < 2 {
        return None;
    }
    let here = route.iter().position(|e| e == edge_of(&ego.lane));
    let ahead: &[String] = match here {
        Some(i) => &route[i..],
        // On a junction: everything after the last edge it was on is still ahead.
        None => route,
    };
    let on_last_edge = here == Some(route.len() - 1);
    let blocks = |lane: &str| {
        let edge = edge_of(lane);
        ahead.iter().any(|e| e == edge) || (lane.starts_with(':') && !on_last_edge)
    };
    let recorded = report
        .collisions
        .iter()
        .filter(|c| c.collider != EGO && c.victim != EGO && blocks(&c.lane))
        .map(|c| {
            let mut pair = [c.collider.as_str(), c.victim.as_str()];
            pair.sort_unstable();
            pair.join(",")
        })
        .next();
    // Without SUMO's record of it: the colliding vehicles in view, where one of them is ahead.
    recorded.or_else(|| {
        let ahead_in_view =
            report.watched.iter().any(|v| others.contains(&&v.id) && blocks(&v.lane));
        others.sort_unstable();
        ahead_in_view.then(|| others.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(","))
    })
}
