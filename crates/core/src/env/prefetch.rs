//! The standby simulation of an environment that prefetches: while an episode runs on the
//! environment's backend, the next episode's start (load, warm-up, the ego's insertion) is
//! prepared on a second backend by a thread of its own, on another CPU. `reset` then swaps
//! the two, and the thread goes on with the one just left. Resets cost SUMO more than a
//! whole episode of decisions (loading the network and 30 s of warm-up against 13 decisions),
//! so with two CPUs most of that time leaves the episode loop.
//!
//! Which simulation runs an episode changes nothing in it: every start loads the simulation
//! anew with the episode's seed.

use std::path::Path;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::thread::JoinHandle;

use super::{EnvError, Start, start_episode};
use crate::backend::{Backend, BackendError, BackendKind};
use crate::exec::cpu::move_to;
use crate::scenario::LoadedScenario;

/// A backend and the CPU its simulation runs on (the thread driving it is pinned there).
type Placed = (Box<dyn Backend>, Option<usize>);

struct Job {
    seed: u64,
    sumo_drives: bool,
    backend: Placed,
}

struct Prepared {
    seed: u64,
    backend: Placed,
    start: Result<Start, EnvError>,
}

pub(crate) struct Standby {
    jobs: Option<Sender<Job>>,
    prepared: Receiver<Prepared>,
    thread: Option<JoinHandle<()>>,
    /// The standby backend while it has nothing to do.
    idle: Option<Placed>,
    /// The seed being prepared, while the thread has the backend (or until it is taken).
    pending: Option<u64>,
    /// The prepared start, once [`Standby::wait`] has received it.
    ready: Option<Prepared>,
    /// The CPU of the environment's current backend.
    active_cpu: Option<usize>,
}

impl Standby {
    pub(crate) fn new(
        scenario: LoadedScenario,
        standby: Box<dyn Backend>,
        [active_cpu, standby_cpu]: [Option<usize>; 2],
    ) -> Standby {
        let (jobs, inbox) = channel::<Job>();
        let (outbox, prepared) = channel::<Prepared>();
        // One thread for the environment's life: a SUMO started from a thread dies with it.
        let thread = std::thread::Builder::new()
            .name("standby".into())
            .spawn(move || {
                for Job { seed, sumo_drives, backend: (mut backend, cpu) } in inbox {
                    move_to(cpu);
                    let preparing = std::time::Instant::now();
                    let start = start_episode(backend.as_mut(), &scenario, sumo_drives, seed);
                    tracing::trace!(
                        seed,
                        ?cpu,
                        took_us = preparing.elapsed().as_micros() as u64,
                        "standby: prepared"
                    );
                    if let Err(e) = &start {
                        tracing::debug!(seed, "the standby could not prepare the episode: {e}");
                    }
                    if outbox.send(Prepared { seed, backend: (backend, cpu), start }).is_err() {
                        break;
                    }
                }
            })
            .map_err(|e| tracing::warn!("no standby simulation (cannot start its thread: {e})"))
            .ok();
        Standby {
            jobs: thread.as_ref().map(|_| jobs),
            prepared,
            thread,
            idle: Some((standby, standby_cpu)),
            pending: None,
            ready: None,
            active_cpu,
        }
    }

    /// Starts preparing the episode of `seed`, unless the standby is busy.
    pub(crate) fn prepare(&mut self, seed: u64, sumo_drives: bool) {
        let (Some(jobs), None) = (self.jobs.as_ref(), self.pending) else { return };
        let Some(backend) = self.idle.take() else { return };
        match jobs.send(Job { seed, sumo_drives, backend }) {
            Ok(()) => {
                tracing::trace!(seed, "standby: preparing");
                self.pending = Some(seed);
            }
            Err(returned) => self.idle = Some(returned.0.backend),
        }
    }

    /// Blocks until the episode being prepared (if any) is ready to be taken.
    pub(crate) fn wait(&mut self) {
        if self.pending.is_some() && self.ready.is_none() {
            self.ready = self.prepared.recv().ok();
        }
    }

    /// The start of `seed` if that is what was prepared: its backend becomes `active`, and the
    /// calling thread moves to its CPU. Otherwise `None` (after waiting for the standby to
    /// finish what it was doing).
    pub(crate) fn take(
        &mut self,
        seed: u64,
        active: &mut Box<dyn Backend>,
    ) -> Option<Result<Start, EnvError>> {
        let waiting = std::time::Instant::now();
        self.wait();
        self.pending.take()?;
        let Prepared { seed: prepared_seed, backend: (backend, cpu), start } = self.ready.take()?;
        tracing::trace!(seed, waited_us = waiting.elapsed().as_micros() as u64, "standby: ready");
        if prepared_seed != seed {
            self.idle = Some((backend, cpu));
            return None;
        }
        move_to(cpu);
        let old = std::mem::replace(active, backend);
        let old_cpu = std::mem::replace(&mut self.active_cpu, cpu);
        self.idle = Some((old, old_cpu));
        Some(start)
    }

    /// Ends the standby's simulation and its thread.
    pub(crate) fn close(&mut self) -> Result<(), BackendError> {
        self.wait();
        self.pending = None;
        if let Some(prepared) = self.ready.take() {
            self.idle = Some(prepared.backend);
        }
        let closed = match self.idle.as_mut() {
            Some((backend, _)) => backend.close(),
            None => Ok(()),
        };
        self.jobs = None;
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
        closed
    }
}

impl Drop for Standby {
    fn drop(&mut self) {
        let _ = self.close();
    }
}

/// A backend of `kind`: an in-process simulation stays in this process (its decisions cost no
/// pipe) unless the process already holds its one; otherwise one of its own.
pub(super) fn open_here_or_apart(
    kind: BackendKind,
    program: &Path,
) -> Result<Box<dyn Backend>, BackendError> {
    if kind.in_process() && !kind.held_here() { kind.open() } else { kind.open_apart(program) }
}
