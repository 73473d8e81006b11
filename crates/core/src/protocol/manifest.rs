//! `manifest.toml` of a run folder: what made it — cosim, SUMO, TraCI API and libtorch (as the
//! caller names it: the Python package has none) versions, the git revision of the checkout,
//! and the command line.

use std::path::Path;

use serde::Serialize;

use crate::atomic_file::{WriteError, write_atomically};

#[derive(Debug, Serialize)]
struct Manifest {
    cosim_version: String,
    sumo_version: String,
    traci_api: i32,
    libtorch_version: String,
    git_revision: String,
    command_line: Vec<String>,
    written_at_unix_s: u64,
}

/// Writes `dir/manifest.toml`.
pub fn write(dir: &Path, libtorch_version: &str) -> Result<(), WriteError> {
    let git = std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .current_dir(std::env::current_dir().unwrap_or_else(|_| ".".into()))
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
        .unwrap_or_else(|| "unknown".into());
    let manifest = Manifest {
        cosim_version: env!("CARGO_PKG_VERSION").into(),
        sumo_version: crate::sumo::binary::sumo_version(),
        traci_api: crate::traci::client::SUPPORTED_API,
        libtorch_version: libtorch_version.into(),
        git_revision: git,
        command_line: std::env::args().collect(),
        written_at_unix_s: std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs()),
    };
    let text = toml::to_string(&manifest).expect("a manifest serialises");
    write_atomically(&dir.join("manifest.toml"), |w| w.write_all(text.as_bytes()))
}
