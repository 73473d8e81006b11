//! A SUMO child process serving TraCI on a loopback port: spawned from [`SumoArgs`], its
//! output forwarded to `tracing`, killed when dropped (and by the kernel if cosim dies).

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Read};
use std::net::{Ipv4Addr, SocketAddr, TcpListener};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};

use super::SumoArgs;

/// How many of SUMO's last output lines are kept for error messages.
const TAIL_LINES: usize = 20;

#[derive(Debug, thiserror::Error)]
pub enum ProcessError {
    #[error("cannot find a free loopback port: {0}")]
    NoPort(std::io::Error),
    #[error("cannot start {}: {source}", program.display())]
    Spawn { program: PathBuf, source: std::io::Error },
    #[error("{} exited ({status}) before accepting a TraCI connection{}", program.display(), tail_text(tail))]
    Exited { program: PathBuf, status: ExitStatus, tail: String },
}

fn tail_text(tail: &str) -> String {
    if tail.is_empty() { String::new() } else { format!(":\n{tail}") }
}

/// The CPU the calling thread is running on now.
pub fn current_cpu() -> Option<usize> {
    // SAFETY: sched_getcpu has no preconditions.
    let cpu = unsafe { libc::sched_getcpu() };
    usize::try_from(cpu).ok()
}

/// The machine's online CPUs (not limited by the calling thread's affinity).
pub fn cpu_count() -> usize {
    // SAFETY: sysconf has no preconditions.
    let n = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) };
    usize::try_from(n).ok().filter(|n| *n > 0).unwrap_or(1)
}

/// Keeps the calling thread on `cpu` from now on (processes it spawns inherit this).
pub fn pin_current_thread(cpu: usize) -> std::io::Result<()> {
    set_affinity(cpu)
}

fn set_affinity(cpu: usize) -> std::io::Result<()> {
    // SAFETY: the set is zeroed and sized as the kernel expects; pid 0 is the calling thread.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

/// The CPU time process `pid` has used so far, from `/proc/PID/schedstat`.
pub fn cpu_time_of(pid: u32) -> Option<std::time::Duration> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/schedstat")).ok()?;
    text.split_whitespace().next()?.parse().ok().map(std::time::Duration::from_nanos)
}

/// A free TCP port on the loopback interface (free now; SUMO may still lose a race for it).
pub fn free_port() -> Result<u16, ProcessError> {
    let listener = TcpListener::bind((Ipv4Addr::LOCALHOST, 0)).map_err(ProcessError::NoPort)?;
    Ok(listener.local_addr().map_err(ProcessError::NoPort)?.port())
}

pub struct SumoProcess {
    child: Child,
    program: PathBuf,
    port: u16,
    tail: Arc<Mutex<VecDeque<String>>>,
}

impl SumoProcess {
    /// Starts `program` (sumo or sumo-gui) with `args` and `--remote-port port`, on CPU `cpu`
    /// when given.
    pub fn spawn(program: &Path, args: &SumoArgs, port: u16, cpu: Option<usize>) -> Result<SumoProcess, ProcessError> {
        let mut command = Command::new(program);
        command
            .args(args.to_args())
            .args(["--remote-port", &port.to_string()])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        // SAFETY: setpgid, prctl and sched_setaffinity are async-signal-safe. SUMO gets a
        // process group of its own, so a Ctrl-C in the terminal reaches cosim (which finishes
        // its episode and closes SUMO) rather than killing SUMO mid-step; the kernel kills
        // SUMO when its parent dies, so no SUMO outlives a crashed or killed cosim; and SUMO
        // stays on the CPU its client runs on.
        unsafe {
            use std::os::unix::process::CommandExt;
            command.pre_exec(move || {
                libc::setpgid(0, 0);
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
                match cpu {
                    Some(cpu) => set_affinity(cpu),
                    None => Ok(()),
                }
            });
        }
        let mut child = command
            .spawn()
            .map_err(|source| ProcessError::Spawn { program: program.to_owned(), source })?;
        let tail = Arc::new(Mutex::new(VecDeque::with_capacity(TAIL_LINES)));
        let pid = child.id();
        if let Some(stderr) = child.stderr.take() {
            forward(stderr, pid, Arc::clone(&tail));
        }
        if let Some(stdout) = child.stdout.take() {
            forward(stdout, pid, Arc::clone(&tail));
        }
        tracing::debug!(pid, port, program = %program.display(), "started SUMO");
        Ok(SumoProcess { child, program: program.to_owned(), port, tail })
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
                // Give the forwarding threads a moment to catch SUMO's last words.
                std::thread::sleep(std::time::Duration::from_millis(20));
                Some(ProcessError::Exited { program: self.program.clone(), status, tail: self.output_tail() })
            }
            _ => None,
        }
    }

    /// SUMO's last output lines.
    pub fn output_tail(&self) -> String {
        self.tail.lock().map(|t| t.iter().cloned().collect::<Vec<_>>().join("\n")).unwrap_or_default()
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
/// keeping the last few for error messages.
fn forward(stream: impl Read + Send + 'static, pid: u32, tail: Arc<Mutex<VecDeque<String>>>) {
    std::thread::spawn(move || {
        for line in BufReader::new(stream).lines() {
            let Ok(line) = line else { break };
            if line.starts_with("Error") {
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
    });
}
