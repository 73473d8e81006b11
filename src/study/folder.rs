//! A training run's folder and everything written to it:
//!
//! - `scenario.toml`: the resolved scenario, paths absolute, so the folder replays it;
//! - `config.toml`: the run and agent settings ([`TrainConfig`]);
//! - `manifest.toml`: versions, git revision, command line ([`super::manifest`]);
//! - `episodes.parquet` (phase `train`) and `monitor.csv` (the same, streamed line by line);
//! - `checkpoints/NAME.safetensors` with their sidecars;
//! - `state.safetensors` while the training is unfinished: everything it needs to resume
//!   exactly ([`crate::agent::snapshot`]).

use super::error::{Doing, StudyError};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::agent::{AgentConfig, Algo};
use crate::atomic_file::write_atomically;
use crate::backend::BackendKind;
use crate::metrics::{EpisodeRecord, read_episodes, write_episodes};
use crate::scenario::{LoadedScenario, Scenario};

/// How a run trains; written to `config.toml` with the agent's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    pub algo: Algo,
    pub episodes: u64,
    pub seed: u64,
    pub backend: BackendKind,
    /// Episodes between numbered checkpoints (`last` and `best` are kept up to date anyway).
    pub checkpoint_every: u64,
    /// Seconds of training between resumable states ([`RunFolder::state`]); a stop on request
    /// writes one whatever this says, so this bounds what a SIGKILL or a crash loses.
    #[serde(default = "default_state_every_s")]
    pub state_every_s: u64,
}

/// The default of [`RunConfig::state_every_s`]: a state a few minutes apart costs next to
/// nothing (writing the largest, stable-baselines 2's 100 000-transition replay buffer, takes
/// well under a second) and loses at most those minutes.
pub const STATE_EVERY_S: u64 = 120;

fn default_state_every_s() -> u64 {
    STATE_EVERY_S
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    pub run: RunConfig,
    pub agent: AgentConfig,
}

impl TrainConfig {
    /// A short hash of the configuration as written, for checkpoints' sidecars.
    pub fn hash(&self) -> String {
        let text = toml::to_string(self).unwrap_or_default();
        format!(
            "{:016x}",
            text.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ u64::from(b))
                .wrapping_mul(0x0100_0000_01b3))
        )
    }
}

/// The streaming episode log of a run folder.
pub const MONITOR: &str = "monitor.csv";

/// A run folder on disk.
#[derive(Debug, Clone)]
pub struct RunFolder {
    pub dir: PathBuf,
    /// When this process started writing to it (the monitor's `t_start`).
    started_unix: f64,
}

fn unix_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

impl RunFolder {
    /// A new run in `dir`: the resolved scenario, the configuration and the manifest are
    /// written, and an old monitor (of a run this one replaces) removed.
    pub fn create(
        dir: &Path,
        scenario: &LoadedScenario,
        config: &TrainConfig,
    ) -> Result<RunFolder, StudyError> {
        std::fs::create_dir_all(dir).doing(|| format!("creating {}", dir.display()))?;
        write_atomically(&dir.join("scenario.toml"), |w| {
            w.write_all(absolute_scenario(scenario)?.as_bytes())
        })?;
        let text = toml::to_string(config)?;
        write_atomically(&dir.join("config.toml"), |w| w.write_all(text.as_bytes()))?;
        super::manifest::write(dir)?;
        // What a run this one replaces left that would be taken as this one's.
        for stale in [dir.join(MONITOR), state_of(dir)] {
            let _ = std::fs::remove_file(stale);
        }
        Ok(RunFolder { dir: dir.to_owned(), started_unix: unix_now() })
    }

    /// An existing run folder: its configuration, its scenario and its episodes so far.
    pub fn open(
        dir: &Path,
    ) -> Result<(RunFolder, TrainConfig, LoadedScenario, Vec<EpisodeRecord>), StudyError> {
        let config = read_config(dir)?.ok_or_else(|| {
            StudyError::Invalid(format!(
                "{} is not a training run folder (no config.toml)",
                dir.display()
            ))
        })?;
        let scenario = Scenario::load(&dir.join("scenario.toml"), &[])?;
        let table = dir.join("episodes.parquet");
        let records = if table.is_file() { read_episodes(&table)? } else { Vec::new() };
        Ok((RunFolder { dir: dir.to_owned(), started_unix: unix_now() }, config, scenario, records))
    }

