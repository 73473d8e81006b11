//! `cosim scenario new`: a complete, validated scenario for one junction of any SUMO network.

use std::path::{Path, PathBuf};

use anyhow::bail;

use crate::scenario::LoadedScenario;
use crate::scenario::generate::{GenerateError, Generated, Request, Turn, generate};
use crate::study::calibrate::{Calibration, Criteria, calibrate};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// Write a scenario (TOML, with its demand and vehicle types beside it) for a junction of a
    /// network: the roundabout or the busiest junction unless told which.
    New(NewArgs),
}

/// The choices `cosim scenario new` and `cosim run --net` share.
#[derive(Debug, Clone, clap::Args)]
pub struct Choices {
    /// The junction (a node id; a roundabout's node picks the roundabout) [default: the
    /// network's roundabout, else the junction with the most incoming lanes among those with
    /// three or more arms].
    #[arg(long, value_name = "ID")]
    pub junction: Option<String>,
    /// The ego's route, as edge ids [default: the --turn from the longest arm].
    #[arg(long, value_name = "EDGE,EDGE,...", value_delimiter = ',')]
    pub route: Option<Vec<String>>,
    /// The ego's turn [default: left, or the second exit at a roundabout].
    #[arg(long, value_enum)]
    pub turn: Option<Turn>,
    /// The network's own demand files [default: random flows on every arm].
    #[arg(long, value_name = "FILE", num_args = 1..)]
    pub routes: Vec<PathBuf>,
}

impl Choices {
    /// Whether any choice was given.
    pub fn any(&self) -> bool {
        self.junction.is_some()
            || self.route.is_some()
            || self.turn.is_some()
            || !self.routes.is_empty()
    }

    pub fn request(&self, net: &Path) -> Request {
        Request {
            net: net.to_owned(),
            junction: self.junction.clone(),
            route: self.route.clone(),
            turn: self.turn,
            routes: self.routes.clone(),
        }
    }
}

/// How a made scenario is calibrated before it is written (`cosim scenario new`, `cosim run
/// --net`).
#[derive(Debug, Clone, clap::Args)]
pub struct CalibrateArgs {
    /// Write the scenario without measuring it first.
    #[arg(long)]
    pub no_calibrate: bool,
    /// Write the scenario even where its calibration fails (the failure is written at its head).
    #[arg(long, conflicts_with = "no_calibrate")]
    pub accept_uncalibrated: bool,
    /// Episodes of each scripted policy in the calibration (at least 100 for SUMO's driver's 1 %
    /// to mean something).
    #[arg(long, value_name = "N", default_value_t = Criteria::default().episodes)]
    pub calibration_episodes: u64,
}

#[derive(Debug, clap::Args)]
pub struct NewArgs {
    /// The SUMO network (.net.xml).
    #[arg(long, value_name = "FILE")]
    pub net: PathBuf,
    #[command(flatten)]
    pub choices: Choices,
    /// The scenario file to write [default: scenarios/<net>-<junction>.toml].
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub calibrate: CalibrateArgs,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        Command::New(args) => {
            let generated = generate(&args.choices.request(&args.net))?;
            let out = args.out.unwrap_or_else(|| {
                PathBuf::from(format!("scenarios/{}.toml", generated.scenario.name))
            });
            let loaded = new_scenario(generated, &out, &args.calibrate)?;
            println!("check it with `cosim check {}`", loaded.path.display());
            Ok(())
        }
    }
}

/// Calibrates a generated scenario (unless told not to), writes it to `out` with its
/// calibration at its head, and prints its choices and the ego's task. A failed calibration
/// writes nothing unless `--accept-uncalibrated`.
pub fn new_scenario(
    mut generated: Generated,
    out: &Path,
    calibrate: &CalibrateArgs,
) -> anyhow::Result<LoadedScenario> {
    if out.exists() {
        return Err(GenerateError::Exists { path: out.to_owned() }.into());
    }
    if !calibrate.no_calibrate {
        let calibration = calibrated(&generated, calibrate)?;
        let lines = calibration.lines(generated.arms);
        if !calibration.passed() && !calibrate.accept_uncalibrated {
            for line in &lines {
                println!("  {line}");
            }
            let last = calibration.tries.last().expect("a calibration has a try");
            bail!(
                "{}: the scenario failed its calibration ({}); nothing written. Pass \
                 --accept-uncalibrated to write it anyway, or --no-calibrate to skip the measurement",
                out.display(),
                last.failed.join("; ")
            );
        }
        let last = calibration.tries.last().expect("a calibration has a try");
        generated.scenario.traffic.density = last.density;
        generated.scenario.traffic.challenger = last.challenger;
        generated.choices.extend(lines);
    }
    let (loaded, choices) = generated.write(out)?;
    println!("scenario {} written to {}", loaded.scenario.name, out.display());
    for line in choices {
        println!("  {line}");
    }
    println!("  ego path   {}", loaded.describe_ego_path());
    Ok(loaded)
}

/// The calibration of `generated`, measured on a copy written to a temporary folder; its
/// demand is lowered where it is cosim's own (a network's own demand is measured as it is).
fn calibrated(generated: &Generated, args: &CalibrateArgs) -> anyhow::Result<Calibration> {
    let dir = tempfile::tempdir()?;
    let draft = dir.path().join(format!("{}.toml", generated.scenario.name));
    generated.clone().write(&draft)?;
    let criteria = Criteria { episodes: args.calibration_episodes, ..Criteria::default() };
    let program = std::env::current_exe()?;
    println!(
        "calibrating {}: the traffic alone for an hour, then {} episodes of each scripted policy",
        generated.scenario.name, criteria.episodes
    );
    Ok(calibrate(&draft, &criteria, generated.arms > 0, &program)?)
}
