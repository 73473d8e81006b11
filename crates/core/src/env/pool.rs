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
//! SUMO seed: the traffic from there on follows that seed (tests/it/pool.rs). Training seeds
//! take the first half of the pool and test seeds the second ([`super::seeds`]), so the two
//! never share a state.
//!
//! A pool lives in a cache folder named by a digest of everything that defines its states (the
//! files SUMO reads, the SUMO version, the keys that shape the traffic, the pool seed); a
//! changed input names a new folder. States are built as episodes first need them (or ahead,
//! by `cosim pool build`), on the backend at hand: a state's first start costs a save and a load
//! more than a warm-up start, and every later one a load alone. Each state is sealed: its
//! file ends with a comment holding the digest of what precedes it, and is written whole or not
//! at all ([`write_atomically`]); a state whose seal does not match is built again, never used.

use std::collections::{HashMap, HashSet};
use std::io;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use serde::Serialize;

use super::{episode_args, seeds, sumo_seed};
use crate::atomic_file::{WriteError, write_atomically};
use crate::backend::{Backend, BackendError};
use crate::scenario::LoadedScenario;
use crate::sumo::SumoArgs;
use crate::sumo::args::Inputs;
use crate::sumo::binary::sumo_version;

/// The layout of a pool's folder; a new layout names new folders.
const FORMAT: u32 = 2;
/// What a pool's folder holds, for the person who looks (nothing reads it back).
const MANIFEST: &str = "pool.toml";
/// Pool seeds sit far above every training and test seed.
const POOL_SEEDS_FROM: u64 = 1 << 62;
/// The start of a state's last line, its seal; the digest and [`SEAL_END`] follow.
const SEAL: &[u8] = b"<!-- cosim state, blake3 ";
const SEAL_END: &[u8] = b" -->\n";

