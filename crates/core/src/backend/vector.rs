//! Several simulations stepped at once: each member backend on a thread of its own
//! ([`crate::exec::Pool`]), pinned to a CPU together with the SUMO (or worker process) it
//! drives; a call goes to every member at once and returns when all have answered. TraCI
//! members are SUMO servers driven from this process; libsumo members run in worker
//! processes ([`super::worker`]).

use std::path::Path;

use super::worker::{Request, Response, serve};
use super::{Backend, BackendError, BackendKind, Control, StepReport};
use crate::exec::Pool;
use crate::sumo::SumoArgs;

type Member = Result<Box<dyn Backend>, BackendError>;

pub struct VecBackend {
    pool: Pool<Member>,
}

impl VecBackend {
    /// `n` members of `kind`; libsumo members run in worker processes started from
    /// `program` (the cosim binary).
    pub fn new(kind: BackendKind, n: usize, program: &Path) -> VecBackend {
        let program = program.to_owned();
        VecBackend::with(n, move |_, _| kind.open_apart(&program))
    }

    /// `n` members made by `make(index, cpu)` on their own threads (see [`Pool::new`]).
    pub fn with(
        n: usize,
        make: impl Fn(usize, Option<usize>) -> Member + Send + Sync + 'static,
    ) -> VecBackend {
        // A member that cannot be made answers every request with the reason.
        let pool = Pool::new(n, move |i, cpu| Ok::<Member, std::convert::Infallible>(make(i, cpu)));
        VecBackend { pool: pool.unwrap_or_else(|never| match never {}) }
    }

    pub fn len(&self) -> usize {
        self.pool.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pool.is_empty()
    }

    /// Sends `requests[i]` to member `i`, all at once, and returns their answers in order.
    pub fn call_all(&mut self, requests: Vec<Request>) -> Vec<Response> {
        let jobs = requests
            .into_iter()
            .map(|request| {
                Some(Box::new(move |member: &mut Member| match member {
                    Ok(backend) => serve(backend.as_mut(), request),
                    Err(e) => Response::Failed(e.clone()),
                }) as Box<dyn FnOnce(&mut Member) -> Response + Send>)
            })
            .collect();
        self.pool
            .call(jobs)
            .into_iter()
            .map(|answer| match answer {
                Some(Ok(response)) => response,
                _ => Response::Failed(BackendError::Lost("the simulation thread ended".into())),
            })
            .collect()
    }

    /// Runs `f(i, member)` on every member at once, each on its own thread; a member that
    /// could not be made answers with the reason.
    pub fn each<R: Send + 'static>(
        &mut self,
        f: impl Fn(usize, &mut dyn Backend) -> Result<R, BackendError> + Send + Sync + 'static,
    ) -> Vec<Result<R, BackendError>> {
        self.pool
            .each(move |i, member: &mut Member| match member {
                Ok(backend) => f(i, backend.as_mut()),
                Err(e) => Err(e.clone()),
            })
            .into_iter()
            .map(|answer| answer.unwrap_or_else(|gone| Err(BackendError::Lost(gone.to_string()))))
            .collect()
    }

    /// Loads member `i` with `args[i]`.
    pub fn load_all(&mut self, args: &[SumoArgs]) -> Vec<Result<(), BackendError>> {
        let requests = args.iter().cloned().map(Request::Load).collect();
        self.call_all(requests).into_iter().map(done).collect()
    }

    pub fn watch_all(&mut self, vehicle: &str, radius_m: f64) -> Vec<Result<(), BackendError>> {
        let requests = (0..self.len())
            .map(|_| Request::Watch { vehicle: vehicle.to_owned(), radius_m })
            .collect();
        self.call_all(requests).into_iter().map(done).collect()
    }

    /// Member `i` applies `steps[i].0`, then advances to `steps[i].1`.
    pub fn step_all(
        &mut self,
        steps: Vec<(Vec<Control>, f64)>,
    ) -> Vec<Result<StepReport, BackendError>> {
        let requests = steps
            .into_iter()
            .map(|(controls, target_time)| Request::Step { controls, target_time })
            .collect();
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
