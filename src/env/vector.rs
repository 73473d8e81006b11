//! Vectors of environments: several [`JunctionEnv`]s, each on a thread of its own pinned to a
//! CPU beside its simulation ([`crate::pool::Pool`]), stepped at once (A2C and PPO). Where
//! the machine has two CPUs or more, each also has a standby simulation on its own CPU
//! ([`JunctionEnv::prefetch`]): stepped in step, one member's reset would otherwise hold up
//! every other member for as long as it takes.

use std::path::Path;

use super::JunctionEnv;
use crate::backend::{BackendError, BackendKind};
use crate::pool::Pool;
use crate::scenario::LoadedScenario;

impl JunctionEnv {
    /// `n` environments of `scenario` on threads of their own: with libsumo in worker
    /// processes (started from `program`, the cosim binary), with TraCI a SUMO process each.
    pub fn pool(scenario: &LoadedScenario, kind: BackendKind, n: usize, program: &Path) -> Result<Pool<JunctionEnv>, BackendError> {
        let (scenario, program) = (scenario.clone(), program.to_owned());
        let cores = crate::sumo::process::cpu_count();
        Pool::new(n, move |i, cpu| -> Result<JunctionEnv, BackendError> {
            let env = JunctionEnv::new(scenario.clone(), kind.open_apart(cpu, &program)?);
            // The standby on a CPU no member uses, where there is one (a member then moves
            // between its two CPUs as it takes a start over); else on the member's own, so
            // that every CPU keeps the same share of the work.
            let standby_cpu = if n < cores { Some((i + n) % cores) } else { cpu };
            Ok(if cores >= 2 { env.with_standby(kind.open_apart(standby_cpu, &program)?, [cpu, standby_cpu]) } else { env })
        })
    }
}
