//! `cosim sweep FILE --out DIR [--jobs N] [--shard I/N]`: the cells of a sweep file, each
//! trained and tested, resumable (see `sweep`). Then `cosim report DIR` makes the tables.

use std::path::PathBuf;

use anyhow::Context;

use crate::progress::Progress;
use crate::study::sweep::{self, Shard};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The sweep file (e.g. scenarios/quick.toml, scenarios/paper.toml).
    pub file: PathBuf,
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Cells run at once (each in processes of its own).
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Run only shard I of N (0-based) [default: from a Slurm array task
    /// ((SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN) / SLURM_ARRAY_TASK_STEP of
    /// SLURM_ARRAY_TASK_COUNT) or a Kubernetes indexed Job (JOB_COMPLETION_INDEX of
    /// COSIM_SHARD_COUNT), else every cell].
    #[arg(long, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// Run this one cell here (how the sweep runs each cell, in a child process).
    #[arg(long, value_name = "ID", hide = true)]
    pub cell: Option<String>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    crate::interrupt::install_stop_signals();
    let (spec, cells) = sweep::load(&args.file)?;
    let shard = match args.shard {
        Some(shard) => Some(shard),
        None => Shard::from_environment()?,
    };
    let program = std::env::current_exe().context("locating the cosim binary")?;
    if let Some(id) = &args.cell {
        let cell = cells
            .iter()
            .find(|c| &c.id == id)
            .with_context(|| format!("{}: no cell {id}", args.file.display()))?;
        return Ok(sweep::run_cell(&spec, cell, &args.out.join("cells").join(id), &program)?);
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let template = "sweep [{bar:30}] {pos}/{len} cells, elapsed {elapsed}, eta {eta}";
    let bar = Progress::new(cells.len() as u64, "sweep", "cells", template);
    let ran = sweep::run(&program, &args.file, &cells, &args.out, args.jobs, shard, &bar)?;
    bar.finish_and_clear();
    let done = cells.iter().filter(|c| sweep::is_done(&args.out, c)).count();
    println!(
        "{ran} cells run now, {done} of {} done{}; `cosim report {}` makes the tables",
        cells.len(),
        shard.map(|s| format!(" (shard {}/{})", s.index, s.count)).unwrap_or_default(),
        args.out.display()
    );
    Ok(())
}
