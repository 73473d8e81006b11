//! Sweeps: a grid of scenarios × algorithms × seeds (× any scenario or agent key) expanded
//! into cells, with settings for some cells (`[[sweep.override]]`), each a [`super::job`]
//! (train, then test the checkpoint the study tested) run by a child
//! process of its own (`cosim sweep FILE --out DIR --cell ID`, which calls [`run_cell`]), N at
//! a time. A cell is done only when its `done`
//! marker is written, after all its files; rerunning the same sweep runs only the cells
//! without one: a cell whose training stopped with a resumable state goes on exactly where it
//! stopped, any other is cleared and redone, so a kill at any moment leaves nothing corrupt
//! or duplicated.
//! `--shard I/N` (or Slurm's and Kubernetes' array indices) runs a deterministic share.

use super::error::{Doing, StudyError, ensure};
pub use super::shard::Shard;
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use super::eval::Protocol;
use super::job::{Job, train_and_test};
use super::lease::{self, Lease, Taken};
use crate::agent::{Algo, TestedCheckpoint};
use crate::atomic_file::write_atomically;
use crate::backend::BackendKind;
use crate::config::Override;

/// A sweep file's `[sweep]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Scenario files, relative to the sweep file.
    pub scenarios: Vec<PathBuf>,
    pub algos: Vec<Algo>,
    pub seeds: Vec<u64>,
    /// Training episodes per cell.
    pub episodes: u64,
    /// Test protocol: trials of `test_episodes` episodes.
    pub test_trials: u32,
    pub test_episodes: u64,
    pub backend: BackendKind,
    /// Further axes: a scenario key (`traffic.density`) or agent key (`agent.dqn.gamma`) to
    /// the values it takes.
    #[serde(default)]
    pub grid: toml::Table,
    /// The checkpoint every cell tests; by default the one the study tested per algorithm.
    #[serde(default)]
    pub checkpoint: Option<TestedCheckpoint>,
    /// Settings of some cells only (`[[sweep.override]]`), in order, after the grid's.
    #[serde(default, rename = "override")]
    pub overrides: Vec<CellOverride>,
}

/// `[[sweep.override]]`: keys set for the cells of some scenarios and algorithms (all where
/// a list is left out), for training and test (`set`) or the test alone (`test_set`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellOverride {
    /// Scenario files as `sweep.scenarios` names them.
    #[serde(default)]
    pub scenarios: Vec<PathBuf>,
    #[serde(default)]
    pub algos: Vec<Algo>,
    #[serde(default)]
    pub set: Vec<String>,
    #[serde(default)]
    pub test_set: Vec<String>,
}

impl CellOverride {
    fn applies(&self, scenario: &Path, algo: Algo) -> bool {
        (self.scenarios.is_empty() || self.scenarios.iter().any(|s| s == scenario))
            && (self.algos.is_empty() || self.algos.contains(&algo))
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    sweep: SweepSpec,
}

/// One cell of the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    pub id: String,
    pub scenario: PathBuf,
    pub algo: Algo,
    pub seed: u64,
    /// `key=value` overrides of this cell's grid point, then of the `[[sweep.override]]`
    /// tables that apply to it.
    pub overrides: Vec<String>,
    /// `key=value` scenario overrides for its test alone.
    pub test_overrides: Vec<String>,
}

