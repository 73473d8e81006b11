//! A whole job of the protocol, as one call: train a learner on a scenario, then test the
//! checkpoint the study tested for it (`best` for rl-agents' learners, the final network for
//! stable-baselines 2's), `cosim run` and every sweep cell.

use super::error::{StudyError, ensure};
use std::path::{Path, PathBuf};

use super::eval::{Evaluation, Protocol, evaluate};
use super::folder::{RunConfig, TrainConfig};
use super::train::Trainer;
use crate::agent::policy::Policy;
use crate::agent::{AgentConfig, Algo, TestedCheckpoint};
use crate::backend::BackendKind;
use crate::config::{Override, split_agent, with_overrides};
use crate::scenario::{LoadedScenario, Scenario};

/// What to train, how, and how to test it.
#[derive(Debug, Clone)]
pub struct Job {
    pub scenario: PathBuf,
    pub algo: Algo,
    pub episodes: u64,
    pub seed: u64,
    pub backend: BackendKind,
    /// Episodes between numbered checkpoints.
    pub checkpoint_every: u64,
    /// Seconds of training between resumable states.
    pub state_every_s: u64,
    /// Scenario keys (`traffic.density=1.5`) and agent keys (`agent.dqn.gamma=0.9`).
    pub overrides: Vec<Override>,
    /// Scenario keys applied on top for the test only (the study tested some networks trained
    /// on shuffled rows with sorted ones).
    pub test_overrides: Vec<Override>,
    /// The checkpoint tested; `None`: the one the study tested for the algorithm.
    pub checkpoint: Option<TestedCheckpoint>,
    pub protocol: Protocol,
    /// The run folder; the test goes to its `test/`.
    pub out: PathBuf,
}

/// The numbered checkpoints of a job's training (`cosim run`, a sweep cell): one every fifth
/// of its episodes.
pub fn checkpoint_every(episodes: u64) -> u64 {
    episodes.div_ceil(5).max(1)
}

/// The study's agent settings with `agent.…` overrides applied (unknown keys refused).
pub fn agent_config(overrides: &[Override]) -> Result<AgentConfig, StudyError> {
    let (agent, _) = split_agent(overrides);
    Ok(with_overrides(&AgentConfig::default(), &agent, "the agent settings")?)
}

/// The settings of a new training run of `algo`: the scenario with its overrides applied,
/// and the run and agent configuration.
fn new_run(
    scenario: &Path,
    run: RunConfig,
    overrides: &[Override],
) -> Result<(LoadedScenario, TrainConfig), StudyError> {
    ensure!(
        run.episodes > 0,
        "{} training episodes: a training run needs at least one",
        run.episodes
    );
    let (_, scenario_overrides) = split_agent(overrides);
    let scenario = Scenario::load(scenario, &scenario_overrides)?;
    Ok((scenario, TrainConfig { run, agent: agent_config(overrides)? }))
}

/// A new training run of `algo` in `out`, scenario and agent overrides applied.
pub fn new_trainer(
    scenario: &Path,
    run: RunConfig,
    overrides: &[Override],
    out: &Path,
    program: &Path,
) -> Result<Trainer, StudyError> {
    let (scenario, config) = new_run(scenario, run, overrides)?;
    Trainer::create(scenario, config, out, program)
}

/// What a job left: the checkpoint it tested and the test's episodes.
pub struct Done {
    pub tested: PathBuf,
    pub test: Evaluation,
}

/// Trains the job's learner, then tests its checkpoint (`best`, or the last where none
/// qualified as best; or `last`) with the job's protocol on the same scenario, with the test's
/// own overrides on top.
pub fn train_and_test(job: &Job, program: &Path) -> Result<Done, StudyError> {
    let run = RunConfig {
        algo: job.algo,
        episodes: job.episodes,
        seed: job.seed,
        backend: job.backend,
        checkpoint_every: job.checkpoint_every,
        state_every_s: job.state_every_s,
    };
    let (scenario, config) = new_run(&job.scenario, run, &job.overrides)?;
    let mut trainer =
        Trainer::create_or_resume(scenario.clone(), config.clone(), &job.out, program)?;
    trainer.run()?;
    // A training stopped on request is not tested (its cell is not done).
    crate::interrupt::check()?;
    let chosen = job.checkpoint.unwrap_or(job.algo.tested_checkpoint());
    let wanted = trainer.checkpoint_path(chosen.name());
    let tested = if wanted.is_file() { wanted } else { trainer.checkpoint_path("last") };
    drop(trainer);
    // The trained network, on the scenario it was trained on (and the test's overrides).
    let scenario = if job.test_overrides.is_empty() {
        scenario
    } else {
        let (_, trained_with) = split_agent(&job.overrides);
        let both = [trained_with, job.test_overrides.clone()].concat();
        Scenario::load(&job.scenario, &both)?
    };
    write_test_setting(&job.out.join("test"), &scenario, &tested, &job.test_overrides)?;
    let mut policy = Policy::trained(&tested, &config.agent, &scenario)?;
    let test = evaluate(
        scenario,
        &mut policy,
        &job.protocol,
        job.backend,
        &job.out.join("test"),
        program,
    )?;
    crate::interrupt::check()?;
    Ok(Done { tested, test })
}

/// `test/tested.toml`: which checkpoint the test played, with which test-only overrides, and
/// the scenario it played on (`test/scenario.toml`, paths absolute).
fn write_test_setting(
    dir: &Path,
    scenario: &LoadedScenario,
    tested: &Path,
    test_overrides: &[Override],
) -> Result<(), StudyError> {
    use crate::atomic_file::write_atomically;
    std::fs::create_dir_all(dir)?;
    let mut setting = toml::Table::new();
    setting.insert("checkpoint".into(), tested.display().to_string().into());
    let overrides: Vec<toml::Value> = test_overrides.iter().map(|o| o.to_string().into()).collect();
    setting.insert("test_overrides".into(), overrides.into());
    let text = toml::to_string(&setting)?;
    write_atomically(&dir.join("tested.toml"), |w| w.write_all(text.as_bytes()))?;
    let text = super::folder::absolute_scenario(scenario)?;
    write_atomically(&dir.join("scenario.toml"), |w| w.write_all(text.as_bytes()))?;
    Ok(())
}
