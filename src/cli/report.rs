//! `cosim report`: the study's tables from any number of run folders or sweep outputs
//! (every `episodes.parquet` below them), as `summary.md` and `summary.parquet`, and its
//! pictures in `plots/` (training curves per scenario, test rates).

use std::path::PathBuf;

use crate::metrics::report::{find_tables, read_tables, summarize, summary_markdown, write_summary};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Run folders, sweep folders or episodes.parquet files.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Where summary.md and summary.parquet go [default: <first input>/report].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let tables = find_tables(&args.inputs);
    anyhow::ensure!(
        !tables.is_empty(),
        "no episodes.parquet under {}: pass run folders of cosim train/eval or their sweeps",
        args.inputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
    );
    let read = read_tables(&tables)?;
    // A table of another tool, or written before a column was added: its missing columns are
    // read as empty, and said once per file.
    for (path, table) in read.iter().filter(|(_, t)| !t.missing.is_empty()) {
        println!("{}: no column {} (read as empty)", path.display(), table.missing.join(", "));
    }
    // The training curves need the training episodes too: every table, whole.
    let all: Vec<_> = read.into_iter().flat_map(|(_, t)| t.records).collect();
    let tested = all.iter().filter(|r| r.phase == "test").count();
    anyhow::ensure!(tested > 0, "{} episodes tables read, but none holds test episodes (phase test)", tables.len());
    let rows = summarize(&all);
    let out = args.out.unwrap_or_else(|| {
        let first = &args.inputs[0];
        if first.is_dir() { first.join("report") } else { first.with_file_name("report") }
    });
    write_summary(&out, &rows)?;
    let pictures = crate::metrics::plots::draw_all(&out.join("plots"), &all, &rows)?;
    print!("{}", summary_markdown(&rows));
    println!("\nplots: {}", pictures.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "));
    println!("\n{} test episodes from {} tables; summary.md and summary.parquet in {}", tested, tables.len(), out.display());
    Ok(())
}
