//! Decisions on a backend, timed alone: the ego's speed command, an advance of 1 s with the
//! step's events and the ego's surroundings, after the environment's own episode start
//! ([`crate::env::start_episode`]: warm-up, the ego inserted, departed and under control).

use std::time::{Duration, Instant};

use super::{DECISIONS_PER_EPISODE, SPEEDS};
use crate::backend::vector::VecBackend;
use crate::backend::{Backend, BackendError, Control};
use crate::env::action::EGO;
use crate::scenario::LoadedScenario;

/// The scenario of the decision figures: its own, without the challenger (the Python reference
/// loop, `scripts/reference/traci_decision_loop.py`, starts episodes as the environment does
/// but inserts no challenger).
pub(super) fn decision_scenario(scenario: &LoadedScenario) -> LoadedScenario {
    let mut plain = scenario.clone();
    plain.scenario.traffic.challenger = false;
    plain
}

/// The untimed start of an episode, as the environment makes it; the simulated time after it.
fn start(backend: &mut dyn Backend, scenario: &LoadedScenario, seed: u64) -> anyhow::Result<f64> {
    Ok(crate::env::start_episode(backend, scenario, false, seed)?.report.time)
}

/// Time spent in decisions: in all, and (where it can be read) by the SUMO process itself,
/// so that what a client adds is the difference.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Timing {
    pub(super) wall: Duration,
    pub(super) sumo_cpu: Option<Duration>,
}

impl Timing {
    /// Microseconds per decision: in all, and of the client alone (in all less SUMO's CPU).
    pub(super) fn per_decision_us(self, n: u64) -> (f64, Option<f64>) {
        let us = |d: Duration| d.as_secs_f64() * 1e6 / n as f64;
        (us(self.wall), self.sumo_cpu.map(|cpu| us(self.wall.saturating_sub(cpu))))
    }
}

/// `n` decisions on one backend (episode starts are not timed); `sumo_cpu` reads the CPU
/// time of the backend's SUMO process, where it has one.
pub(super) fn backend_decisions<B: Backend>(
    backend: &mut B,
    scenario: &LoadedScenario,
    n: u64,
    sumo_cpu: impl Fn(&mut B) -> Option<Duration>,
) -> anyhow::Result<Timing> {
    let (mut timing, mut done, mut seed) = (Timing::default(), 0, 1);
    while done < n {
        let mut now = start(backend, scenario, seed)?;
        seed += 1;
        for k in 0..DECISIONS_PER_EPISODE.min(n - done) {
            let cpu_before = sumo_cpu(backend);
            let started = Instant::now();
            backend
                .apply(&[Control::SetSpeed { id: EGO.into(), speed: SPEEDS[k as usize % 3] }])?;
            now += 1.0;
            let report = backend.step(now)?;
            timing.wall += started.elapsed();
            timing.sumo_cpu =
                match (timing.sumo_cpu.or(Some(Duration::ZERO)), cpu_before, sumo_cpu(backend)) {
                    (Some(total), Some(before), Some(after)) => {
                        Some(total + after.saturating_sub(before))
                    }
                    _ => None,
                };
            done += 1;
            if report.watched.is_empty() {
                break;
            }
        }
    }
    Ok(timing)
}

/// Seconds for `rounds` decisions of every member of `vec` at once.
pub(super) fn vector_decisions(
    vec: &mut VecBackend,
    scenario: &LoadedScenario,
    rounds: u64,
) -> anyhow::Result<Duration> {
    let n = vec.len();
    let (mut timed, mut done, mut seed) = (Duration::ZERO, 0, 1);
    while done < rounds {
        let first = seed;
        seed += n as u64;
        let scenario_of = scenario.clone();
        let starts = vec.each(move |i, backend| {
            start(backend, &scenario_of, first + i as u64)
                .map_err(|e| BackendError::Refused(e.to_string()))
        });
        // Each member's ego departs when its start is free: their clocks may differ a little.
        let mut now = starts.into_iter().collect::<Result<Vec<f64>, _>>()?;
        for k in 0..DECISIONS_PER_EPISODE.min(rounds - done) {
            let controls =
                vec![Control::SetSpeed { id: EGO.into(), speed: SPEEDS[k as usize % 3] }];
            now.iter_mut().for_each(|t| *t += 1.0);
            let steps = now.iter().map(|&t| (controls.clone(), t)).collect();
            let started = Instant::now();
            let reports = vec.step_all(steps);
            timed += started.elapsed();
            done += 1;
            if reports.iter().any(|r| r.as_ref().map_or(true, |r| r.watched.is_empty())) {
                break;
            }
        }
    }
    Ok(timed)
}
