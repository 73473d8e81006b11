//! Checkpoints: the network's weights as `.safetensors` with a TOML sidecar beside it
//! (`NAME.safetensors` + `NAME.toml`) that says what they are, so that a checkpoint of
//! another algorithm or shape is refused with a clear message instead of misloaded.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::atomic_file::{write_atomically, write_via_scratch};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckpointMeta {
    /// `dqn`, `attn-dqn`, `multiq-dqn`, `a2c` or `ppo`.
    pub algo: String,
    pub rows: i64,
    pub features: i64,
    pub actions: i64,
    pub scenario: String,
    pub episodes: u64,
    pub env_steps: u64,
    pub seed: u64,
    /// A hash of the resolved configuration the run was trained with.
    pub config_hash: String,
    pub cosim_version: String,
}

#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("cannot read the checkpoint's sidecar {}: {source}", path.display())]
    ReadMeta { path: PathBuf, source: std::io::Error },
    #[error("{}: not a cosim checkpoint sidecar: {message}", path.display())]
    BadMeta { path: PathBuf, message: String },
    #[error(
        "{} is a checkpoint of {found}, not of {expected}: train or pass a checkpoint of the \
         same algorithm and observation/action shape",
        path.display()
    )]
    Mismatch { path: PathBuf, found: String, expected: String },
    #[error("cannot read the weights {}: {source}", path.display())]
    Weights { path: PathBuf, source: tch::TchError },
    #[error("cannot save the weights {}: {source}", path.display())]
    SaveWeights { path: PathBuf, source: tch::TchError },
    #[error(transparent)]
    Write(#[from] crate::atomic_file::WriteError),
}

/// The sidecar of a weights file: `x.safetensors` → `x.toml`.
pub fn sidecar(weights: &Path) -> PathBuf {
    weights.with_extension("toml")
}

/// Saves `vs` to `weights` and `meta` beside it, each written whole or not at all.
pub fn save(
    vs: &tch::nn::VarStore,
    weights: &Path,
    meta: &CheckpointMeta,
) -> Result<(), CheckpointError> {
    // tch picks the format by extension: the scratch file's name ends in .safetensors too.
    write_via_scratch(weights, "safetensors", |scratch| {
        vs.save(scratch)
            .map_err(|source| CheckpointError::SaveWeights { path: weights.to_owned(), source })
    })?;
    let text = toml::to_string(meta).expect("a checkpoint sidecar serialises");
    write_atomically(&sidecar(weights), |w| w.write_all(text.as_bytes()))?;
    Ok(())
}

/// Reads the sidecar of `weights`.
pub fn read_meta(weights: &Path) -> Result<CheckpointMeta, CheckpointError> {
    let path = sidecar(weights);
    let text = std::fs::read_to_string(&path)
        .map_err(|source| CheckpointError::ReadMeta { path: path.clone(), source })?;
    toml::from_str(&text).map_err(|e| CheckpointError::BadMeta { path, message: e.to_string() })
}

/// Refuses `meta` unless it is of `algo` with these shapes.
pub fn check(
    weights: &Path,
    meta: &CheckpointMeta,
    algo: &str,
    rows: i64,
    features: i64,
    actions: i64,
) -> Result<(), CheckpointError> {
    let describe =
        |a: &str, r: i64, f: i64, n: i64| format!("{a} on {r}×{f} observations with {n} actions");
    if (meta.algo.as_str(), meta.rows, meta.features, meta.actions)
        != (algo, rows, features, actions)
    {
        return Err(CheckpointError::Mismatch {
            path: weights.to_owned(),
            found: describe(&meta.algo, meta.rows, meta.features, meta.actions),
            expected: describe(algo, rows, features, actions),
        });
    }
    Ok(())
}
