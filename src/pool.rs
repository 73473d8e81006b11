//! A pool of persistent threads, each pinned to a CPU and owning one member (a backend, an
//! environment) made on that thread: a call hands every member a job at once and returns
//! when all have answered. Members are made on their own threads because a process a thread
//! starts (SUMO, a worker) dies with that thread; the threads live as long as the pool.

use std::sync::mpsc::{Sender, channel};
use std::thread::JoinHandle;

use crate::sumo::process::{cpu_count, pin_current_thread, unpin_current_thread};

/// Work for one member.
pub type Job<T> = Box<dyn FnOnce(&mut T) + Send>;

struct Member<T> {
    jobs: Option<Sender<Job<T>>>,
    thread: Option<JoinHandle<()>>,
}

pub struct Pool<T> {
    members: Vec<Member<T>>,
}

/// A member's thread ended (it panicked) before answering.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the thread of member {0} ended")]
pub struct MemberGone(pub usize);

impl<T: 'static> Pool<T> {
    /// `n` members made by `make(index, cpu)` on their own threads, member `i` on CPU
    /// `i mod cores` (processes it starts inherit the CPU); the first member that cannot be
    /// made fails the pool.
    pub fn new<E: Send + 'static>(n: usize, make: impl Fn(usize, Option<usize>) -> Result<T, E> + Send + Sync + 'static) -> Result<Pool<T>, E> {
        let cores = cpu_count();
        let make = std::sync::Arc::new(make);
        let (ready, made) = channel::<Result<(), E>>();
        let members = (0..n)
            .map(|i| {
                let (jobs, inbox) = channel::<Job<T>>();
                let (make, ready) = (std::sync::Arc::clone(&make), ready.clone());
                let thread = std::thread::Builder::new()
                    .name(format!("member-{i}"))
                    .spawn(move || {
                        let cpu = Some(i % cores).filter(|cpu| pin_current_thread(*cpu).is_ok());
                        let mut member = match make(i, cpu) {
                            Ok(member) => member,
                            Err(e) => return drop(ready.send(Err(e))),
                        };
                        let _ = ready.send(Ok(()));
                        drop(ready);
                        for job in inbox {
                            job(&mut member);
                        }
                    })
                    .map_err(|e| tracing::error!("cannot start the thread of member {i}: {e}"))
                    .ok();
                Member { jobs: thread.as_ref().map(|_| jobs), thread }
            })
            .collect();
        drop(ready);
        // The calling thread hands out the jobs and waits for the answers. With one member it
        // stays beside it (across CPUs a wakeup costs more than a round trip to SUMO); with
        // more it may run anywhere, which measured best (pinned beside member 0, it held up
        // that member's every step).
        let _ = if n == 1 { pin_current_thread(0) } else { unpin_current_thread() };
        let pool = Pool { members };
        // A member that could not be made fails the pool (dropping it ends the others).
        for result in made {
            result?;
        }
        Ok(pool)
    }

    pub fn len(&self) -> usize {
        self.members.len()
    }

    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }

    /// Runs `jobs[i]` on member `i` (none where it is `None`), all at once; their results in
    /// order.
    pub fn call<R: Send + 'static>(&mut self, jobs: Vec<Option<Box<dyn FnOnce(&mut T) -> R + Send>>>) -> Vec<Option<Result<R, MemberGone>>> {
        assert_eq!(jobs.len(), self.members.len(), "one job (or none) per member");
        let (results, answers) = channel::<(usize, R)>();
        let sent: Vec<bool> = self
            .members
            .iter()
            .zip(jobs)
            .enumerate()
            .map(|(i, (member, job))| {
                let Some(job) = job else { return false };
                let results = results.clone();
                let job: Job<T> = Box::new(move |t| {
                    let _ = results.send((i, job(t)));
                });
                // A thread that is gone drops the job, and with it the way to answer.
                if let Some(jobs) = member.jobs.as_ref() {
                    let _ = jobs.send(job);
                }
                true
            })
            .collect();
        drop(results);
        let mut out: Vec<Option<Result<R, MemberGone>>> =
            sent.iter().enumerate().map(|(i, sent)| sent.then_some(Err(MemberGone(i)))).collect();
        // Every job's sender is dropped when it ran (or its thread is gone): this ends.
        for (i, result) in answers {
            out[i] = Some(Ok(result));
        }
        out
    }

    /// Runs `f(i, member)` on every member at once; the results in order.
    pub fn each<R: Send + 'static>(&mut self, f: impl Fn(usize, &mut T) -> R + Send + Sync + 'static) -> Vec<Result<R, MemberGone>> {
        let f = std::sync::Arc::new(f);
        let jobs = (0..self.len())
            .map(|i| {
                let f = std::sync::Arc::clone(&f);
                Some(Box::new(move |t: &mut T| f(i, t)) as Box<dyn FnOnce(&mut T) -> R + Send>)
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
