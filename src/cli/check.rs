//! `cosim check`: what is installed and whether the scenarios are sound.

use std::path::{Path, PathBuf};

use anyhow::bail;

use crate::backend::python;
use crate::scenario::{LoadedScenario, Scenario};
use crate::sumo::{binary, headless};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario files to validate [default: every scenarios/*.toml that is a scenario].
    pub scenarios: Vec<PathBuf>,
    #[command(flatten)]
    pub set: super::SetArgs,
    /// Also run each scenario's SUMO headless for this many simulated seconds.
    #[arg(long, value_name = "SECONDS")]
    pub simulate: Option<f64>,
    /// SUMO seed of those simulations.
    #[arg(long, default_value_t = 42)]
    pub seed: u64,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let mut checks = Checks::default();
    checks.report("cosim", Ok(env!("CARGO_PKG_VERSION").to_owned()));
    let sumo = binary::find("sumo")
        .and_then(|path| Ok(format!("{}  {}", binary::version(&path)?, path.display())));
    checks.report("sumo", sumo.map_err(|e| e.to_string()));
    let libsumo = python::probe_libsumo().map(|i| {
        format!("{}  (embedded Python {}, {})", i.libsumo_version, i.python_version, i.module_path)
    });
    checks.report("libsumo", libsumo.map_err(|e| e.to_string()));
    checks.report("native", crate::backend::native::probe().map_err(|e| e.to_string()));
    checks.report("libtorch", probe_libtorch());

    let files = if args.scenarios.is_empty() {
        crate::scenario::discover::scenario_files(Path::new("scenarios"))?
    } else {
        args.scenarios.clone()
    };
    for file in &files {
        let loaded = match Scenario::load(file, &args.set.overrides) {
            Ok(loaded) => loaded,
            Err(e) => {
                checks.report("scenario", Err(e.to_string()));
                continue;
            }
        };
        checks.report("scenario", Ok(format!("{} ok: {}", file.display(), loaded.describe())));
        checks.report("ego path", Ok(loaded.describe_ego_path()));
        if !checks.probed_traci {
            checks.probed_traci = true;
            let traci = crate::backend::traci::probe(&loaded, args.seed);
            checks.report("traci", traci.map_err(|e| e.to_string()));
        }
        if let Some(end) = args.simulate {
            checks.report("simulate", simulate(&loaded, args.seed, end));
        }
    }
    let problems = checks.problems;
    if !problems.is_empty() {
        bail!("{} problem(s) found:\n  {}", problems.len(), problems.join("\n  "));
    }
    Ok(())
}

/// The checks' lines as printed, and the failed ones.
#[derive(Default)]
struct Checks {
    problems: Vec<String>,
    probed_traci: bool,
}

impl Checks {
    fn report(&mut self, what: &str, result: Result<String, String>) {
        match result {
            Ok(text) => println!("{what:<10} {text}"),
            Err(text) => {
                println!("{what:<10} FAILED: {text}");
                self.problems.push(format!("{what}: {text}"));
            }
        }
    }
}

/// The scenario's traffic alone, headless, to `end` simulated seconds: a failure without
/// traffic.
fn simulate(loaded: &LoadedScenario, seed: u64, end: f64) -> Result<String, String> {
    let run = headless::run(&loaded.sumo_args(seed), end).map_err(|e| e.to_string())?;
    let text = run.describe(&loaded.scenario.name, end);
    if run.inserted == 0 { Err(format!("{text}: no traffic")) } else { Ok(text) }
}

fn probe_libtorch() -> Result<String, String> {
    let version = option_env!("COSIM_LIBTORCH_VERSION").unwrap_or("unknown");
    let sum = std::panic::catch_unwind(|| {
        tch::Tensor::from_slice(&[1.0f32, 2.0, 3.0]).sum(tch::Kind::Float).double_value(&[])
    })
    .map_err(|_| "libtorch failed to compute a sum".to_owned())?;
    if sum != 6.0 {
        return Err(format!("libtorch {version} computed 1 + 2 + 3 = {sum}"));
    }
    Ok(format!("{version}  (CPU, {} threads)", tch::get_num_threads()))
}
