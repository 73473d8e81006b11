//! `cosim scenario new`: a complete, validated scenario for one junction of any SUMO network.

use std::path::{Path, PathBuf};

use crate::scenario::LoadedScenario;
use crate::scenario::generate::{Request, Turn, generate};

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
}

pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        Command::New(args) => {
            let generated = generate(&args.choices.request(&args.net))?;
            let out = args.out.unwrap_or_else(|| {
                PathBuf::from(format!("scenarios/{}.toml", generated.scenario.name))
            });
            let loaded = new_scenario(generated, &out)?;
            println!("check it with `cosim check {}`", loaded.path.display());
            Ok(())
        }
    }
}

/// Writes a generated scenario to `out` and prints its choices and the ego's task.
pub fn new_scenario(
    generated: crate::scenario::generate::Generated,
    out: &Path,
) -> anyhow::Result<LoadedScenario> {
    let (loaded, choices) = generated.write(out)?;
    println!("scenario {} written to {}", loaded.scenario.name, out.display());
    for line in choices {
        println!("  {line}");
    }
    println!("  ego path   {}", super::check::ego_path(&loaded));
    Ok(loaded)
}
