//! A SUMO child process serving TraCI on a loopback port: spawned from [`SumoArgs`], its
//! output forwarded to `tracing`, killed when dropped (and by the kernel if cosim dies). It
//! runs on the CPU of the thread that starts it.

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Read};
use std::net::{Ipv4Addr, SocketAddr, TcpListener};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};

use super::SumoArgs;
use crate::exec::child::{Group, dies_with_parent};
use crate::exec::cpu::cpu_time_of;

/// How many of SUMO's last output lines are kept for error messages.
const TAIL_LINES: usize = 20;

#[derive(Debug, thiserror::Error)]
pub enum ProcessError {
    #[error("cannot find a free loopback port: {0}")]
    NoPort(std::io::Error),
    #[error("cannot start {}: {source}", sumo.display())]
    Spawn { sumo: PathBuf, source: std::io::Error },
    #[error(
        "{} exited ({status}) before accepting a TraCI connection{}",
        sumo.display(),
        tail_text(tail)
    )]
    Exited { sumo: PathBuf, status: ExitStatus, tail: String },
}

fn tail_text(tail: &str) -> String {
    if tail.is_empty() { String::new() } else { format!(":\n{tail}") }
}

/// A free TCP port on the loopback interface (free now; SUMO may still lose a race for it).
pub fn free_port() -> Result<u16, ProcessError> {
    let listener = TcpListener::bind((Ipv4Addr::LOCALHOST, 0)).map_err(ProcessError::NoPort)?;
    Ok(listener.local_addr().map_err(ProcessError::NoPort)?.port())
}

pub struct SumoProcess {
    child: Child,
    sumo: PathBuf,
    port: u16,
    tail: Arc<Mutex<VecDeque<String>>>,
    /// The threads forwarding SUMO's stderr and stdout (each ends when its pipe closes).
    forwarders: Vec<std::thread::JoinHandle<()>>,
}

impl SumoProcess {
    /// Starts `sumo` (the sumo or sumo-gui binary) with `args` and `--remote-port port`, in a
    /// process group of its own (a Ctrl-C in the terminal reaches cosim, which finishes its episode
    /// and closes SUMO, rather than killing SUMO mid-step), dying with the calling thread.
    pub fn spawn(sumo: &Path, args: &SumoArgs, port: u16) -> Result<SumoProcess, ProcessError> {
        let mut command = Command::new(sumo);
        command
            .args(args.to_args())
            .args(["--remote-port", &port.to_string()])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        dies_with_parent(&mut command, Group::Own);
        let mut child = command
            .spawn()
            .map_err(|source| ProcessError::Spawn { sumo: sumo.to_owned(), source })?;
        let tail = Arc::new(Mutex::new(VecDeque::with_capacity(TAIL_LINES)));
        let pid = child.id();
        let mut forwarders = Vec::new();
        if let Some(stderr) = child.stderr.take() {
            forwarders.push(forward(stderr, pid, Arc::clone(&tail)));
        }
        if let Some(stdout) = child.stdout.take() {
            forwarders.push(forward(stdout, pid, Arc::clone(&tail)));
        }
        tracing::debug!(pid, port, sumo = %sumo.display(), "started SUMO");
        Ok(SumoProcess { child, sumo: sumo.to_owned(), port, tail, forwarders })
    }

    pub fn port(&self) -> u16 {
        self.port
    }

    pub fn address(&self) -> SocketAddr {
        SocketAddr::from((Ipv4Addr::LOCALHOST, self.port))
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// The CPU time SUMO has used so far (the kernel's scheduler statistics, in nanoseconds);
    /// `None` where the kernel does not keep them.
    pub fn cpu_time(&self) -> Option<std::time::Duration> {
        cpu_time_of(self.child.id())
    }

    /// The exit status if SUMO has exited, as an error with its last output lines.
    pub fn exited(&mut self) -> Option<ProcessError> {
        match self.child.try_wait() {
            Ok(Some(status)) => {
                // SUMO's last words: its pipes close with it, unless a process it started
                // holds them, so the forwarders are waited for at most a second.
                let deadline = std::time::Instant::now() + std::time::Duration::from_secs(1);
                while self.forwarders.iter().any(|f| !f.is_finished())
                    && std::time::Instant::now() < deadline
                {
                    std::thread::sleep(std::time::Duration::from_millis(5));
                }
                Some(ProcessError::Exited {
                    sumo: self.sumo.clone(),
                    status,
                    tail: self.output_tail(),
                })
            }
            _ => None,
        }
    }

    /// SUMO's last output lines.
    pub fn output_tail(&self) -> String {
        self.tail
            .lock()
            .map(|t| t.iter().cloned().collect::<Vec<_>>().join("\n"))
            .unwrap_or_default()
    }

    /// Kills SUMO and reaps it.
    pub fn kill(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }

    /// Waits for SUMO to exit by itself (after a TraCI close).
    pub fn wait(&mut self) -> std::io::Result<ExitStatus> {
        self.child.wait()
    }
}

impl Drop for SumoProcess {
    fn drop(&mut self) {
        self.kill();
    }
}

/// Forwards each line of SUMO's output to `tracing` (errors at warn, the rest at debug),
/// keeping the last few for error messages. A TraCI command SUMO refused is logged at debug:
/// the client has the same error in the reply and deals with it (the subscription to a
/// watched vehicle sent with the advance in which it arrives is refused so, as expected).
fn forward(
    stream: impl Read + Send + 'static,
    pid: u32,
    tail: Arc<Mutex<VecDeque<String>>>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        for line in BufReader::new(stream).lines() {
            let Ok(line) = line else { break };
            if line.starts_with("Error")
                && !line.starts_with("Error: Answered with error to command")
            {
                tracing::warn!(target: "sumo", pid, "{line}");
            } else {
                tracing::debug!(target: "sumo", pid, "{line}");
            }
            if let Ok(mut t) = tail.lock() {
                if t.len() == TAIL_LINES {
                    t.pop_front();
                }
                t.push_back(line);
            }
        }
    })
}
