//! Backends in worker processes: the same binary started as `cosim worker`, one backend per
//! process (libsumo allows one simulation per process), talking to its parent over pipes in
//! a compact binary protocol (postcard), one message each way per call — a decision's
//! controls travel with its step. A worker that dies is reported as a lost simulation
//! ([`BackendError::Lost`]) and started anew by the next `load`.

use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

use serde::{Deserialize, Serialize};

use super::{Backend, BackendError, BackendKind, Control, StepReport, VehicleState};
use crate::sumo::SumoArgs;

/// The largest message accepted either way.
const MAX_MESSAGE_BYTES: usize = 64 << 20;

/// A call to a backend, as one message.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Request {
    Load(SumoArgs),
    Watch {
        vehicle: String,
        radius_m: f64,
    },
    /// The controls of a decision, then its advance.
    Step {
        controls: Vec<Control>,
        target_time: f64,
    },
    Vehicles,
    VehicleParameter {
        vehicle: String,
        key: String,
    },
    VehicleParameters {
        vehicle: String,
        keys: Vec<String>,
    },
    SaveState(PathBuf),
    LoadState(PathBuf),
    Close,
}

/// A backend's answer to one [`Request`].
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Response {
    Done,
    Step(StepReport),
    Vehicles(Vec<VehicleState>),
    Text(String),
    Texts(Vec<Option<String>>),
    Time(f64),
    Failed(BackendError),
}

/// Carries out one request on `backend`.
pub fn serve(backend: &mut dyn Backend, request: Request) -> Response {
    let done = |r: Result<(), BackendError>| r.map_or_else(Response::Failed, |()| Response::Done);
    match request {
        Request::Load(args) => done(backend.load(&args)),
        Request::Watch { vehicle, radius_m } => done(backend.watch(&vehicle, radius_m)),
        Request::Step { controls, target_time } => {
            match backend.apply(&controls).and_then(|()| backend.step(target_time)) {
                Ok(report) => Response::Step(report),
                Err(e) => Response::Failed(e),
            }
        }
        Request::Vehicles => backend.vehicles().map_or_else(Response::Failed, Response::Vehicles),
        Request::VehicleParameter { vehicle, key } => {
            backend.vehicle_parameter(&vehicle, &key).map_or_else(Response::Failed, Response::Text)
        }
        Request::VehicleParameters { vehicle, keys } => {
            let keys: Vec<&str> = keys.iter().map(String::as_str).collect();
            backend
                .vehicle_parameters(&vehicle, &keys)
                .map_or_else(Response::Failed, Response::Texts)
        }
        Request::SaveState(path) => done(backend.save_state(&path)),
        Request::LoadState(path) => {
            backend.load_state(&path).map_or_else(Response::Failed, Response::Time)
        }
        Request::Close => done(backend.close()),
    }
}

/// Writes one message: a 4-byte little-endian length, then the postcard bytes.
pub fn write_message<T: Serialize>(w: &mut impl Write, message: &T) -> std::io::Result<()> {
    let bytes = postcard::to_stdvec(message).map_err(std::io::Error::other)?;
    w.write_all(&(bytes.len() as u32).to_le_bytes())?;
    w.write_all(&bytes)?;
    w.flush()
}

/// Reads one message written by [`write_message`]; `None` at a clean end of the stream.
pub fn read_message<T: for<'de> Deserialize<'de>>(r: &mut impl Read) -> std::io::Result<Option<T>> {
    let mut len = [0u8; 4];
    match r.read_exact(&mut len) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(None),
        Err(e) => return Err(e),
    }
    let len = u32::from_le_bytes(len) as usize;
    if len > MAX_MESSAGE_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("a {len}-byte message"),
        ));
    }
    let mut bytes = vec![0; len];
    r.read_exact(&mut bytes)?;
    postcard::from_bytes(&bytes)
        .map(Some)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
}

/// The body of `cosim worker`: serves requests from stdin on one backend of `kind` until
/// the parent closes the pipe. Whatever SUMO prints goes to stderr: stdout carries only the
/// protocol.
pub fn run_worker(kind: BackendKind) -> std::io::Result<()> {
    // SAFETY: plain descriptor duplication before any other thread writes to stdout.
    let protocol = unsafe {
        let fd = libc::dup(1);
        if fd < 0 || libc::dup2(2, 1) < 0 {
            return Err(std::io::Error::last_os_error());
        }
        <std::fs::File as std::os::fd::FromRawFd>::from_raw_fd(fd)
    };
    let mut output = BufWriter::new(protocol);
    let mut input = BufReader::new(std::io::stdin().lock());
    let mut backend = match kind.open() {
        Ok(backend) => Some(backend),
        Err(e) => {
            // Answer every request with the reason, so the parent can say it.
            while read_message::<Request>(&mut input)?.is_some() {
                write_message(&mut output, &Response::Failed(e.clone()))?;
            }
            None
        }
    };
    if let Some(backend) = backend.as_mut() {
        while let Some(request) = read_message::<Request>(&mut input)? {
            let close = matches!(request, Request::Close);
            write_message(&mut output, &serve(backend.as_mut(), request))?;
            if close {
                break;
            }
        }
    }
    Ok(())
}

struct Worker {
    child: Child,
    input: BufWriter<ChildStdin>,
    output: BufReader<ChildStdout>,
}

