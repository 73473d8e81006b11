//! Running SUMO alone, without a client, to the end of a time window: the check that a
//! network and its demand work, and the raw-SUMO floor that benchmarks compare against.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use super::SumoArgs;
use super::binary::{self, BinaryError};
use super::xml::{self, XmlError};

#[derive(Debug, thiserror::Error)]
pub enum HeadlessError {
    #[error(transparent)]
    Binary(#[from] BinaryError),
    #[error("cannot make a temporary directory for SUMO's outputs: {0}")]
    TempDir(std::io::Error),
    #[error("cannot start {}: {source}", program.display())]
    Spawn { program: PathBuf, source: std::io::Error },
    #[error("SUMO exited with {status}:\n{stderr}")]
    Failed { status: std::process::ExitStatus, stderr: String },
    #[error("reading SUMO's output: {0}")]
    Output(#[from] XmlError),
}

/// What one headless run did, from SUMO's statistic and tripinfo outputs.
#[derive(Debug, Clone, Default)]
pub struct HeadlessRun {
    pub loaded: u64,
    pub inserted: u64,
    /// Vehicles still waiting for insertion at the end.
    pub waiting: u64,
    pub teleports: u64,
    pub collisions: u64,
    /// Each collision from SUMO's collision output: its type and the victim's speed.
    pub collision_records: Vec<HeadlessCollision>,
    /// The vehicle counts of every simulated second, from SUMO's summary output.
    pub counts: Vec<Counts>,
    /// Inserted vehicles by the edge they departed from.
    pub departed_by_edge: BTreeMap<String, u64>,
    /// Arrived vehicles by the edge they arrived on.
    pub arrived_by_edge: BTreeMap<String, u64>,
    /// Inserted vehicles by vType.
    pub by_vtype: BTreeMap<String, u64>,
    /// SUMO's warning and error lines on stderr.
    pub warnings: Vec<String>,
    pub wall_time: Duration,
}

impl HeadlessRun {
    /// One line on the run of `name` to `end_s` simulated seconds (`cosim check --simulate`).
    pub fn describe(&self, name: &str, end_s: f64) -> String {
        let arrived: u64 = self.arrived_by_edge.values().sum();
        format!(
            "{name}: {end_s} s simulated in {:.2} s, {} vehicles inserted, {arrived} arrived, {} \
             teleports, {} collisions, {} warnings",
            self.wall_time.as_secs_f64(),
            self.inserted,
            self.teleports,
            self.collisions,
            self.warnings.len()
        )
    }
}

/// One collision of a headless run.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadlessCollision {
    /// SUMO's type: `collision` (rear-end), `junction`, `frontal`, `side`, ...
    pub kind: String,
    pub lane: String,
    pub victim_speed_mps: f64,
}

/// The vehicle counts at one moment of a headless run (cumulative but `running`, `waiting`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Counts {
    pub time_s: f64,
    pub inserted: u64,
    /// In the network.
    pub running: u64,
    /// Waiting for insertion.
    pub waiting: u64,
    pub arrived: u64,
}

impl HeadlessRun {
    /// The counts of the last second at or before `time_s`.
    pub fn counts_at(&self, time_s: f64) -> Option<Counts> {
        self.counts.iter().take_while(|c| c.time_s <= time_s + 1e-6).last().copied()
    }
}

/// Runs `sumo` with `args` until simulated time `end_s`.
pub fn run(args: &SumoArgs, end_s: f64) -> Result<HeadlessRun, HeadlessError> {
    let program = binary::find("sumo")?;
    let dir = tempfile::tempdir().map_err(HeadlessError::TempDir)?;
    let (trips, stats) = (dir.path().join("tripinfo.xml"), dir.path().join("statistics.xml"));
    let (collisions, summary) = (dir.path().join("collisions.xml"), dir.path().join("summary.xml"));
    let args = args.clone().with([
        "--end".to_owned(),
        end_s.to_string(),
        "--tripinfo-output".to_owned(),
        trips.display().to_string(),
        "--tripinfo-output.write-unfinished".to_owned(),
        "true".to_owned(),
        "--statistic-output".to_owned(),
        stats.display().to_string(),
        "--collision-output".to_owned(),
        collisions.display().to_string(),
        "--summary-output".to_owned(),
        summary.display().to_string(),
        "--summary-output.period".to_owned(),
        "1".to_owned(),
    ]);
    let started = Instant::now();
    let output = Command::new(&program)
        .args(args.to_args())
        .output()
        .map_err(|source| HeadlessError::Spawn { program: program.clone(), source })?;
    let wall_time = started.elapsed();
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    if !output.status.success() {
        return Err(HeadlessError::Failed { status: output.status, stderr });
    }
    let mut run = HeadlessRun { wall_time, ..HeadlessRun::default() };
    run.warnings = stderr
        .lines()
        .filter(|l| l.starts_with("Warning:") || l.starts_with("Error:"))
        .map(str::to_owned)
        .collect();
    read_statistics(&stats, &mut run)?;
    read_tripinfo(&trips, &mut run)?;
    xml::read_elements(&collisions, |el| {
        if el.name == "collision" {
            run.collision_records.push(HeadlessCollision {
                kind: el.attr("type").unwrap_or_default().to_owned(),
                lane: el.attr("lane").unwrap_or_default().to_owned(),
                victim_speed_mps: el
                    .attr("victimSpeed")
                    .and_then(|v| v.parse().ok())
                    .unwrap_or(f64::NAN),
            });
        }
    })?;
    xml::read_elements(&summary, |el| {
        if el.name == "step" {
            let real = |key: &str| el.attr(key).and_then(|v| v.parse::<f64>().ok());
            run.counts.push(Counts {
                time_s: real("time").unwrap_or(f64::NAN),
                inserted: count(el, "inserted"),
                running: count(el, "running"),
                waiting: count(el, "waiting"),
                arrived: count(el, "arrived"),
            });
        }
    })?;
    Ok(run)
}

fn count(el: &xml::Element, key: &str) -> u64 {
    el.attr(key).and_then(|v| v.parse().ok()).unwrap_or(0)
}

fn read_statistics(path: &Path, run: &mut HeadlessRun) -> Result<(), XmlError> {
    xml::read_elements(path, |el| match el.name.as_str() {
        "vehicles" => {
            run.loaded = count(el, "loaded");
            run.inserted = count(el, "inserted");
            run.waiting = count(el, "waiting");
        }
        "teleports" => run.teleports = count(el, "total"),
        "safety" => run.collisions = count(el, "collisions"),
        _ => {}
    })
}

fn read_tripinfo(path: &Path, run: &mut HeadlessRun) -> Result<(), XmlError> {
    let edge_of = |lane: &str| super::net::edge_of(lane).to_owned();
    xml::read_elements(path, |el| {
        if el.name != "tripinfo" {
            return;
        }
        if let Some(lane) = el.attr("departLane") {
            *run.departed_by_edge.entry(edge_of(lane)).or_default() += 1;
        }
        *run.by_vtype.entry(el.attr("vType").unwrap_or_default().to_owned()).or_default() += 1;
        let arrived =
            el.attr("arrival").and_then(|a| a.parse::<f64>().ok()).is_some_and(|a| a >= 0.0);
        if let (true, Some(lane)) = (arrived, el.attr("arrivalLane")) {
            *run.arrived_by_edge.entry(edge_of(lane)).or_default() += 1;
        }
    })
}