    /// The run's id in its tables: the folder's name.
    pub fn run_id(&self) -> String {
        self.dir.file_name().and_then(|n| n.to_str()).unwrap_or("run").to_owned()
    }

    /// The resumable training state ([`crate::agent::snapshot`]).
    pub fn state(&self) -> PathBuf {
        state_of(&self.dir)
    }

    pub fn checkpoint(&self, name: &str) -> PathBuf {
        checkpoint_of(&self.dir, name)
    }

    pub fn write_episodes(&self, records: &[EpisodeRecord]) -> Result<(), StudyError> {
        Ok(write_episodes(&self.dir.join("episodes.parquet"), records)?)
    }

    /// Appends the episode to `monitor.csv` (stable-baselines3's monitor format, plus the
    /// outcome), line by line, so that a crash loses nothing already finished.
    pub fn monitor(&self, r: &EpisodeRecord) -> Result<(), StudyError> {
        use std::io::Write as _;
        let path = self.dir.join(MONITOR);
        let new = !path.exists();
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .doing(|| format!("cannot append to {}", path.display()))?;
        if new {
            writeln!(
                file,
                "#{{\"t_start\": {:.3}, \"env_id\": \"cosim-{}\"}}",
                self.started_unix, r.scenario
            )?;
            writeln!(file, "r,l,t,outcome,episode,seed")?;
        }
        let t = unix_now() - self.started_unix;
        writeln!(
            file,
            "{},{},{t:.3},{},{},{}",
            r.summary.reward,
            r.summary.steps,
            r.outcome.as_str(),
            r.at.episode,
            r.at.seed
        )?;
        Ok(())
    }
}

/// The folder of a run of `algo` with `seed` on scenario `scenario` when none is named:
/// `results/<scenario>-<algo>-s<seed>`.
pub fn default_run_folder(scenario: &str, algo: crate::agent::Algo, seed: u64) -> PathBuf {
    PathBuf::from(format!("results/{scenario}-{}-s{seed}", algo.name()))
}

/// Where a run on a network no scenario uses keeps the scenario made for it.
pub fn generated_scenario_of(dir: &Path, scenario: &str) -> PathBuf {
    dir.join("generated").join(format!("{scenario}.toml"))
}

/// The weights of checkpoint `name` in the run folder `dir`.
pub fn checkpoint_of(dir: &Path, name: &str) -> PathBuf {
    dir.join("checkpoints").join(format!("{name}.safetensors"))
}

/// The resumable training state of the run folder `dir`.
pub fn state_of(dir: &Path) -> PathBuf {
    dir.join("state.safetensors")
}

/// The configuration of the run folder `dir`, if it is one.
pub fn read_config(dir: &Path) -> Result<Option<TrainConfig>, StudyError> {
    let path = dir.join("config.toml");
    if !path.is_file() {
        return Ok(None);
    }
    let text =
        std::fs::read_to_string(&path).doing(|| format!("cannot read {}", path.display()))?;
    Ok(Some(toml::from_str(&text).map_err(|source| StudyError::Toml { path, source })?))
}

/// The agent settings a checkpoint was trained with: those of its run folder
/// (`RUN/checkpoints/NAME.safetensors`), else the defaults.
pub fn agent_config_of(weights: &Path) -> Result<AgentConfig, StudyError> {
    let run = weights.parent().and_then(Path::parent);
    Ok(match run.map(read_config).transpose()?.flatten() {
        Some(config) => config.agent,
        None => AgentConfig::default(),
    })
}

/// The scenario as a file of its own, with absolute paths, so the run folder replays it.
pub(super) fn absolute_scenario(scenario: &LoadedScenario) -> std::io::Result<String> {
    let mut s = scenario.scenario.clone();
    let absolute = |p: &Path| std::fs::canonicalize(p);
    s.sumo.net = absolute(&s.sumo.net)?;
    s.sumo.routes = s.sumo.routes.iter().map(|p| absolute(p)).collect::<Result<_, _>>()?;
    s.sumo.additional = s.sumo.additional.iter().map(|p| absolute(p)).collect::<Result<_, _>>()?;
    toml::to_string(&s).map_err(std::io::Error::other)
}
