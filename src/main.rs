use std::process::ExitCode;

use clap::Parser;
use tracing_subscriber::EnvFilter;

use cosim::cli::{self, Cli};

fn main() -> ExitCode {
    let cli = Cli::parse();
    // cosim's networks are small: on a few shared cores libtorch's OpenMP threads spin
    // against each other and make each step 40-100 times slower than one thread.
    tch::set_num_threads(1);
    cosim::interrupt::install();
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(cli.log_filter()));
    tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).with_target(false).init();
    match cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
