//! A pool of members (backends, environments) stepped at once: member 0 lives on the thread
//! that makes the pool, which is pinned to CPU 0 and runs member 0's jobs itself; every other
//! member lives on a persistent thread of its own, pinned to a CPU, and is made there. A call
//! hands every member a job at once and returns when all have answered.
//!
//! Members are made on the thread that drives them because a process a thread starts (SUMO,
//! a worker) dies with that thread; the pool's threads live as long as the pool, and the
//! thread that makes it must outlive it too. Running member 0 on the calling thread saves a
//! hand-over across CPUs each call, which on these VMs costs more than a round trip to SUMO.

use std::sync::mpsc::{Receiver, RecvError, Sender, TryRecvError, channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::cpu::{cpu_count, member_cpu, pin_current_thread};

/// How long a waiting thread polls before it sleeps, where every member has a CPU of its own:
/// the answer to a step usually comes within it, and waking a sleeping thread on another CPU
/// takes tens of microseconds here. Where members share CPUs, polling would only delay the
/// others, so they sleep at once.
const SPIN: Duration = Duration::from_micros(300);

/// The next message on `rx`, polled for `spin` before sleeping on it.
fn receive<M>(rx: &Receiver<M>, spin: Duration) -> Result<M, RecvError> {
    if spin.is_zero() {
        return rx.recv();
    }
    let deadline = Instant::now() + spin;
    loop {
        for _ in 0..64 {
            match rx.try_recv() {
                Ok(message) => return Ok(message),
                Err(TryRecvError::Disconnected) => return Err(RecvError),
                Err(TryRecvError::Empty) => std::hint::spin_loop(),
            }
        }
        if Instant::now() >= deadline {
            return rx.recv();
        }
    }
}

/// Work for one member.
pub type Job<T> = Box<dyn FnOnce(&mut T) + Send>;

/// Work for one member that answers with an `R`.
pub type Call<T, R> = Box<dyn FnOnce(&mut T) -> R + Send>;

struct Member<T> {
    jobs: Option<Sender<Job<T>>>,
    thread: Option<JoinHandle<()>>,
}

pub struct Pool<T> {
    /// Member 0, on the calling thread.
    local: Option<T>,
    /// How long a waiting thread polls (see [`SPIN`]).
    spin: Duration,
    /// Members 1, 2, …
    members: Vec<Member<T>>,
}

/// A member's thread ended (it panicked) before answering.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the thread of member {0} ended")]
pub struct MemberGone(pub usize);

impl<T: 'static> Pool<T> {
    /// `n` members made by `make(index, cpu)`, member `i` on CPU `i mod cores` (processes it
    /// starts inherit the CPU); the first member that cannot be made fails the pool.
    pub fn new<E: Send + 'static>(
        n: usize,
        make: impl Fn(usize, Option<usize>) -> Result<T, E> + Send + Sync + 'static,
    ) -> Result<Pool<T>, E> {
        let cores = cpu_count();
        let spin = if n <= cores { SPIN } else { Duration::ZERO };
        let make = std::sync::Arc::new(make);
        let (ready, made) = channel::<Result<(), E>>();
        let members = (1..n)
            .map(|i| {
                let (jobs, inbox) = channel::<Job<T>>();
                let (make, ready) = (std::sync::Arc::clone(&make), ready.clone());
                let thread = std::thread::Builder::new()
                    .name(format!("member-{i}"))
                    .spawn(move || {
                        let cpu =
                            Some(member_cpu(i)).filter(|cpu| pin_current_thread(*cpu).is_ok());
                        let mut member = match make(i, cpu) {
                            Ok(member) => member,
                            Err(e) => return drop(ready.send(Err(e))),
                        };
                        let _ = ready.send(Ok(()));
                        drop(ready);
                        while let Ok(job) = receive(&inbox, spin) {
                            job(&mut member);
                        }
                    })
                    .map_err(|e| tracing::error!("cannot start the thread of member {i}: {e}"))
                    .ok();
                Member { jobs: thread.as_ref().map(|_| jobs), thread }
            })
            .collect();
        drop(ready);
        // A member that cannot be made fails the pool (dropping it ends the others).
        let mut pool = Pool { local: None, spin, members };
        if n > 0 {
            let cpu = Some(0).filter(|cpu| pin_current_thread(*cpu).is_ok());
            pool.local = Some(make(0, cpu)?);
        }
        for result in made {
            result?;
        }
        Ok(pool)
    }

    pub fn len(&self) -> usize {
        usize::from(self.local.is_some()) + self.members.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Runs `jobs[i]` on member `i` (none where it is `None`), all at once; their results in
    /// order.
    pub fn call<R: Send + 'static>(
        &mut self,
        mut jobs: Vec<Option<Call<T, R>>>,
    ) -> Vec<Option<Result<R, MemberGone>>> {
        assert_eq!(jobs.len(), self.len(), "one job (or none) per member");
        let (results, answers) = channel::<(usize, R)>();
        let first = if jobs.is_empty() { None } else { jobs.remove(0) };
        let mut out: Vec<Option<Result<R, MemberGone>>> = Vec::with_capacity(self.len());
        out.push(None);
        for (i, (member, job)) in
            self.members.iter().zip(jobs).enumerate().map(|(k, pair)| (k + 1, pair))
        {
            let Some(job) = job else {
                out.push(None);
                continue;
            };
            let results = results.clone();
            let job: Job<T> = Box::new(move |t| {
                let _ = results.send((i, job(t)));
            });
            // A thread that is gone drops the job, and with it the way to answer.
            if let Some(jobs) = member.jobs.as_ref() {
                let _ = jobs.send(job);
            }
            out.push(Some(Err(MemberGone(i))));
        }
        drop(results);
        if let (Some(job), Some(local)) = (first, self.local.as_mut()) {
            out[0] = Some(Ok(job(local)));
        }
        // Every job's sender is dropped when it ran (or its thread is gone): this ends.
        while let Ok((i, result)) = receive(&answers, self.spin) {
            out[i] = Some(Ok(result));
        }
        out
    }

    /// Runs `f(i, member)` on every member at once; the results in order.
    pub fn each<R: Send + 'static>(
        &mut self,
        f: impl Fn(usize, &mut T) -> R + Send + Sync + 'static,
    ) -> Vec<Result<R, MemberGone>> {
        let f = std::sync::Arc::new(f);
        let jobs = (0..self.len())
            .map(|i| {
                let f = std::sync::Arc::clone(&f);
                Some(Box::new(move |t: &mut T| f(i, t)) as Call<T, R>)
            })
            .collect();
        self.call(jobs).into_iter().map(|r| r.expect("a job for every member")).collect()
    }
}

impl<T> Drop for Pool<T> {
    fn drop(&mut self) {
        // Closing the job channels ends each thread, which drops its member.
        for m in &mut self.members {
            m.jobs = None;
        }
        for m in &mut self.members {
            if let Some(thread) = m.thread.take() {
                let _ = thread.join();
            }
        }
    }
}