impl Worker {
    fn spawn(program: &Path, kind: BackendKind) -> Result<Worker, BackendError> {
        let mut command = Command::new(program);
        let kind_name = kind.name();
        command
            .args(["worker", "--backend", kind_name])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped());
        crate::exec::child::dies_with_parent(&mut command, crate::exec::child::Group::Parent);
        let mut child = command.spawn().map_err(|e| {
            BackendError::Unavailable(format!("cannot start the worker {}: {e}", program.display()))
        })?;
        let input = BufWriter::new(child.stdin.take().expect("piped stdin"));
        let output = BufReader::new(child.stdout.take().expect("piped stdout"));
        tracing::debug!(pid = child.id(), "started a {kind_name} worker");
        Ok(Worker { child, input, output })
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A backend of another kind running in a worker process.
pub struct WorkerBackend {
    program: PathBuf,
    kind: BackendKind,
    worker: Option<Worker>,
    pending: Vec<Control>,
}

impl WorkerBackend {
    /// A backend of `kind` in a worker process started from `program` (the cosim binary) at
    /// the first `load`.
    pub fn new(program: &Path, kind: BackendKind) -> WorkerBackend {
        WorkerBackend { program: program.to_owned(), kind, worker: None, pending: Vec::new() }
    }

    /// The worker's process id, while it runs.
    pub fn pid(&self) -> Option<u32> {
        self.worker.as_ref().map(|w| w.child.id())
    }

    fn call(&mut self, request: &Request) -> Result<Response, BackendError> {
        let Some(worker) = self.worker.as_mut() else {
            return Err(BackendError::Lost(
                "the worker process is not running (it died); load again".into(),
            ));
        };
        let exchange = write_message(&mut worker.input, request)
            .and_then(|()| read_message::<Response>(&mut worker.output));
        match exchange {
            Ok(Some(Response::Failed(e))) => Err(e),
            Ok(Some(response)) => Ok(response),
            Ok(None) | Err(_) => {
                let mut worker = self.worker.take().expect("checked above");
                let status = worker.child.try_wait().ok().flatten();
                Err(BackendError::Lost(match status {
                    Some(status) => {
                        format!("the worker process {} died ({status})", worker.child.id())
                    }
                    None => format!("the worker process {} stopped answering", worker.child.id()),
                }))
            }
        }
    }

    fn expect_done(&mut self, request: &Request) -> Result<(), BackendError> {
        match self.call(request)? {
            Response::Done => Ok(()),
            other => Err(BackendError::Lost(format!(
                "the worker answered {other:?} where Done was expected"
            ))),
        }
    }
}

impl Backend for WorkerBackend {
    fn load(&mut self, args: &SumoArgs) -> Result<(), BackendError> {
        self.pending.clear();
        if self.worker.is_none() {
            self.worker = Some(Worker::spawn(&self.program, self.kind)?);
        }
        self.expect_done(&Request::Load(args.clone()))
    }

    fn watch(&mut self, vehicle: &str, radius_m: f64) -> Result<(), BackendError> {
        self.expect_done(&Request::Watch { vehicle: vehicle.to_owned(), radius_m })
    }

    fn apply(&mut self, controls: &[Control]) -> Result<(), BackendError> {
        self.pending.extend_from_slice(controls);
        Ok(())
    }

    fn step(&mut self, target_time: f64) -> Result<StepReport, BackendError> {
        let request = Request::Step { controls: std::mem::take(&mut self.pending), target_time };
        match self.call(&request)? {
            Response::Step(report) => Ok(report),
            other => Err(BackendError::Lost(format!("the worker answered {other:?} to a step"))),
        }
    }

    fn vehicles(&mut self) -> Result<Vec<VehicleState>, BackendError> {
        match self.call(&Request::Vehicles)? {
            Response::Vehicles(vehicles) => Ok(vehicles),
            other => {
                Err(BackendError::Lost(format!("the worker answered {other:?} to a vehicle list")))
            }
        }
    }

    fn vehicle_parameter(&mut self, vehicle: &str, key: &str) -> Result<String, BackendError> {
        match self
            .call(&Request::VehicleParameter { vehicle: vehicle.to_owned(), key: key.to_owned() })?
        {
            Response::Text(text) => Ok(text),
            other => {
                Err(BackendError::Lost(format!("the worker answered {other:?} to a parameter")))
            }
        }
    }

    fn vehicle_parameters(
        &mut self,
        vehicle: &str,
        keys: &[&str],
    ) -> Result<Vec<Option<String>>, BackendError> {
        let keys = keys.iter().map(|&k| k.to_owned()).collect();
        match self.call(&Request::VehicleParameters { vehicle: vehicle.to_owned(), keys })? {
            Response::Texts(values) => Ok(values),
            other => {
                Err(BackendError::Lost(format!("the worker answered {other:?} to parameters")))
            }
        }
    }

    fn save_state(&mut self, path: &Path) -> Result<(), BackendError> {
        self.expect_done(&Request::SaveState(path.to_owned()))
    }

    fn load_state(&mut self, path: &Path) -> Result<f64, BackendError> {
        self.pending.clear();
        match self.call(&Request::LoadState(path.to_owned()))? {
            Response::Time(time) => Ok(time),
            other => {
                Err(BackendError::Lost(format!("the worker answered {other:?} to a state load")))
            }
        }
    }

    fn close(&mut self) -> Result<(), BackendError> {
        if self.worker.is_none() {
            return Ok(());
        }
        let result = self.expect_done(&Request::Close);
        self.worker = None;
        result
    }
}

impl Drop for WorkerBackend {
    fn drop(&mut self) {
        let _ = self.close();
    }
}
