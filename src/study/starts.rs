//! Whether pool starts measure what warm-up starts measure (`cosim pool check`): the scripted
//! policies' outcome rates and the vehicles in view at the ego's first decision, on the same
//! test seeds from each kind of start, with a test of each difference (two proportions, z;
//! the vehicles in view, Welch's t).

use std::path::Path;

use super::error::{Doing, StudyError};
use crate::agent::baseline::Baseline;
use crate::agent::policy::Policy;
use crate::backend::BackendKind;
use crate::env::observation::Observation;
use crate::env::outcome::Outcome;
use crate::env::seeds::test_seed;
use crate::env::{EnvError, JunctionEnv, Player};
use crate::metrics::stats;
use crate::scenario::{LoadedScenario, TrafficStart};

/// The seed of the check's test episodes.
const SEED: u64 = 1;

/// One policy's episodes from one kind of start.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sample {
    pub outcomes: Vec<Outcome>,
    /// Other vehicles in the ego's first observation, per episode.
    pub in_view: Vec<f64>,
}

impl Sample {
    /// Percent of the episodes (all of them) with an outcome `of` counts.
    pub fn pct(&self, of: Counted) -> f64 {
        100.0 * self.count(of) as f64 / self.outcomes.len().max(1) as f64
    }

    fn count(&self, of: Counted) -> usize {
        self.outcomes.iter().filter(|o| of(**o)).count()
    }
}

/// Which outcomes a rate counts.
pub type Counted = fn(Outcome) -> bool;

/// The rates compared: collision, success, freezing (frozen or blocked).
pub const MEASURES: [Counted; 3] = [
    |o| o == Outcome::Collision,
    |o| o == Outcome::Success,
    |o| matches!(o, Outcome::Frozen | Outcome::Blocked),
];

/// One policy from both kinds of start.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub policy: Baseline,
    pub warmup: Sample,
    pub pool: Sample,
}

impl Comparison {
    /// The two-sided p of each of [`MEASURES`] (two proportions, pooled z), then of the mean
    /// vehicles in view (Welch).
    pub fn p_values(&self) -> [f64; 4] {
        let [c, s, f] = MEASURES.map(|of| {
            stats::two_proportions(
                (self.warmup.count(of), self.warmup.outcomes.len()),
                (self.pool.count(of), self.pool.outcomes.len()),
            )
        });
        let view = stats::welch(&self.warmup.in_view, &self.pool.in_view).map_or(1.0, |w| w.p);
        [c, s, f, view]
    }
}

/// A policy's player that also counts the vehicles in each episode's first observation.
struct Counting<P> {
    inner: P,
    first: bool,
    in_view: Vec<f64>,
}

impl<P: Player> Player for Counting<P> {
    fn begin(&mut self, seed: u64) {
        self.first = true;
        self.inner.begin(seed);
    }

    fn choose(&mut self, obs: &Observation) -> Result<usize, EnvError> {
        if std::mem::take(&mut self.first) {
            let others = obs.ids.iter().skip(1).filter(|id| id.is_some()).count();
            self.in_view.push(others as f64);
        }
        self.inner.choose(obs)
    }
}

/// `episodes` test episodes of `policy` on `scenario` started as `start`, on `kind`.
fn sample(
    scenario: &LoadedScenario,
    start: TrafficStart,
    policy: Baseline,
    (kind, program): (BackendKind, &Path),
    episodes: u64,
) -> Result<Sample, StudyError> {
    let mut scenario = scenario.clone();
    scenario.scenario.traffic.start = start;
    let actions = scenario.scenario.actions.set.clone();
    let mut env =
        JunctionEnv::prefetching(scenario, kind, program).doing(|| "opening a backend")?;
    if policy == Baseline::Sumo {
        env = env.with_sumo_driver();
    }
    let mut scripted = Policy::Baseline(policy);
    let mut player =
        Counting { inner: scripted.playing(&actions, SEED), first: true, in_view: vec![] };
    let mut outcomes = Vec::new();
    for e in 0..episodes {
        let seed = test_seed(SEED, 0, episodes, e);
        let next = (e + 1 < episodes).then(|| test_seed(SEED, 0, episodes, e + 1));
        player.begin(seed);
        let played = env.play_then(seed, next, &mut player).doing(|| format!("episode {seed}"))?;
        outcomes.push(played.summary.outcome.unwrap_or(Outcome::Frozen));
    }
    env.close().doing(|| "closing the backend")?;
    let in_view = player.in_view;
    Ok(Sample { outcomes, in_view })
}

/// Each of `policies` on the same `episodes` test seeds from warm-up starts and pool starts.
pub fn compare_starts(
    scenario: &LoadedScenario,
    policies: &[Baseline],
    backend: (BackendKind, &Path),
    episodes: u64,
) -> Result<Vec<Comparison>, StudyError> {
    policies
        .iter()
        .map(|&policy| {
            Ok(Comparison {
                policy,
                warmup: sample(scenario, TrafficStart::Warmup, policy, backend, episodes)?,
                pool: sample(scenario, TrafficStart::Pool, policy, backend, episodes)?,
            })
        })
        .collect()
}

/// The comparison as a Markdown table: each measure from both starts, and its p.
pub fn table(comparisons: &[Comparison]) -> String {
    let mut lines = vec![
        "| policy | start | episodes | collision % | success % | freezing % | in view |".to_owned(),
        "|---|---|---:|---:|---:|---:|---:|".to_owned(),
    ];
    for c in comparisons {
        for (start, s) in [("warmup", &c.warmup), ("pool", &c.pool)] {
            let [col, suc, fr] = MEASURES.map(|of| format!("{:.1}", s.pct(of)));
            lines.push(format!(
                "| {} | {start} | {} | {col} | {suc} | {fr} | {:.2} |",
                c.policy.name(),
                s.outcomes.len(),
                stats::mean(&s.in_view)
            ));
        }
        let p = c.p_values().map(|p| format!("{p:.3}"));
        lines.push(format!(
            "| {} | p | | {} | {} | {} | {} |",
            c.policy.name(),
            p[0],
            p[1],
            p[2],
            p[3]
        ));
    }
    lines.join("\n")
}
