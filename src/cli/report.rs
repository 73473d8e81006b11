//! `cosim report`: the study's tables from any number of run folders or sweep outputs
//! (every `episodes.parquet` below them), as `summary.md` and `summary.parquet`, and its
//! pictures in `plots/` (training curves per scenario, test rates).

use std::path::PathBuf;

use crate::metrics::report::{Report, report, summary_markdown};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Run folders, sweep folders or episodes.parquet files.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Where summary.md, summary.parquet and collision_kinds.parquet go [default: <first input>/report].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    print_report(&report(&args.inputs, args.out.as_deref())?);
    Ok(())
}

/// The report as `cosim report` prints it (also after `cosim run`).
pub fn print_report(report: &Report) {
    // A table of another tool, or written before a column was added: its missing columns are
    // read as empty, and said once per file.
    for (path, missing) in report.tables.iter().filter(|(_, m)| !m.is_empty()) {
        println!("{}: no column {} (read as empty)", path.display(), missing.join(", "));
    }
    print!("{}", summary_markdown(&report.rows));
    println!(
        "\nplots: {}",
        report.pictures.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
    );
    println!(
        "\n{} test episodes from {} tables; summary.md, summary.parquet and collision_kinds.parquet in {}",
        report.test_episodes,
        report.tables.len(),
        report.out.display()
    );
}
