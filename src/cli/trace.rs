//! `cosim trace`: every vehicle's state at every step of a simulation, as CSV, with the exact
//! SUMO arguments beside it, so that any other client or backend can replay the same run and
//! be compared value for value.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context;

use crate::atomic_file::write_atomically;
use crate::backend::traci::TraciBackend;
use crate::backend::{Backend, BackendKind, Control};
use crate::env::EGO_SPEED_MODE;
use crate::env::action::EGO;
use crate::sumo::SumoArgs;
use crate::sumo::args::DEFAULT_STEP_LENGTH_S;
use crate::traci::ConnectOptions;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The SUMO configuration to run.
    #[arg(long, value_name = "FILE", required_unless_present = "connect")]
    pub sumocfg: Option<PathBuf>,
    /// Trace a SUMO that is already running (e.g. `sumo-gui -c X.sumocfg --remote-port 8813`)
    /// over TraCI instead of starting one; no arguments file is written then.
    #[arg(long, value_name = "HOST:PORT", conflicts_with_all = ["sumocfg", "backend"])]
    pub connect: Option<std::net::SocketAddr>,
    /// With --connect: how long to wait for the server to answer TraCI's version handshake
    /// once it accepted the connection, seconds. A SUMO serving TraCI answers at once; one
    /// started with --num-clients N answers only when all N clients are connected [default: 5].
    #[arg(long, value_name = "SECS", requires = "connect", conflicts_with = "sumocfg")]
    pub timeout: Option<f64>,
    /// SUMO's random seed.
    #[arg(long, default_value_t = 42)]
    pub seed: u64,
    /// How many simulation steps to record.
    #[arg(long, default_value_t = 1000)]
    pub steps: u64,
    /// The CSV to write; the SUMO arguments go beside it as <stem>.sumo-args.txt.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    #[arg(long, value_enum, default_value_t = BackendKind::Traci)]
    pub backend: BackendKind,
    /// Also drive an ego vehicle under TraCI control along these edges (comma-separated): it
    /// is inserted at the first step, keeps its acceleration limits but ignores safe speeds
    /// and right of way (speed mode 38), and is told a new speed (0, 4.5, 9 m/s in turn) every
    /// second until it arrives.
    #[arg(long, value_name = "EDGES", value_delimiter = ',')]
    pub ego_route: Vec<String>,
    /// The ego's departure position on its first edge, metres.
    #[arg(long, default_value_t = 0.0)]
    pub ego_depart_pos: f64,
}

/// The header of a trace file.
pub const HEADER: &str = "step,time,id,x,y,speed,angle,lane";

/// The arguments file that goes beside `csv`: `trace.csv` → `trace.sumo-args.txt`.
pub fn args_path(csv: &Path) -> PathBuf {
    let stem = csv.file_stem().and_then(|s| s.to_str()).unwrap_or("trace");
    csv.with_file_name(format!("{stem}.sumo-args.txt"))
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let (mut backend, sumo_args): (Box<dyn Backend>, _) = match (&args.sumocfg, args.connect) {
        (Some(path), _) => {
            anyhow::ensure!(path.is_file(), "--sumocfg {}: no such file", path.display());
            // Absolute, so that the recorded arguments replay from any directory.
            let sumo_args = SumoArgs::for_config(&std::fs::canonicalize(path)?, args.seed);
            let mut backend = args.backend.open()?;
            backend.load(&sumo_args).context("starting SUMO")?;
            (backend, Some(sumo_args))
        }
        (None, Some(addr)) => {
            let mut options = ConnectOptions::default();
            if let Some(timeout) = args.timeout {
                anyhow::ensure!(
                    timeout.is_finite() && timeout > 0.0,
                    "--timeout {timeout}: not a positive duration"
                );
                options.handshake_timeout = Duration::from_secs_f64(timeout);
            }
            (Box::new(TraciBackend::connect(addr, options)?), None)
        }
        (None, None) => unreachable!("clap requires --sumocfg or --connect"),
    };
    let rows = trace(backend.as_mut(), &args)?;
    backend.close()?;
    if let Some(sumo_args) = &sumo_args {
        write_atomically(&args_path(&args.out), |w| {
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
    tracing::info!(
        "{} rows over {} steps written to {}",
        rows.len(),
        args.steps,
        args.out.display()
    );
    Ok(())
}

fn trace(backend: &mut dyn Backend, args: &Args) -> anyhow::Result<Vec<String>> {
    let steps_per_second = (1.0 / DEFAULT_STEP_LENGTH_S).round() as u64;
    let mut rows = Vec::new();
    let mut ego_driving = !args.ego_route.is_empty();
    for step in 1..=args.steps {
        if crate::interrupt::requested() {
            tracing::warn!("interrupted after {} steps: writing what was recorded", step - 1);
            break;
        }
        if ego_driving {
            backend.apply(&ego_controls(step, steps_per_second, args))?;
        }
        let report = backend.step(step as f64 * DEFAULT_STEP_LENGTH_S)?;
        ego_driving &= !report.arrived.iter().any(|id| id == EGO);
        for v in backend.vehicles()? {
            rows.push(format!(
                "{step},{},{},{},{},{},{},{}",
                report.time, v.id, v.x, v.y, v.speed, v.angle, v.lane
            ));
        }
    }
    Ok(rows)
}

/// The scripted ego of `--ego-route`: inserted before the first step, then a new target speed
/// every second.
fn ego_controls(step: u64, steps_per_second: u64, args: &Args) -> Vec<Control> {
    const SPEEDS: [f64; 3] = [0.0, 4.5, 9.0];
    let id = EGO.to_owned();
    match step {
        1 => vec![Control::AddVehicle {
            id: id.clone(),
            route: args.ego_route.clone(),
            vtype: "DEFAULT_VEHTYPE".into(),
            depart_lane: "best".into(),
            depart_pos: args.ego_depart_pos,
            depart_speed: 0.0,
        }],
        2 => vec![
            Control::SetSpeedMode { id, mode: EGO_SPEED_MODE },
            Control::SetSpeed { id: EGO.into(), speed: SPEEDS[2] },
        ],
        s if s % steps_per_second == 0 => {
            vec![Control::SetSpeed {
                id,
                speed: SPEEDS[(s / steps_per_second) as usize % SPEEDS.len()],
            }]
        }
        _ => Vec::new(),
    }
}
