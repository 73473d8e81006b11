//! The pool of saved traffic states that episodes start from (`traffic.start = "pool"`).
//!
//! Each state is one warm-up start's traffic, saved: the scenario loaded with a pool seed of
//! its own and run for `traffic.warmup_s`, then saved, before any ego exists. Independent
//! loads, not snapshots of one long run: the shipped junctions' traffic is still filling the
//! network after 30 s (18.5 vehicles on average at the intersection, against about 48 once
//! settled), so states taken from a long run would be busier than the warm-up starts they
//! replace; a load per state keeps the distribution the same, and neighbours independent.
//!
//! An episode then starts from state [`state_index`] of the pool, loaded with the episode's own
//! SUMO seed: the traffic from there on follows that seed (tests/it/backends.rs). Training seeds
//! take the first half of the pool and test seeds the second ([`super::seeds`]), so the two
//! never share a state.
//!
//! A pool lives in a cache folder named by a digest of everything that defines it (the files
//! SUMO reads, the SUMO version, the keys that shape the traffic, its size and seed); a changed
//! input names a new folder. It is built in a temporary folder beside it and renamed into place
//! once whole, with a manifest of every state's size and digest; a pool whose files do not
//! match their manifest is rebuilt, never used.

use std::collections::HashMap;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use serde::{Deserialize, Serialize};

use super::{episode_args, seeds, sumo_seed};
use crate::atomic_file::{WriteError, write_atomically};
use crate::backend::{Backend, BackendError};
use crate::scenario::LoadedScenario;
use crate::sumo::SumoArgs;
use crate::sumo::args::Inputs;
use crate::sumo::binary::sumo_version;

/// The layout of a pool's folder; a new layout names new folders.
const FORMAT: u32 = 1;
/// The manifest, written last.
const MANIFEST: &str = "pool.toml";
/// Pool seeds sit far above every training and test seed.
const POOL_SEEDS_FROM: u64 = 1 << 62;

