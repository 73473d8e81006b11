//! [`VecEnv`]: several [`JunctionEnv`]s, each on a thread of its own pinned to a CPU beside
//! its simulation ([`crate::exec::Pool`]), stepped at once (A2C and PPO, and `cosim bench`'s
//! vector figures). Where the machine has two CPUs or more, each also has a standby simulation
//! on its own CPU ([`JunctionEnv::prefetch`]): stepped in step, one member's reset would
//! otherwise hold up every other member for as long as it takes.

use std::path::Path;

use super::{EnvError, EpisodeSummary, JunctionEnv, ResetInfo, Step};
use crate::backend::{BackendError, BackendKind};
use crate::env::observation::Observation;
use crate::exec::Pool;
use crate::exec::pool::MemberGone;
use crate::scenario::LoadedScenario;

/// How a member's reset went: started, or an episode that ended before its first decision
/// (no_start, or a simulation lost while resetting), with its summary.
pub enum Reset {
    Started(Observation, ResetInfo),
    Unstarted(Box<EpisodeSummary>),
}

/// A member's step: the step, and the summary of the episode where it ended.
pub type VecStep = (Step, Option<EpisodeSummary>);

/// What one member is to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Work {
    /// Start the episode of `seed`, then prefetch the one of `next` on its standby.
    Reset { seed: u64, next: u64 },
    /// Take this action.
    Step(usize),
}

/// What one member did. A step (observation, info and the episode's summary) is larger than
/// a reset; each answer is made and taken apart once a step, so boxing would only add an
/// allocation.
#[allow(clippy::large_enum_variant)]
pub enum Done {
    Reset(Reset),
    Step(VecStep),
}

impl Done {
    fn into_reset(self) -> Reset {
        match self {
            Done::Reset(reset) => reset,
            Done::Step(_) => unreachable!("a reset's work answers with a reset"),
        }
    }

    fn into_step(self) -> VecStep {
        match self {
            Done::Step(step) => step,
            Done::Reset(_) => unreachable!("a step's work answers with a step"),
        }
    }
}

/// Starts the episode of `seed` (one that ends before its first decision is reported as
/// such), then prefetches the one of `next`.
fn reset_then_prefetch(env: &mut JunctionEnv, seed: u64, next: u64) -> Result<Reset, EnvError> {
    let reset = match env.reset(seed) {
        Ok((obs, info)) => Ok(Reset::Started(obs, info)),
        Err(e) if e.ends_before_start() => {
            tracing::warn!("the episode of seed {seed} ended before its start: {e}");
            env.finished_summary().map(|s| Reset::Unstarted(Box::new(s)))
        }
        Err(e) => Err(e),
    };
    env.prefetch(next);
    reset
}

/// Work for one member.
type Job<R> = Box<dyn FnOnce(&mut JunctionEnv) -> Result<R, EnvError> + Send>;

pub struct VecEnv {
    pool: Pool<JunctionEnv>,
}

fn gone(e: MemberGone) -> EnvError {
    EnvError::Backend(BackendError::Lost(e.to_string()))
}

impl VecEnv {
    /// `n` environments of `scenario` on threads of their own: with libsumo in worker
    /// processes (started from `program`, the cosim binary), with TraCI a SUMO process each.
    pub fn new(
        scenario: &LoadedScenario,
        kind: BackendKind,
        n: usize,
        program: &Path,
    ) -> Result<VecEnv, BackendError> {
        let (scenario, program) = (scenario.clone(), program.to_owned());
        let pool = Pool::new(n, move |i, cpu| -> Result<JunctionEnv, BackendError> {
            let env = JunctionEnv::new(scenario.clone(), kind.open_apart(&program)?);
            Ok(match crate::exec::cpu::standby_cpu(i, n, cpu) {
                Some(standby_cpu) => {
                    env.with_standby(kind.open_apart(&program)?, [cpu, standby_cpu])
                }
                None => env,
            })
        })?;
        Ok(VecEnv { pool })
    }

    pub fn len(&self) -> usize {
        self.pool.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pool.is_empty()
    }

    /// Runs `jobs[i]` on member `i` where one is given, all at once.
    fn on_each<R: Send + 'static>(
        &mut self,
        jobs: Vec<Option<Job<R>>>,
    ) -> Vec<Option<Result<R, EnvError>>> {
        let jobs = jobs
            .into_iter()
            .map(|job| {
                job.map(|job| {
                    Box::new(job) as Box<dyn FnOnce(&mut JunctionEnv) -> Result<R, EnvError> + Send>
                })
            })
            .collect();
        self.pool.call(jobs).into_iter().map(|answer| answer.map(|a| a.map_err(gone)?)).collect()
    }

    /// Starts the episode of seed `starts[i].0` in member `i` where one is given, all at once,
    /// each then prefetching the episode of seed `starts[i].1` on its standby; the other
    /// members keep their episodes.
    pub fn reset_some(
        &mut self,
        starts: &[Option<(u64, u64)>],
    ) -> Vec<Option<Result<Reset, EnvError>>> {
        let work = starts.iter().map(|s| s.map(|(seed, next)| Work::Reset { seed, next }));
        self.advance(&work.collect::<Vec<_>>())
            .into_iter()
            .map(|done| done.map(|d| d.map(Done::into_reset)))
            .collect()
    }

    /// Member `i` takes action `actions[i]`, all at once.
    pub fn step(&mut self, actions: &[usize]) -> Vec<Result<VecStep, EnvError>> {
        let work: Vec<Option<Work>> = actions.iter().map(|&a| Some(Work::Step(a))).collect();
        self.advance(&work)
            .into_iter()
            .map(|done| done.expect("work for every member").map(Done::into_step))
            .collect()
    }

    /// Member `i` does `work[i]` where it is given (starts an episode or steps), all at once:
    /// a vector whose members' episodes end at different times starts some while it steps the
    /// others (gymnasium's autoreset).
    pub fn advance(&mut self, work: &[Option<Work>]) -> Vec<Option<Result<Done, EnvError>>> {
        let jobs = work
            .iter()
            .map(|w| {
                w.map(|w| {
                    Box::new(move |env: &mut JunctionEnv| match w {
                        Work::Reset { seed, next } => {
                            reset_then_prefetch(env, seed, next).map(Done::Reset)
                        }
                        Work::Step(action) => {
                            let step = env.step(action)?;
                            let ended = step.terminated || step.truncated;
                            let summary = if ended { Some(env.finished_summary()?) } else { None };
                            Ok(Done::Step((step, summary)))
                        }
                    }) as Job<Done>
                })
            })
            .collect();
        self.on_each(jobs)
    }

    /// Ends every member's simulations; the first failure is returned.
    pub fn close(&mut self) -> Result<(), EnvError> {
        let jobs = (0..self.len())
            .map(|_| Some(Box::new(|env: &mut JunctionEnv| env.close()) as Job<()>))
            .collect();
        self.on_each(jobs).into_iter().flatten().collect()
    }
}