#[derive(Debug, thiserror::Error)]
pub enum PoolError {
    #[error("cannot read {}, an input of the state pool: {source}", path.display())]
    Input { path: PathBuf, source: io::Error },
    #[error("the state pool in {}: {step}: {source}", folder.display())]
    Folder { folder: PathBuf, step: &'static str, source: io::Error },
    #[error("building a state of the pool: {0}")]
    Backend(#[from] BackendError),
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// A scenario's pool in its folder, whose states are built as they are first needed.
#[derive(Debug)]
pub struct StatePool {
    folder: PathBuf,
    /// The states this process has found sealed or built.
    ready: Mutex<HashSet<u32>>,
}

/// What the folder's [`MANIFEST`] says.
#[derive(Debug, Serialize)]
struct Manifest<'a> {
    format: u32,
    scenario: &'a str,
    sumo_version: String,
    /// Simulated seconds each state is saved at.
    saved_at_s: f64,
    pool_seed: u64,
}

/// How many states [`StatePool::fill`] found sealed, and built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Filled {
    pub found: u32,
    pub built: u32,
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

/// What defines a pool's states, without reading a file: its inputs' paths and the keys that
/// shape the traffic (not the pool's size: state `i` is the same in a pool of any size).
fn identity(scenario: &LoadedScenario) -> String {
    let s = &scenario.scenario;
    let t = &s.traffic;
    format!(
        "format {FORMAT}; files {:?}; step {}; extra {:?}; density {}; warmup {}; seed {}",
        input_files(scenario),
        s.sumo.step_length_s,
        s.sumo.extra_args,
        t.density,
        t.warmup_s,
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

/// `state` with its seal appended.
fn sealed(mut state: Vec<u8>) -> Vec<u8> {
    let digest = blake3::hash(&state).to_hex();
    state.extend_from_slice(SEAL);
    state.extend_from_slice(digest.as_bytes());
    state.extend_from_slice(SEAL_END);
    state
}

/// Whether the file at `path` is a whole state: what precedes its seal has the seal's digest.
fn is_sealed(path: &Path) -> bool {
    let Ok(bytes) = std::fs::read(path) else {
        return false;
    };
    let hex_len = 2 * blake3::OUT_LEN;
    let seal_len = SEAL.len() + hex_len + SEAL_END.len();
    let Some(start) = bytes.len().checked_sub(seal_len) else {
        return false;
    };
    let (state, seal) = bytes.split_at(start);
    let digest = &seal[SEAL.len()..SEAL.len() + hex_len];
    seal.starts_with(SEAL)
        && seal.ends_with(SEAL_END)
        && blake3::hash(state).to_hex().as_bytes() == digest
}

impl StatePool {
    /// The pool in `folder` (nothing is read or built yet).
    pub fn new(folder: PathBuf) -> StatePool {
        StatePool { folder, ready: Mutex::default() }
    }

    pub fn folder(&self) -> &Path {
        &self.folder
    }

    /// The saved state episode `seed` starts from, built on `backend` first if it is missing
    /// or damaged.
    pub fn state_of(
        &self,
        backend: &mut dyn Backend,
        scenario: &LoadedScenario,
        seed: u64,
    ) -> Result<PathBuf, PoolError> {
        let index = state_index(seed, scenario.scenario.traffic.pool_size);
        self.state(backend, scenario, index).map(|(path, _)| path)
    }

    fn ready(&self) -> MutexGuard<'_, HashSet<u32>> {
        self.ready.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// State `index`, and whether it was built now (on `backend`) rather than found sealed.
    fn state(
        &self,
        backend: &mut dyn Backend,
        scenario: &LoadedScenario,
        index: u32,
    ) -> Result<(PathBuf, bool), PoolError> {
        let path = self.folder.join(state_name(index));
        if self.ready().contains(&index) {
            return Ok((path, false));
        }
        let built = !is_sealed(&path);
        if built {
            if path.exists() {
                tracing::warn!("{} is damaged: building it again", path.display());
            }
            self.build(backend, scenario, index, &path)?;
        }
        self.ready().insert(index);
        Ok((path, built))
    }

    /// Saves state `index` to `path` (sealed, whole or not at all).
    fn build(
        &self,
        backend: &mut dyn Backend,
        scenario: &LoadedScenario,
        index: u32,
        path: &Path,
    ) -> Result<(), PoolError> {
        let folder = &self.folder;
        let fail =
            |step| move |source| PoolError::Folder { folder: folder.to_owned(), step, source };
        if !folder.join(MANIFEST).exists() {
            self.describe(scenario)?;
        }
        let t = &scenario.scenario.traffic;
        backend.load(&episode_args(scenario, state_sumo_seed(t.pool_seed, index)))?;
        backend.step(t.warmup_s)?;
        // SUMO saves to a scratch folder of its own (as `write_via_scratch` has libraries do,
        // so that nothing is left in the pool if it stops midway); the state is then sealed.
        let scratch = tempfile::tempdir()
            .map_err(fail("cannot create a scratch folder in the system's temporary folder"))?;
        let saving = scratch.path().join("state.xml");
        backend.save_state(&saving)?;
        let state = std::fs::read(&saving).map_err(fail("cannot read a state SUMO saved"))?;
        write_atomically(path, |w| w.write_all(&sealed(state)))?;
        Ok(())
    }

    /// Creates the folder and writes its manifest.
    fn describe(&self, scenario: &LoadedScenario) -> Result<(), PoolError> {
        let folder = &self.folder;
        std::fs::create_dir_all(folder).map_err(|source| PoolError::Folder {
            folder: folder.to_owned(),
            step: "cannot create it",
            source,
        })?;
        let manifest = Manifest {
            format: FORMAT,
            scenario: &scenario.scenario.name,
            sumo_version: sumo_version(),
            saved_at_s: scenario.scenario.traffic.warmup_s,
            pool_seed: scenario.scenario.traffic.pool_seed,
        };
        let text = toml::to_string(&manifest).expect("a manifest serialises");
        write_atomically(&folder.join(MANIFEST), |w| w.write_all(text.as_bytes()))?;
        Ok(())
    }

    /// Makes every state of the pool's `traffic.pool_size` whole, building on `backend` those
    /// that are missing or damaged; reports each state done to `progress`.
    pub fn fill(
        &self,
        backend: &mut dyn Backend,
        scenario: &LoadedScenario,
        progress: &mut dyn FnMut(u32),
    ) -> Result<Filled, PoolError> {
        let mut filled = Filled { found: 0, built: 0 };
        for index in 0..scenario.scenario.traffic.pool_size {
            match self.state(backend, scenario, index)? {
                (_, true) => filled.built += 1,
                (_, false) => filled.found += 1,
            }
            progress(index + 1);
        }
        Ok(filled)
    }
}

/// The pools this process has used, by [`identity`] and cache root.
fn opened() -> &'static Mutex<HashMap<String, Arc<StatePool>>> {
    static OPENED: std::sync::OnceLock<Mutex<HashMap<String, Arc<StatePool>>>> =
        std::sync::OnceLock::new();
    OPENED.get_or_init(Default::default)
}

/// The scenario's pool in the cache ([`cache_root`]), one per process.
pub fn pool_of(scenario: &LoadedScenario) -> Result<Arc<StatePool>, PoolError> {
    let root = cache_root();
    let name = format!("{}; cache {}", identity(scenario), root.display());
    let mut opened = opened().lock().unwrap_or_else(PoisonError::into_inner);
    if let Some(pool) = opened.get(&name) {
        return Ok(pool.clone());
    }
    let pool = Arc::new(StatePool::new(folder_of(scenario, &root)?));
    opened.insert(name, pool.clone());
    Ok(pool)
}

/// The SUMO command line of an episode started from `state`: the episode's, without the demand
/// files (the state carries the routes and flows) and with the state to load, unvalidated
/// (where SUMO_HOME holds SUMO's schemas it would check the state against them at every
/// start, which made pool starts four times slower than warm-up starts; the state is SUMO's
/// own, checked against its seal).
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
