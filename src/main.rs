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
    let filter =
        EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(cli.log_filter()));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        // Colours on a terminal only, and not there where NO_COLOR asks (no-color.org): a
        // log file (a sweep cell's, Slurm's) stays plain text.
        .with_ansi(
            std::io::IsTerminal::is_terminal(&std::io::stderr())
                && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty()),
        )
        .with_target(false)
        .init();
    match cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.chain().any(|cause| cause.is::<cosim::interrupt::Interrupted>()) => {
            eprintln!("{e}; run the same command again to continue");
            ExitCode::from(cosim::interrupt::EXIT_INTERRUPTED)
        }
        Err(e) => {
            eprintln!("error: {}", describe(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes, joined by ": ", leaving out a cause that the message before it
/// already ends with (library errors often quote their source).
fn describe(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain().map(ToString::to_string) {
        if !text.ends_with(&cause) {
            text += &if text.is_empty() { cause } else { format!(": {cause}") };
        }
    }
    text
}
