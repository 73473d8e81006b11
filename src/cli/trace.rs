//! `cosim trace`: every vehicle's state at every step of a simulation, as CSV, with the exact
//! SUMO arguments beside it, so that any other client or backend can replay the same run and
//! be compared value for value.

use std::path::{Path, PathBuf};

use anyhow::Context;

use crate::atomic_file::write_atomically;
use crate::sumo::{SumoArgs, binary};
use crate::traci::domain::{simulation, vehicle};
use crate::traci::{Batch, Client, ConnectOptions};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// cosim's native TraCI client over TCP.
    Traci,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The SUMO configuration to run.
    #[arg(long, value_name = "FILE", required_unless_present = "connect")]
    pub sumocfg: Option<PathBuf>,
    /// Trace a SUMO that is already running (e.g. `sumo-gui -c X.sumocfg --remote-port 8813`)
    /// instead of starting one; no arguments file is written then.
    #[arg(long, value_name = "HOST:PORT", conflicts_with = "sumocfg")]
    pub connect: Option<std::net::SocketAddr>,
    /// SUMO's random seed.
    #[arg(long, default_value_t = 42)]
    pub seed: u64,
    /// How many simulation steps to record.
    #[arg(long, default_value_t = 1000)]
    pub steps: u64,
    /// The CSV to write; the SUMO arguments go beside it as <stem>.sumo-args.txt.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    #[arg(long, value_enum, default_value_t = Backend::Traci)]
    pub backend: Backend,
}

/// The header of a trace file.
pub const HEADER: &str = "step,time,id,x,y,speed,angle,lane";

/// The arguments file that goes beside `csv`: `trace.csv` → `trace.sumo-args.txt`.
pub fn args_path(csv: &Path) -> PathBuf {
    let stem = csv.file_stem().and_then(|s| s.to_str()).unwrap_or("trace");
    csv.with_file_name(format!("{stem}.sumo-args.txt"))
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let sumo_args = match &args.sumocfg {
        Some(path) if !path.is_file() => anyhow::bail!("--sumocfg {}: no such file", path.display()),
        // Absolute, so that the recorded arguments replay from any directory.
        Some(path) => Some(SumoArgs::for_config(&std::fs::canonicalize(path)?, args.seed)),
        None => None,
    };
    let runtime = tokio::runtime::Builder::new_current_thread().enable_all().build()?;
    let rows = match args.backend {
        Backend::Traci => runtime.block_on(async {
            let options = ConnectOptions::co_located();
            let client = match (&sumo_args, args.connect) {
                (Some(sumo_args), _) => Client::launch(&binary::find("sumo")?, sumo_args, &options).await,
                (None, Some(addr)) => Client::connect(addr, &options).await,
                (None, None) => unreachable!("clap requires --sumocfg or --connect"),
            };
            trace_traci(client.context("starting SUMO")?, args.steps).await
        })?,
    };
    let arguments = args_path(&args.out);
    if let Some(sumo_args) = &sumo_args {
        write_atomically(&arguments, |w| {
            for a in sumo_args.to_args() {
                writeln!(w, "{a}")?;
            }
            Ok(())
        })?;
    }
    write_atomically(&args.out, |w| {
        writeln!(w, "{HEADER}")?;
        for row in &rows {
            writeln!(w, "{row}")?;
        }
        Ok(())
    })?;
    tracing::info!("{} rows over {} steps written to {}", rows.len(), args.steps, args.out.display());
    Ok(())
}

async fn trace_traci(mut client: Client, steps: u64) -> anyhow::Result<Vec<String>> {
    let mut rows = Vec::new();
    for step in 1..=steps {
        client.step(0.0).await?;
        let mut batch = Batch::new();
        let time = batch.get(simulation::time());
        let ids = batch.get(vehicle::id_list());
        let replies = client.execute(batch).await?;
        let time = replies.take(&time)?;
        let mut ids = replies.take(&ids)?;
        ids.sort();

        let mut batch = Batch::new();
        let slots: Vec<_> = ids
            .iter()
            .map(|id| {
                (
                    batch.get(vehicle::position(id)),
                    batch.get(vehicle::speed(id)),
                    batch.get(vehicle::angle(id)),
                    batch.get(vehicle::lane_id(id)),
                )
            })
            .collect();
        if batch.is_empty() {
            continue;
        }
        let replies = client.execute(batch).await?;
        for (id, (position, speed, angle, lane)) in ids.iter().zip(&slots) {
            let (x, y) = replies.take(position)?;
            let (speed, angle, lane) = (replies.take(speed)?, replies.take(angle)?, replies.take(lane)?);
            rows.push(format!("{step},{time},{id},{x},{y},{speed},{angle},{lane}"));
        }
    }
    client.close().await?;
    Ok(rows)
}