/// Reads a sweep file and expands its grid, cells sorted by id.
pub fn load(path: &Path) -> Result<(SweepSpec, Vec<Cell>), StudyError> {
    let spec = read_spec(path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let points = grid_points(&spec, path)?;
    let mut cells = Vec::new();
    for named in &spec.scenarios {
        let scenario = dir.join(named);
        ensure!(
            scenario.is_file(),
            "{}: sweep.scenarios: {} does not exist",
            path.display(),
            scenario.display()
        );
        let name = scenario.file_stem().and_then(|s| s.to_str()).unwrap_or("scenario").to_owned();
        for algo in &spec.algos {
            let applying: Vec<&CellOverride> =
                spec.overrides.iter().filter(|o| o.applies(named, *algo)).collect();
            for seed in &spec.seeds {
                for point in &points {
                    cells.push(cell(&name, &scenario, *algo, *seed, point, &applying));
                }
            }
        }
    }
    cells.sort_by(|a, b| a.id.cmp(&b.id));
    Ok((spec, cells))
}

/// The `[sweep]` table of the file at `path`, its lists and protocol checked, and its
/// `[[sweep.override]]` tables naming only its scenarios and valid keys.
fn read_spec(path: &Path) -> Result<SweepSpec, StudyError> {
    let text = std::fs::read_to_string(path).doing(|| format!("cannot read {}", path.display()))?;
    let file: SweepFile = toml::from_str(&text)
        .map_err(|source| StudyError::Toml { path: path.to_owned(), source })?;
    let spec = file.sweep;
    ensure!(
        !spec.scenarios.is_empty() && !spec.algos.is_empty() && !spec.seeds.is_empty(),
        "{}: sweep.scenarios, sweep.algos and sweep.seeds each need at least one entry",
        path.display()
    );
    ensure!(
        spec.episodes > 0,
        "{}: sweep.episodes is 0: every cell needs at least one training episode",
        path.display()
    );
    Protocol::new(spec.test_trials, spec.test_episodes, 0)
        .doing(|| format!("{}: sweep.test_trials and sweep.test_episodes", path.display()))?;
    for o in &spec.overrides {
        for named in &o.scenarios {
            ensure!(
                spec.scenarios.contains(named),
                "{}: sweep.override.scenarios: {} is not one of sweep.scenarios",
                path.display(),
                named.display()
            );
        }
        for key in o.set.iter().chain(&o.test_set) {
            key.parse::<Override>().map_err(|e| {
                StudyError::Invalid(format!("{}: sweep.override: {key:?}: {e}", path.display()))
            })?;
        }
    }
    Ok(spec)
}

/// Every point of the `[sweep.grid]` axes, as `key=value` overrides (one empty point without
/// axes).
fn grid_points(spec: &SweepSpec, path: &Path) -> Result<Vec<Vec<String>>, StudyError> {
    let mut points: Vec<Vec<String>> = vec![Vec::new()];
    for (key, values) in &spec.grid {
        let values = values.as_array().ok_or_else(|| {
            StudyError::Invalid(format!(
                "{}: sweep.grid.{key} must be a list of values",
                path.display()
            ))
        })?;
        points = points
            .into_iter()
            .flat_map(|p| {
                values.iter().map(move |v| [p.clone(), vec![format!("{key}={v}")]].concat())
            })
            .collect();
    }
    Ok(points)
}

/// The cell of scenario `name` (file `scenario`), `algo`, `seed` and grid `point`, with the
/// `[[sweep.override]]` tables that apply to it.
fn cell(
    name: &str,
    scenario: &Path,
    algo: Algo,
    seed: u64,
    point: &[String],
    applying: &[&CellOverride],
) -> Cell {
    let suffix: String =
        point.iter().map(|o| format!("-{}", o.replace(['=', '"', ' ', '/'], "_"))).collect();
    let set = applying.iter().flat_map(|o| o.set.iter().cloned());
    Cell {
        id: format!("{name}-{}-s{seed}{suffix}", algo.name()),
        scenario: scenario.to_owned(),
        algo,
        seed,
        overrides: point.iter().cloned().chain(set).collect(),
        test_overrides: applying.iter().flat_map(|o| o.test_set.iter().cloned()).collect(),
    }
}

fn done_marker(cell_dir: &Path) -> PathBuf {
    cell_dir.join("done")
}

/// Whether a cell has finished (all its files are there).
pub fn is_done(out: &Path, cell: &Cell) -> bool {
    done_marker(&out.join("cells").join(&cell.id)).is_file()
}

/// A cosim child that dies with the sweep (a killed sweep must not leave cells running that
/// its next run would clear under their feet).
fn child_command(program: &Path) -> Command {
    let mut command = Command::new(program);
    crate::exec::child::dies_with_parent(&mut command, crate::exec::child::Group::Parent);
    command
}

/// The child process that runs one cell, its output going to the cell's own log (not over the
/// sweep's progress bar): its progress lines, warnings, and for a cell that fails, the error.
fn cell_command(
    program: &Path,
    file: &Path,
    out: &Path,
    cell: &Cell,
    dir: &Path,
) -> Result<Command, StudyError> {
    let mut command = child_command(program);
    command.arg("sweep").arg(file).arg("--out").arg(out).arg("--cell").arg(&cell.id);
    let log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(dir.join("log.txt"))
        .doing(|| format!("cannot open {}", dir.join("log.txt").display()))?;
    command.stdout(log.try_clone()?).stderr(log);
    Ok(command)
}

/// The job of a cell, its run folder `dir`.
pub fn cell_job(spec: &SweepSpec, cell: &Cell, dir: &Path) -> Result<Job, StudyError> {
    let parse = |list: &[String]| {
        list.iter()
            .map(|o| o.parse::<Override>().map_err(StudyError::Invalid))
            .collect::<Result<Vec<_>, StudyError>>()
    };
    Ok(Job {
        scenario: cell.scenario.clone(),
        algo: cell.algo,
        episodes: spec.episodes,
        seed: cell.seed,
        backend: spec.backend,
        checkpoint_every: super::job::checkpoint_every(spec.episodes),
        state_every_s: crate::study::folder::STATE_EVERY_S,
        overrides: parse(&cell.overrides)?,
        test_overrides: parse(&cell.test_overrides)?,
        checkpoint: spec.checkpoint,
        protocol: Protocol::new(spec.test_trials, spec.test_episodes, cell.seed)?,
        out: dir.to_owned(),
    })
}

/// Runs one cell in this process (the body of a sweep's child): train, then test.
pub fn run_cell(
    spec: &SweepSpec,
    cell: &Cell,
    dir: &Path,
    program: &Path,
) -> Result<(), StudyError> {
    train_and_test(&cell_job(spec, cell, dir)?, program)?;
    Ok(())
}

/// A cell being worked on: its folder, its process, and the lease that makes it this
/// sweep's.
struct Running {
    cell: Cell,
    dir: PathBuf,
    child: Child,
    lease: Lease,
    beat: Instant,
}

/// Runs the unfinished cells (of `shard`) of the sweep file `file`, `jobs` at a time; returns
/// how many ran. A cell another live sweep holds the lease of is left to it and waited for;
/// the sweep returns once each of its cells is done (or fails, or a stop was requested).
#[allow(clippy::too_many_arguments)]
pub fn run(
    program: &Path,
    file: &Path,
    cells: &[Cell],
    out: &Path,
    jobs: usize,
    shard: Option<Shard>,
    bar: &crate::progress::Progress,
) -> Result<usize, StudyError> {
    let mine: Vec<&Cell> = cells
        .iter()
        .enumerate()
        .filter(|(i, _)| shard.is_none_or(|s| s.contains(*i)))
        .map(|(_, c)| c)
        .collect();
    let todo: VecDeque<&Cell> = mine.iter().copied().filter(|c| !is_done(out, c)).collect();
    bar.set_length(mine.len() as u64);
    bar.set_position((mine.len() - todo.len()) as u64);
    let (mut queue, mut elsewhere) = (todo, Vec::<&Cell>::new());
    let mut running: Vec<Running> = Vec::new();
    let mut ran = 0;
    // A stop requested of the sweep (or of one of its cells) starts no new cell, passes the
    // request on to the running ones, and waits for them to write what they finished.
    let (mut stopping, mut passed_on) = (false, false);
    loop {
        stopping |= crate::interrupt::requested();
        if stopping && !passed_on {
            passed_on = true;
            for r in &running {
                crate::interrupt::request_stop_of(r.child.id());
            }
        }
        while !stopping && running.len() < jobs.max(1) {
            let Some(cell) = queue.pop_front() else { break };
            match start(program, file, out, cell)? {
                Some(r) => running.push(r),
                None if is_done(out, cell) => bar.inc(1),
                None => elsewhere.push(cell),
            }
        }
        if running.is_empty() && (stopping || (queue.is_empty() && elsewhere.is_empty())) {
            return if stopping { Err(crate::interrupt::Interrupted.into()) } else { Ok(ran) };
        }
        std::thread::sleep(Duration::from_millis(100));
        if running.is_empty() && queue.is_empty() {
            // Only cells other sweeps run are left: done, or theirs to take once they are gone.
            std::thread::sleep(Duration::from_millis(900));
            let (done, left): (Vec<&Cell>, Vec<&Cell>) =
                elsewhere.drain(..).partition(|c| is_done(out, c));
            bar.inc(done.len() as u64);
            queue.extend(left);
        }
        let mut i = 0;
        while i < running.len() {
            if running[i].beat.elapsed() >= Duration::from_secs(lease::HEARTBEAT_S) {
                running[i].lease.heartbeat()?;
                running[i].beat = Instant::now();
            }
            let Some(status) = running[i].child.try_wait()? else {
                i += 1;
                continue;
            };
            let r = running.remove(i);
            // Stopped on request (or killed by the signal before it could take it as one).
            let stopped = status.code() == Some(i32::from(crate::interrupt::EXIT_INTERRUPTED))
                || (stopping && !status.success());
            if status.success() {
                write_atomically(&done_marker(&r.dir), |w| w.write_all(b"done\n"))?;
            }
            r.lease.release()?;
            if stopped {
                tracing::warn!(
                    "cell {} stopped on request; the next run goes on with it",
                    r.cell.id
                );
                stopping = true;
                continue;
            }
            ensure!(
                status.success(),
                "cell {} failed ({status}); see {}; the cell is redone by the next run",
                r.cell.id,
                r.dir.join("log.txt").display()
            );
            ran += 1;
            bar.inc(1);
        }
    }
}

/// Starts `cell` where this sweep can take its lease: its folder cleared of whatever an
/// unfinished run left, its process spawned. `None` where another live sweep holds the lease,
/// or the cell turned out done.
fn start(
    program: &Path,
    file: &Path,
    out: &Path,
    cell: &Cell,
) -> Result<Option<Running>, StudyError> {
    let dir = out.join("cells").join(&cell.id);
    let lease = match lease::take(&dir).doing(|| format!("the lease of {}", dir.display()))? {
        Taken::Mine(lease) => lease,
        Taken::Held(holder) => {
            tracing::info!("cell {} is run by {}:{}; left to it", cell.id, holder.host, holder.pid);
            return Ok(None);
        }
    };
    // Done by another sweep between the listing and the lease: never cleared.
    if is_done(out, cell) {
        lease.release()?;
        return Ok(None);
    }
    if super::train::resumable(&dir) {
        tracing::info!("cell {} goes on from where it stopped", cell.id);
    } else if dir.exists() {
        std::fs::remove_dir_all(&dir)
            .doing(|| format!("clearing the unfinished cell {}", dir.display()))?;
    }
    std::fs::create_dir_all(&dir)?;
    let child = cell_command(program, file, out, cell, &dir)?
        .spawn()
        .doing(|| format!("starting cell {}", cell.id))?;
    Ok(Some(Running { cell: cell.clone(), dir, child, lease, beat: Instant::now() }))
}
