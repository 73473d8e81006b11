//! CPU affinity and the project's placement rules. A client and the simulation it drives take
//! turns (one waits while the other works), so they share a CPU: measured on this project's
//! 2-core VMs, a TraCI round trip took 60–80 µs across cores and 7.6 µs on one. Processes
//! inherit the CPU of the thread that starts them, so pinning the driving thread before it
//! starts its SUMO (or worker) places both.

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

/// Keeps the calling thread on `cpu` from now on (processes it starts inherit this).
pub fn pin_current_thread(cpu: usize) -> std::io::Result<()> {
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

/// The CPUs a thread may run on. A caller whose thread is not cosim's (the Python package's)
/// keeps its own between cosim's calls, so that the threads it starts (a user's PyTorch pool)
/// are not all held on the CPU cosim placed a simulation's driver on.
#[derive(Clone, Copy)]
pub struct Affinity(libc::cpu_set_t);

impl Affinity {
    /// The calling thread's, where the kernel says.
    pub fn of_this_thread() -> Option<Affinity> {
        // SAFETY: the set is zeroed and sized as the kernel expects; pid 0 is the calling thread.
        let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
        let size = std::mem::size_of::<libc::cpu_set_t>();
        (unsafe { libc::sched_getaffinity(0, size, &mut set) } == 0).then_some(Affinity(set))
    }

    /// Gives the calling thread these CPUs (a failure leaves it as it is).
    pub fn apply_to_this_thread(&self) {
        // SAFETY: a set the kernel filled in, sized as it expects.
        unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &self.0) };
    }

    /// Runs `f` on the CPUs of `self`, then gives the calling thread back the ones it had.
    pub fn during<R>(&self, f: impl FnOnce() -> R) -> R {
        let before = Affinity::of_this_thread();
        self.apply_to_this_thread();
        let result = f();
        if let Some(before) = before {
            before.apply_to_this_thread();
        }
        result
    }
}

/// Runs `f` (which may place the calling thread), then gives the thread back the CPUs it had;
/// also returns the CPUs `f` left it on, for [`Affinity::during`] of later calls.
pub fn placed<R>(f: impl FnOnce() -> R) -> (R, Option<Affinity>) {
    let before = Affinity::of_this_thread();
    let result = f();
    let placed = Affinity::of_this_thread();
    if let Some(before) = before {
        before.apply_to_this_thread();
    }
    (result, placed)
}

/// Pins the calling thread to the CPU it runs on now, so that the simulation it starts and
/// drives shares it; the CPU, where pinning worked. Not for a thread that drives several
/// simulations at once.
pub fn stay_on_current_cpu() -> Option<usize> {
    current_cpu().filter(|cpu| pin_current_thread(*cpu).is_ok())
}

/// Pins the calling thread to `cpu` where given (a failure leaves it where it is).
pub fn move_to(cpu: Option<usize>) {
    if let Some(cpu) = cpu {
        let _ = pin_current_thread(cpu);
    }
}

/// Where an environment that prefetches runs: its simulation on the calling thread's CPU
/// (the thread is pinned there), its standby on the next one; `None` on a one-CPU machine,
/// where a standby would only compete with the episode.
pub fn prefetch_pair() -> Option<[Option<usize>; 2]> {
    let cores = cpu_count();
    if cores < 2 {
        return None;
    }
    let here = stay_on_current_cpu();
    Some([here, here.map(|cpu| (cpu + 1) % cores)])
}

/// The CPU of member `i` of a pool of `n` (see [`crate::exec::pool::Pool::new`]).
pub fn member_cpu(i: usize) -> usize {
    i % cpu_count()
}

/// The CPU of the standby simulation of member `i` (on `cpu`) of a vector of `n`
/// environments: one no member uses, where there is one (a member then moves between its two
/// CPUs as it takes a start over); else the member's own, so that every CPU keeps the same
/// share of the work. `None` on a one-CPU machine: no standby.
pub fn standby_cpu(i: usize, n: usize, cpu: Option<usize>) -> Option<Option<usize>> {
    let cores = cpu_count();
    match cores {
        0 | 1 => None,
        _ if n < cores => Some(Some((i + n) % cores)),
        _ => Some(cpu),
    }
}

/// The CPU time process `pid` has used so far, from `/proc/PID/schedstat`.
pub fn cpu_time_of(pid: u32) -> Option<std::time::Duration> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/schedstat")).ok()?;
    text.split_whitespace().next()?.parse().ok().map(std::time::Duration::from_nanos)
}
