//! [`SumoArgs`], the one builder of SUMO command lines. Every simulation cosim starts goes
//! through it, so the settings that make episodes comparable (docs/design.md, "SUMO settings") are
//! always there.

use std::path::PathBuf;

/// SUMO's step length when nothing else says (docs/design.md, "SUMO settings"), seconds.
pub const DEFAULT_STEP_LENGTH_S: f64 = 0.1;

/// How long vehicles that collided stop where they are (`--collision.stoptime`), seconds:
/// longer than any episode, so that a wreck stays a wreck (SUMO 1.28 has no `stop` action; the
/// stop applies before `warn`, which alone would let them drive on through each other).
pub const COLLISION_STOP_TIME_S: f64 = 1000.0;

/// Options cosim always sets itself; a scenario's `sumo.extra_args` may not repeat them.
pub const MANAGED_OPTIONS: &[&str] = &[
    "--configuration-file",
    "--net-file",
    "--route-files",
    "--additional-files",
    "--step-length",
    "--seed",
    "--random",
    "--scale",
    "--no-step-log",
    "--collision.action",
    "--collision.stoptime",
    "--collision.check-junctions",
    "--collision.mingap-factor",
    "--time-to-teleport",
    "--remote-port",
];

/// Where SUMO takes its network and demand from.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Inputs {
    Files {
        net: PathBuf,
        routes: Vec<PathBuf>,
        additional: Vec<PathBuf>,
    },
    /// A `.sumocfg` file (its own settings are overridden by cosim's).
    Config(PathBuf),
}

/// A SUMO command line (without the program name).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SumoArgs {
    pub inputs: Inputs,
    pub step_length_s: f64,
    pub seed: u64,
    /// Demand multiplier (`--scale`).
    pub scale: f64,
    /// Options appended after cosim's own, in order.
    pub extra: Vec<String>,
}

impl SumoArgs {
    /// The command line of a `.sumocfg` file with SUMO seed `seed`, at cosim's step length.
    pub fn for_config(config: &std::path::Path, seed: u64) -> SumoArgs {
        SumoArgs {
            inputs: Inputs::Config(config.to_owned()),
            step_length_s: DEFAULT_STEP_LENGTH_S,
            seed,
            scale: 1.0,
            extra: Vec::new(),
        }
    }

    /// Appends options (e.g. `--end 120`, an output file).
    pub fn with(mut self, args: impl IntoIterator<Item = impl Into<String>>) -> SumoArgs {
        self.extra.extend(args.into_iter().map(Into::into));
        self
    }

    /// The arguments, in a fixed order.
    pub fn to_args(&self) -> Vec<String> {
        let list = |paths: &[PathBuf]| {
            paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(",")
        };
        let mut args = Vec::new();
        match &self.inputs {
            Inputs::Files { net, routes, additional } => {
                args.extend(["--net-file".to_owned(), net.display().to_string()]);
                if !routes.is_empty() {
                    args.extend(["--route-files".to_owned(), list(routes)]);
                }
                if !additional.is_empty() {
                    args.extend(["--additional-files".to_owned(), list(additional)]);
                }
            }
            Inputs::Config(path) => {
                args.extend(["--configuration-file".to_owned(), path.display().to_string()])
            }
        }
        args.extend(
            [
                ("--step-length", self.step_length_s.to_string()),
                ("--seed", self.seed.to_string()),
                ("--scale", self.scale.to_string()),
                ("--no-step-log", "true".to_owned()),
                ("--collision.action", "warn".to_owned()),
                ("--collision.stoptime", COLLISION_STOP_TIME_S.to_string()),
                ("--collision.check-junctions", "true".to_owned()),
                ("--collision.mingap-factor", "0".to_owned()),
                ("--time-to-teleport", "-1".to_owned()),
            ]
            .into_iter()
            .flat_map(|(k, v)| [k.to_owned(), v]),
        );
        args.extend(self.extra.iter().cloned());
        args
    }
}
