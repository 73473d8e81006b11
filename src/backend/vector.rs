//! Several simulations stepped at once. Each member backend lives on a thread of its own,
//! pinned to a CPU together with the SUMO (or worker process) it drives; a call goes to every
//! member at once and returns when all have answered. TraCI members are SUMO servers driven
//! from this process; libsumo members run in worker processes ([`super::worker`]).

use std::path::Path;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::thread::JoinHandle;

use super::traci::TraciBackend;
use super::worker::{Request, Response, WorkerBackend, serve};
use super::{Backend, BackendError, BackendKind, Control, StepReport};
use crate::sumo::SumoArgs;
use crate::sumo::process::pin_current_thread;
use crate::traci::ConnectOptions;

struct Member {
    requests: Option<Sender<Request>>,
    responses: Receiver<Response>,
    thread: Option<JoinHandle<()>>,
}

pub struct VecBackend {
    members: Vec<Member>,
}

impl VecBackend {
    /// `n` members of `kind`; libsumo members run in worker processes started from
    /// `program` (the cosim binary).
    pub fn new(kind: BackendKind, n: usize, program: &Path) -> VecBackend {
        let program = program.to_owned();
        VecBackend::with(n, move |_, cpu| -> Result<Box<dyn Backend>, BackendError> {
            Ok(match kind {
                BackendKind::Libsumo => Box::new(WorkerBackend::new(&program, BackendKind::Libsumo)),
                BackendKind::Traci => Box::new(TraciBackend::new(ConnectOptions { cpu, ..ConnectOptions::default() })?),
            })
        })
    }

    /// `n` members made by `make(index, cpu)` on their own threads, member `i` on CPU
    /// `i mod cores` (processes a member starts inherit its CPU).
    pub fn with<F>(n: usize, make: F) -> VecBackend
    where
        F: Fn(usize, Option<usize>) -> Result<Box<dyn Backend>, BackendError> + Send + Sync + 'static,
    {
        let cores = crate::sumo::process::cpu_count();
        let make = std::sync::Arc::new(make);
        let members = (0..n)
            .map(|i| {
                let (requests, inbox) = channel::<Request>();
                let (outbox, responses) = channel::<Response>();
                let make = std::sync::Arc::clone(&make);
                let thread = std::thread::Builder::new()
                    .name(format!("sim-{i}"))
                    .spawn(move || {
                        let cpu = Some(i % cores).filter(|cpu| pin_current_thread(*cpu).is_ok());
                        let mut backend = make(i, cpu);
                        for request in inbox {
                            let response = match backend.as_mut() {
                                Ok(backend) => serve(backend.as_mut(), request),
                                Err(e) => Response::Failed(e.clone()),
                            };
                            if outbox.send(response).is_err() {
                                break;
                            }
                        }
                        if let Ok(backend) = backend.as_mut() {
                            let _ = backend.close();
                        }
                    })
                    .expect("spawn a simulation thread");
                Member { requests: Some(requests), responses, thread: Some(thread) }
            })
            .collect();
        VecBackend { members }
    }

    pub fn len(&self) -> usize {
        self.members.len()
    }

    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }

    /// Sends `requests[i]` to member `i`, all at once, and returns their answers in order.
    pub fn call_all(&mut self, requests: Vec<Request>) -> Vec<Response> {
        assert_eq!(requests.len(), self.members.len(), "one request per member");
        let gone = || Response::Failed(BackendError::Lost("the simulation thread ended".into()));
        let sent: Vec<bool> = self
            .members
            .iter()
            .zip(requests)
            .map(|(m, r)| m.requests.as_ref().is_some_and(|tx| tx.send(r).is_ok()))
            .collect();
        self.members
            .iter()
            .zip(sent)
            .map(|(m, sent)| if sent { m.responses.recv().unwrap_or_else(|_| gone()) } else { gone() })
            .collect()
    }

    /// Loads member `i` with `args[i]`.
    pub fn load_all(&mut self, args: &[SumoArgs]) -> Vec<Result<(), BackendError>> {
        let requests = args.iter().cloned().map(Request::Load).collect();
        self.call_all(requests).into_iter().map(done).collect()
    }

    pub fn watch_all(&mut self, vehicle: &str, radius_m: f64) -> Vec<Result<(), BackendError>> {
        let requests = (0..self.len()).map(|_| Request::Watch { vehicle: vehicle.to_owned(), radius_m }).collect();
        self.call_all(requests).into_iter().map(done).collect()
    }

    /// Member `i` applies `steps[i].0`, then advances to `steps[i].1`.
    pub fn step_all(&mut self, steps: Vec<(Vec<Control>, f64)>) -> Vec<Result<StepReport, BackendError>> {
        let requests = steps.into_iter().map(|(controls, target_time)| Request::Step { controls, target_time }).collect();
        self.call_all(requests)
            .into_iter()
            .map(|r| match r {
                Response::Step(report) => Ok(report),
                Response::Failed(e) => Err(e),
                other => Err(BackendError::Lost(format!("answer {other:?} to a step"))),
            })
            .collect()
    }
}

fn done(response: Response) -> Result<(), BackendError> {
    match response {
        Response::Done => Ok(()),
        Response::Failed(e) => Err(e),
        other => Err(BackendError::Lost(format!("answer {other:?} where Done was expected"))),
    }
}

impl Drop for VecBackend {
    fn drop(&mut self) {
        // Closing the request channels ends each thread, which closes its backend.
        for m in &mut self.members {
            m.requests = None;
        }
        for m in &mut self.members {
            if let Some(thread) = m.thread.take() {
                let _ = thread.join();
            }
        }
    }
}
