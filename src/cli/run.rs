//! `cosim run --net FILE`: the main job. Picks the scenario that uses the network (or makes
//! one by the rules of `cosim scenario new` and saves it in the run folder), trains the
//! default agent (attention-DQN) with a preset sized for about 15 minutes on a 2-core machine,
//! tests the checkpoint the study tested (`best` for rl-agents' learners, `last` for
//! stable-baselines 2's) with the study's protocol (trials × 100 episodes on fixed test
//! seeds), writes the report, and says where everything is.

use std::path::{Path, PathBuf};

use anyhow::Context;

use crate::agent::{Algo, TestedCheckpoint};
use crate::metrics::report::report;
use crate::protocol::STUDY_EPISODES_PER_TRIAL;
use crate::scenario::Scenario;
use crate::scenario::discover::{DiscoverError, scenario_for_net};
use crate::scenario::generate::generate;
use crate::study::eval::{Protocol, summary};
use crate::study::folder::{default_run_folder, generated_scenario_of};
use crate::study::job::{Job, train_and_test};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// A SUMO network (e.g. sumo_nets/roundabout.net.xml): the scenario in scenarios/ that uses
    /// it, else one made for it as `cosim scenario new` would.
    #[arg(long, value_name = "FILE")]
    pub net: PathBuf,
    /// Choices for a scenario made for the network (any of them makes one even where a
    /// scenario in scenarios/ uses it).
    #[command(flatten)]
    pub choices: super::scenario::Choices,
    #[command(flatten)]
    pub calibrate: super::scenario::CalibrateArgs,
    /// Training episodes (the preset takes about 15 minutes on 2 cores and shows learning).
    #[arg(long, default_value_t = 10_000)]
    pub episodes: u64,
    /// Test trials of 100 episodes each.
    #[arg(long, default_value_t = 10)]
    pub trials: u32,
    #[arg(long, value_enum, default_value_t = Algo::AttnDqn)]
    pub algo: Algo,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The checkpoint tested [default: the one the study tested for the algorithm: best for
    /// dqn, attn-dqn and multiq-dqn (rl-agents), last for sb2-dqn, a2c and ppo].
    #[arg(long, value_enum)]
    pub checkpoint: Option<TestedCheckpoint>,
    /// The run folder [default: results/<scenario>-<algo>-s<seed>].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub backend: super::BackendArg,
    #[command(flatten)]
    pub set: super::SetArgs,
    /// Where the scenario files are.
    #[arg(long, default_value = "scenarios", value_name = "DIR")]
    pub scenarios: PathBuf,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    crate::interrupt::install_stop_signals();
    let (scenario, name) = scenario_of(&args)?;
    let out = run_folder(&args, &name);
    println!(
        "cosim run: {name} ({}), {} training episodes of {}, then {} test trials",
        scenario.display(),
        args.episodes,
        args.algo.name(),
        args.trials
    );
    let job = Job {
        scenario,
        algo: args.algo,
        episodes: args.episodes,
        seed: args.seed,
        backend: args.backend.kind,
        checkpoint_every: crate::study::job::checkpoint_every(args.episodes),
        state_every_s: crate::study::folder::STATE_EVERY_S,
        overrides: args.set.overrides,
        test_overrides: Vec::new(),
        checkpoint: args.checkpoint,
        protocol: Protocol::new(args.trials, STUDY_EPISODES_PER_TRIAL, args.seed)
            .context("--trials")?,
        out: out.clone(),
    };
    let program =
        std::env::current_exe().context("locating the cosim binary for worker processes")?;
    let done = train_and_test(&job, &program)?;
    let records = &done.test.records;
    println!("{}", summary(job.algo.name(), &name, &job.protocol, job.backend, records));
    // The report shows what a user looks at first: the run's training figure beside the test table.
    let report_dir = out.join("report");
    super::report::print_report(&report(std::slice::from_ref(&out), Some(&report_dir))?);
    print_folder(&out, &done.tested);
    Ok(())
}

fn run_folder(args: &Args, scenario: &str) -> PathBuf {
    args.out.clone().unwrap_or_else(|| default_run_folder(scenario, args.algo, args.seed))
}

/// The scenario file of the run and its name: the one in `--scenarios` that uses the network,
/// else the one made for it earlier in the run folder, else one made now (and calibrated).
fn scenario_of(args: &Args) -> anyhow::Result<(PathBuf, String)> {
    if !args.choices.any() {
        match scenario_for_net(&args.scenarios, &args.net) {
            Ok(path) => {
                let name = Scenario::load(&path, &[])?.scenario.name;
                return Ok((path, name));
            }
            Err(DiscoverError::NoScenarioForNet { .. }) => {}
            Err(e) => return Err(e.into()),
        }
    }
    let generated = generate(&args.choices.request(&args.net))?;
    let name = generated.scenario.name.clone();
    let path = generated_scenario_of(&run_folder(args, &name), &name);
    let (net, scenarios) = (args.net.display(), args.scenarios.display());
    if path.is_file() {
        println!("cosim run: the scenario made for {net} earlier, {}", path.display());
    } else {
        println!("cosim run: no scenario in {scenarios} uses {net}; made one:");
        super::scenario::new_scenario(generated, &path, &args.calibrate)?;
    }
    Ok((path, name))
}

/// Where the run's files are.
fn print_folder(out: &Path, tested: &Path) {
    println!("\nrun folder {}:", out.display());
    println!("  training episodes   {}", out.join("episodes.parquet").display());
    let checkpoints = out.join("checkpoints");
    println!("  checkpoints         {} (tested: {})", checkpoints.display(), tested.display());
    println!("  test episodes       {}", out.join("test/episodes.parquet").display());
    println!("  report              {}", out.join("report/summary.md").display());
}
