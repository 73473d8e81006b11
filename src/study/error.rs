//! The study layer's one error type: the lower layers' errors as they are, what was being done
//! when one happened, and the study's own refusals (a sweep file, a run folder or a resumable
//! state that cannot be used, saying why and what is accepted).

use std::path::PathBuf;

use crate::agent::checkpoint::CheckpointError;
use crate::agent::external::ExternalError;
use crate::agent::policy::PolicyError;
use crate::agent::snapshot::SnapshotError;
use crate::atomic_file::WriteError;
use crate::backend::BackendError;
use crate::config::ConfigError;
use crate::env::EnvError;
use crate::interrupt::Interrupted;
use crate::metrics::MetricsError;
use crate::protocol::{ProtocolError, TestError};
use crate::scenario::generate::GenerateError;
use crate::sumo::headless::HeadlessError;

#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A stop was requested (SIGTERM, SIGUSR1, Ctrl-C); what was finished is written.
    #[error("{0}")]
    Interrupted(#[from] Interrupted),
    /// A sweep file, a run folder or an argument that cannot be used, and why.
    #[error("{0}")]
    Invalid(String),
    /// A resumed episode that did not play as it had: the simulation did not repeat itself.
    #[error("{0}")]
    NotRepeated(String),
    /// What was being done when `source` happened.
    #[error("{doing}: {source}")]
    While { doing: String, source: Box<StudyError> },
    /// A TOML file that does not parse as what it should hold.
    #[error("{}: {source}", path.display())]
    Toml { path: PathBuf, source: toml::de::Error },
    #[error("cannot write the settings as TOML: {0}")]
    TomlWrite(#[from] toml::ser::Error),
    #[error(transparent)]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Backend(#[from] BackendError),
    #[error(transparent)]
    Metrics(#[from] MetricsError),
    #[error(transparent)]
    Write(#[from] WriteError),
    #[error(transparent)]
    Protocol(#[from] ProtocolError),
    #[error(transparent)]
    Test(#[from] TestError),
    #[error(transparent)]
    Policy(#[from] PolicyError),
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    #[error(transparent)]
    Snapshot(#[from] SnapshotError),
    #[error(transparent)]
    External(#[from] ExternalError),
    #[error(transparent)]
    Generate(#[from] GenerateError),
    #[error(transparent)]
    Headless(#[from] HeadlessError),
    #[error(transparent)]
    Torch(#[from] tch::TchError),
}

/// `.doing(|| "what")` on a result: its error, saying what was being done.
pub trait Doing<T> {
    fn doing<S: Into<String>>(self, what: impl FnOnce() -> S) -> Result<T, StudyError>;
}

impl<T, E: Into<StudyError>> Doing<T> for Result<T, E> {
    fn doing<S: Into<String>>(self, what: impl FnOnce() -> S) -> Result<T, StudyError> {
        self.map_err(|e| StudyError::While { doing: what().into(), source: Box::new(e.into()) })
    }
}

/// Returns [`StudyError::Invalid`] with the formatted message unless `cond` holds.
macro_rules! ensure {
    ($cond:expr, $($message:tt)+) => {
        if !$cond {
            return Err($crate::study::StudyError::Invalid(format!($($message)+)));
        }
    };
}
pub(crate) use ensure;
