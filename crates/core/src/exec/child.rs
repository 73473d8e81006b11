//! Child processes that die with cosim: the kernel kills them when the thread that started
//! them ends (`PR_SET_PDEATHSIG`), so no SUMO, worker or sweep cell outlives a crashed or
//! killed cosim.

use std::os::unix::process::CommandExt;
use std::process::Command;

/// Whether the child also gets a process group of its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// The parent's: a Ctrl-C in the terminal reaches both.
    Parent,
    /// Its own: a Ctrl-C reaches only cosim, which then ends its episode and closes the child
    /// itself (SUMO is not killed mid-step).
    Own,
}

/// Has `command`'s child die with the thread that starts it, in process group `group`.
pub fn dies_with_parent(command: &mut Command, group: Group) -> &mut Command {
    // SAFETY: setpgid and prctl are async-signal-safe.
    unsafe {
        command.pre_exec(move || {
            if group == Group::Own {
                libc::setpgid(0, 0);
            }
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
            Ok(())
        })
    }
}
