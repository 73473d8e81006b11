//! `cosim worker` (hidden): one backend in this process, serving the parent that started it
//! over stdin/stdout (see `backend::worker`).

use crate::backend::BackendKind;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[arg(long, value_enum)]
    pub backend: BackendKind,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    crate::backend::worker::run_worker(args.backend)?;
    Ok(())
}
