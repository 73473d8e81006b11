//! Finding scenario files: every `*.toml` of a folder that is a scenario (has a `[sumo]`
//! table), and the one of them whose network is a given file.

use std::path::{Path, PathBuf};

use super::Scenario;

#[derive(Debug, thiserror::Error)]
pub enum DiscoverError {
    #[error("no scenario folder {} here ({source}); pass scenario files as arguments", dir.display())]
    NoFolder { dir: PathBuf, source: std::io::Error },
    #[error("--net {}: no such file", net.display())]
    NoNet { net: PathBuf },
    #[error(
        "no scenario in {} uses the network {}. The scenarios there: {known}. Make one with \
         `cosim scenario new --net {}`",
        dir.display(), net.display(), net.display()
    )]
    NoScenarioForNet { dir: PathBuf, net: PathBuf, known: String },
}

/// Every scenario file in `dir`, sorted.
pub fn scenario_files(dir: &Path) -> Result<Vec<PathBuf>, DiscoverError> {
    let entries = std::fs::read_dir(dir)
        .map_err(|source| DiscoverError::NoFolder { dir: dir.to_owned(), source })?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .filter(|p| {
            std::fs::read_to_string(p)
                .ok()
                .and_then(|t| t.parse::<toml::Table>().ok())
                .is_some_and(|t| t.contains_key("sumo"))
        })
        .collect();
    files.sort();
    Ok(files)
}

/// The scenario file in `dir` whose network is `net`.
pub fn scenario_for_net(dir: &Path, net: &Path) -> Result<PathBuf, DiscoverError> {
    let wanted =
        std::fs::canonicalize(net).map_err(|_| DiscoverError::NoNet { net: net.to_owned() })?;
    let mut known = Vec::new();
    for path in scenario_files(dir)? {
        let Ok(loaded) = Scenario::load(&path, &[]) else { continue };
        if std::fs::canonicalize(&loaded.scenario.sumo.net).is_ok_and(|of| of == wanted) {
            return Ok(path);
        }
        known.push(format!("{} (net {})", path.display(), loaded.scenario.sumo.net.display()));
    }
    let known = if known.is_empty() { "none".into() } else { known.join("; ") };
    Err(DiscoverError::NoScenarioForNet { dir: dir.to_owned(), net: net.to_owned(), known })
}
