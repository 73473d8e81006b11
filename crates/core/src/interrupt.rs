//! Requests to stop: Ctrl-C (SIGINT) always, and for long work (training, evaluation, sweeps)
//! SIGTERM (Slurm's `scancel`, time limit and preemption; Kubernetes' eviction) and SIGUSR1
//! (what `sbatch --signal` sends ahead of a time limit). Each asks the work to stop after the
//! episode it is in, writing what was finished; the command then fails with [`Interrupted`]
//! and the process exits with [`EXIT_INTERRUPTED`]. A second Ctrl-C ends the process at once;
//! SIGTERM and SIGUSR1 repeat the same request.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// The exit code of a command stopped by a request (sysexits' EX_TEMPFAIL: run it again to
/// continue).
pub const EXIT_INTERRUPTED: u8 = 75;

/// Long work stopped on request before it was done; what was finished is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error(
    "interrupted: stopped on request (Ctrl-C, SIGTERM or SIGUSR1) after writing what was finished"
)]
pub struct Interrupted;

extern "C" fn on_signal(signal: libc::c_int) {
    if REQUESTED.swap(true, Ordering::SeqCst) && signal == libc::SIGINT {
        // SAFETY: _exit is async-signal-safe.
        unsafe { libc::_exit(130) };
    }
}

fn handle(signal: libc::c_int) {
    // SAFETY: the handler only touches an atomic and calls _exit.
    unsafe {
        libc::signal(signal, on_signal as *const () as libc::sighandler_t);
    }
}

/// Installs the Ctrl-C handler (once, at start-up).
pub fn install() {
    handle(libc::SIGINT);
}

/// Makes SIGTERM and SIGUSR1 requests to stop too (for long work that checks
/// [`requested`]; without it they end the process as by default).
pub fn install_stop_signals() {
    handle(libc::SIGTERM);
    handle(libc::SIGUSR1);
}

/// Whether a stop was requested.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}

/// `Err(Interrupted)` when a stop was requested.
pub fn check() -> Result<(), Interrupted> {
    if requested() { Err(Interrupted) } else { Ok(()) }
}

/// Passes a request to stop on to the child process `pid` (a cosim that installed
/// [`install_stop_signals`]): SIGTERM, which it takes as a request, however often it comes.
pub fn request_stop_of(pid: u32) {
    // SAFETY: kill(2) has no memory effects; the caller names a child it has not reaped.
    unsafe {
        libc::kill(pid as libc::pid_t, libc::SIGTERM);
    }
}