#[derive(Debug, thiserror::Error)]
pub enum PoolError {
    #[error("cannot read {}, an input of the state pool: {source}", path.display())]
    Input { path: PathBuf, source: io::Error },
    #[error("the state pool in {}: {step}: {source}", folder.display())]
    Folder { folder: PathBuf, step: &'static str, source: io::Error },
    #[error("building the state pool: {0}")]
    Backend(#[from] BackendError),
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// A whole pool on disk.
#[derive(Debug)]
pub struct StatePool {
    folder: PathBuf,
    size: u32,
}

#[derive(Debug, Serialize, Deserialize, PartialEq)]
struct Manifest {
    format: u32,
    scenario: String,
    key: String,
    sumo_version: String,
    /// Simulated seconds each state was saved at.
    saved_at_s: f64,
    states: Vec<StateFile>,
}

#[derive(Debug, Serialize, Deserialize, PartialEq)]
struct StateFile {
    name: String,
    bytes: u64,
    blake3: String,
}

/// The index of the state that episode `seed` starts from, in a pool of `size`: training seeds
/// count through the first half, test seeds through the second (consecutive seeds take
/// consecutive states, so a test trial of up to `size / 2` episodes uses each state once).
pub fn state_index(seed: u64, size: u32) -> u32 {
    let half = u64::from(size / 2).max(1);
    if seeds::is_test_seed(seed) {
        (half + (seed - seeds::TEST_SEEDS_FROM) % half) as u32
    } else {
        (seed % half) as u32
    }
}

/// The SUMO seed of the pool's state `index`.
fn state_sumo_seed(pool_seed: u64, index: u32) -> u64 {
    sumo_seed(POOL_SEEDS_FROM + pool_seed.wrapping_mul(1 << 32) + u64::from(index))
}

/// Where pools are kept: `$COSIM_CACHE_DIR/pools`, else `$XDG_CACHE_HOME/cosim/pools`, else
/// `~/.cache/cosim/pools` (the system's temporary folder without a home).
pub fn cache_root() -> PathBuf {
    let var = |name| std::env::var_os(name).filter(|v| !v.is_empty()).map(PathBuf::from);
    let base = var("COSIM_CACHE_DIR")
        .or_else(|| var("XDG_CACHE_HOME").map(|d| d.join("cosim")))
        .or_else(|| var("HOME").map(|d| d.join(".cache").join("cosim")))
        .unwrap_or_else(|| std::env::temp_dir().join("cosim-cache"));
    let base = std::path::absolute(&base).unwrap_or(base);
    base.join("pools")
}

/// The files SUMO reads for the scenario's traffic.
fn input_files(scenario: &LoadedScenario) -> Vec<&Path> {
    let s = &scenario.scenario.sumo;
    let mut files = vec![s.net.as_path()];
    files.extend(s.routes.iter().map(PathBuf::as_path));
    files.extend(scenario.sumo_additional.iter().map(PathBuf::as_path));
    files
}

/// What defines a pool, without reading a file: its inputs' paths and the keys that shape it.
fn identity(scenario: &LoadedScenario) -> String {
    let s = &scenario.scenario;
    let t = &s.traffic;
    format!(
        "format {FORMAT}; files {:?}; step {}; extra {:?}; density {}; warmup {}; size {}; seed {}",
        input_files(scenario),
        s.sumo.step_length_s,
        s.sumo.extra_args,
        t.density,
        t.warmup_s,
        t.pool_size,
        t.pool_seed,
    )
}

/// The digest of everything that defines the pool: [`identity`], the inputs' contents and the
/// SUMO version.
fn key(scenario: &LoadedScenario) -> Result<String, PoolError> {
    let mut hasher = blake3::Hasher::new();
    hasher.update(identity(scenario).as_bytes());
    hasher.update(sumo_version().as_bytes());
    for path in input_files(scenario) {
        let bytes = std::fs::read(path)
            .map_err(|source| PoolError::Input { path: path.to_owned(), source })?;
        hasher.update(&(bytes.len() as u64).to_le_bytes());
        hasher.update(&bytes);
    }
    Ok(hasher.finalize().to_hex()[..32].to_owned())
}

/// The folder of the scenario's pool under `root`.
pub fn folder_of(scenario: &LoadedScenario, root: &Path) -> Result<PathBuf, PoolError> {
    Ok(root.join(format!("{}-{}", scenario.scenario.name, key(scenario)?)))
}

fn state_name(index: u32) -> String {
    format!("{index:05}.xml")
}

fn digest_of(path: &Path) -> io::Result<(u64, String)> {
    let bytes = std::fs::read(path)?;
    Ok((bytes.len() as u64, blake3::hash(&bytes).to_hex().to_string()))
}

impl StatePool {
    /// The pool in `folder` if it is whole: its manifest is the scenario's and every state
    /// file has the size and digest the manifest gives. `None` for a missing or damaged pool.
    pub fn open(scenario: &LoadedScenario, folder: &Path) -> Option<StatePool> {
        let size = scenario.scenario.traffic.pool_size;
        if !folder.exists() {
            return None;
        }
        let manifest: Option<Manifest> = std::fs::read_to_string(folder.join(MANIFEST))
            .ok()
            .and_then(|text| toml::from_str(&text).ok());
        let key = folder.file_name()?.to_str()?.rsplit('-').next()?.to_owned();
        let whole = manifest.is_some_and(|m| {
            m.format == FORMAT
                && m.key == key
                && m.states.len() == size as usize
                && m.states.iter().enumerate().all(|(i, f)| {
                    f.name == state_name(i as u32)
                        && digest_of(&folder.join(&f.name))
                            .is_ok_and(|(bytes, digest)| bytes == f.bytes && digest == f.blake3)
                })
        });
        if !whole {
            tracing::warn!("the state pool in {} is damaged or partial", folder.display());
        }
        whole.then(|| StatePool { folder: folder.to_owned(), size })
    }

    /// Builds the scenario's pool into `folder` on `backend` (replacing a damaged one there),
    /// reporting each state saved to `progress`.
    pub fn build(
        backend: &mut dyn Backend,
        scenario: &LoadedScenario,
        folder: &Path,
        progress: &mut dyn FnMut(u32),
    ) -> Result<StatePool, PoolError> {
        let fail =
            |step| move |source| PoolError::Folder { folder: folder.to_owned(), step, source };
        let parent = folder.parent().unwrap_or(Path::new("."));
        std::fs::create_dir_all(parent).map_err(fail("cannot create its parent folder"))?;
        let building = tempfile::Builder::new()
            .prefix(".building-")
            .tempdir_in(parent)
            .map_err(fail("cannot create a temporary folder beside it"))?;
        let t = &scenario.scenario.traffic;
        let mut states = Vec::with_capacity(t.pool_size as usize);
        for index in 0..t.pool_size {
            backend.load(&episode_args(scenario, state_sumo_seed(t.pool_seed, index)))?;
            backend.step(t.warmup_s)?;
            let name = state_name(index);
            let path = building.path().join(&name);
            backend.save_state(&path)?;
            let (bytes, blake3) = digest_of(&path).map_err(fail("cannot read a saved state"))?;
            states.push(StateFile { name, bytes, blake3 });
            progress(index + 1);
        }
        let manifest = Manifest {
            format: FORMAT,
            scenario: scenario.scenario.name.clone(),
            key: key(scenario)?,
            sumo_version: sumo_version(),
            saved_at_s: t.warmup_s,
            states,
        };
        let text = toml::to_string(&manifest).expect("a manifest serialises");
        write_atomically(&building.path().join(MANIFEST), |w| w.write_all(text.as_bytes()))?;
        Self::place(building, scenario, folder)
    }

    /// Renames the whole pool built in `building` to `folder`; a pool another process placed
    /// there meanwhile is kept if whole, a damaged one is removed first.
    fn place(
        building: tempfile::TempDir,
        scenario: &LoadedScenario,
        folder: &Path,
    ) -> Result<StatePool, PoolError> {
        let fail =
            |step| move |source| PoolError::Folder { folder: folder.to_owned(), step, source };
        if folder.exists() {
            if let Some(pool) = Self::open(scenario, folder) {
                return Ok(pool);
            }
            std::fs::remove_dir_all(folder).map_err(fail("cannot remove the damaged pool"))?;
        }
        let built = building.keep();
        if let Err(e) = std::fs::rename(&built, folder) {
            let _ = std::fs::remove_dir_all(&built);
            return Self::open(scenario, folder)
                .ok_or(e)
                .map_err(fail("cannot rename it into place"));
        }
        Ok(StatePool { folder: folder.to_owned(), size: scenario.scenario.traffic.pool_size })
    }

    pub fn folder(&self) -> &Path {
        &self.folder
    }

    pub fn size(&self) -> u32 {
        self.size
    }

    /// The saved state episode `seed` starts from.
    pub fn state_of(&self, seed: u64) -> PathBuf {
        self.folder.join(state_name(state_index(seed, self.size)))
    }
}

/// The pools this process has opened or built, by [`identity`].
fn opened() -> &'static Mutex<HashMap<String, Arc<StatePool>>> {
    static OPENED: std::sync::OnceLock<Mutex<HashMap<String, Arc<StatePool>>>> =
        std::sync::OnceLock::new();
    OPENED.get_or_init(Default::default)
}

/// The scenario's pool in the cache ([`cache_root`]): opened once per process, built on
/// `backend` where it is missing or damaged (one build at a time in a process).
pub fn pool_of(
    backend: &mut dyn Backend,
    scenario: &LoadedScenario,
) -> Result<Arc<StatePool>, PoolError> {
    let mut opened = opened().lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let identity = identity(scenario);
    if let Some(pool) = opened.get(&identity) {
        return Ok(pool.clone());
    }
    let folder = folder_of(scenario, &cache_root())?;
    let pool = match StatePool::open(scenario, &folder) {
        Some(pool) => pool,
        None => {
            let size = scenario.scenario.traffic.pool_size;
            tracing::info!(
                "building the state pool of {} ({size} states) in {}",
                scenario.scenario.name,
                folder.display()
            );
            let bar = crate::progress::Progress::new(
                u64::from(size),
                "state pool",
                "states",
                "{msg} [{bar:30}] {pos}/{len} states, eta {eta}",
            );
            bar.set_message(format!("state pool of {}", scenario.scenario.name));
            let pool = StatePool::build(backend, scenario, &folder, &mut |n| {
                bar.set_position(u64::from(n))
            })?;
            bar.finish_and_clear();
            pool
        }
    };
    let pool = Arc::new(pool);
    opened.insert(identity, pool.clone());
    Ok(pool)
}

/// The SUMO command line of an episode started from `state`: the episode's, without the demand
/// files (the state carries the routes and flows) and with the state to load, unvalidated
/// (where SUMO_HOME holds SUMO's schemas it would check the state against them at every
/// start, which made pool starts four times slower than warm-up starts; the state is SUMO's
/// own, checked against the pool's manifest).
pub fn start_args(scenario: &LoadedScenario, sumo_seed: u64, state: &Path) -> SumoArgs {
    let mut args = episode_args(scenario, sumo_seed);
    if let Inputs::Files { routes, .. } = &mut args.inputs {
        routes.clear();
    }
    args.with([
        "--load-state".to_owned(),
        state.to_string_lossy().into_owned(),
        "--xml-validation".to_owned(),
        "never".to_owned(),
    ])
}
