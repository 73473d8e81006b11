//! Finding SUMO's programs as sumolib does: `$SUMO_HOME/bin` first, then `PATH`; between the
//! two, the SUMO_HOME of the project's own set-up (baked in at build time).
//!
//! SUMO_HOME is read once, on first use: importing libsumo in the embedded Python rewrites
//! the process's SUMO_HOME to a data-only package without programs, so the embedded
//! interpreter latches it before it starts.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

#[derive(Debug, thiserror::Error)]
pub enum BinaryError {
    #[error(
        "cannot find the SUMO program `{name}`: looked in {searched}. Run the set-up \
         (`make setup`, which installs eclipse-sumo 1.28.0 into .venv/), or set SUMO_HOME to a \
         SUMO installation"
    )]
    NotFound { name: String, searched: String },
    #[error("cannot run {}: {source}", path.display())]
    Run { path: PathBuf, source: std::io::Error },
    #[error("{} --version printed no version line: {output:?}", path.display())]
    NoVersion { path: PathBuf, output: String },
}

/// The environment's SUMO_HOME as it was when cosim first looked.
pub fn sumo_home() -> Option<&'static Path> {
    static HOME: OnceLock<Option<PathBuf>> = OnceLock::new();
    HOME.get_or_init(|| std::env::var_os("SUMO_HOME").filter(|v| !v.is_empty()).map(PathBuf::from))
        .as_deref()
}

/// The path of SUMO's program `name` (`sumo`, `sumo-gui`, `netconvert`, ...).
pub fn find(name: &str) -> Result<PathBuf, BinaryError> {
    let mut searched = Vec::new();
    let baked = option_env!("COSIM_SUMO_HOME").map(Path::new);
    for home in [sumo_home(), baked].into_iter().flatten() {
        let candidate = home.join("bin").join(name);
        if is_executable(&candidate) {
            return Ok(candidate);
        }
        searched.push(format!("{}", home.join("bin").display()));
    }
    if let Some(path) = std::env::var_os("PATH") {
        for dir in std::env::split_paths(&path) {
            let candidate = dir.join(name);
            if is_executable(&candidate) {
                return Ok(candidate);
            }
        }
        searched.push("PATH".to_owned());
    }
    Err(BinaryError::NotFound { name: name.to_owned(), searched: searched.join(" and ") })
}

fn is_executable(path: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    path.metadata().is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

/// The version a SUMO program reports, e.g. `1.28.0` from "Eclipse SUMO sumo 1.28.0".
pub fn version(path: &Path) -> Result<String, BinaryError> {
    let output = Command::new(path)
        .arg("--version")
        .output()
        .map_err(|source| BinaryError::Run { path: path.to_owned(), source })?;
    let text = String::from_utf8_lossy(&output.stdout).into_owned();
    text.lines()
        .find_map(|line| line.strip_prefix("Eclipse SUMO "))
        .and_then(|rest| rest.split_whitespace().nth(1))
        .map(str::to_owned)
        .ok_or(BinaryError::NoVersion { path: path.to_owned(), output: text })
}

/// The version of the `sumo` program cosim runs, for tables and manifests ("unknown" where it
/// cannot be found or read), asked once.
pub fn sumo_version() -> String {
    static VERSION: OnceLock<String> = OnceLock::new();
    VERSION
        .get_or_init(|| find("sumo").and_then(|p| version(&p)).unwrap_or_else(|_| "unknown".into()))
        .clone()
}
