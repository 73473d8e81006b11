//! `cosim eval`'s side of the study's test protocol ([`cosim_core::protocol`]): the policy it
//! names, played on the protocol's seeds.

use super::error::StudyError;
use std::path::Path;

use crate::agent::baseline::Baseline;
use crate::agent::policy::Policy;
use crate::backend::BackendKind;
use crate::scenario::LoadedScenario;
pub use cosim_core::protocol::{Evaluation, Protocol, ProtocolError, summary};
use cosim_core::protocol::{Setting, Tested};

/// Plays `protocol` with `policy` on `scenario` (backend `backend`, worker processes started
/// from `program`) and writes `out/episodes.parquet` and `out/manifest.toml`.
pub fn evaluate(
    scenario: LoadedScenario,
    policy: &mut Policy,
    protocol: &Protocol,
    backend: BackendKind,
    out: &Path,
    program: &Path,
) -> Result<Evaluation, StudyError> {
    let actions = scenario.scenario.actions.set.clone();
    let tested = Tested { name: policy.name().to_owned(), sumo_drives: policy.is_sumo_driver() };
    let setting =
        Setting { backend, out, program, libtorch_version: super::manifest::LIBTORCH_VERSION };
    let mut player = policy.playing(&actions, protocol.seed);
    Ok(cosim_core::protocol::evaluate(scenario, &tested, protocol, &setting, &mut player)?)
}

/// The policy `cosim eval` names: a baseline, or a checkpoint (with the agent settings of its
/// run folder; `greedy` for A2C and PPO to take their most likely action).
pub fn policy(
    baseline: Option<Baseline>,
    checkpoint: Option<&Path>,
    greedy: bool,
    scenario: &LoadedScenario,
) -> Result<Policy, StudyError> {
    Ok(match (checkpoint, baseline) {
        (Some(weights), _) => {
            let policy =
                Policy::trained(weights, &super::folder::agent_config_of(weights)?, scenario)?;
            if greedy { policy.greedy() } else { policy }
        }
        (None, Some(baseline)) => Policy::Baseline(baseline),
        (None, None) => {
            return Err(StudyError::Invalid(
                "name a policy (--policy) or a checkpoint (--checkpoint)".into(),
            ));
        }
    })
}
