//! The study's protocol as a library: the seeds of training and test episodes
//! ([`seeds`]), run folders ([`folder`], [`manifest`]), the training loops ([`train`]) and
//! the record they keep (`book`: episodes, budget, the checkpoint rule), the test protocol
//! ([`eval`]), a whole job of training then testing ([`job`]), and sweeps of
//! jobs ([`sweep`]). The command line calls these and prints.
//!
//! The study's test protocol on a scenario, from Rust (what `cosim eval` does): `program` is
//! the cosim binary, which the prefetching simulation's worker process runs.
//!
//! ```no_run
//! use cosim::agent::baseline::Baseline;
//! use cosim::agent::policy::Policy;
//! use cosim::backend::BackendKind;
//! use cosim::run::eval::{Protocol, evaluate, summary};
//! use cosim::scenario::Scenario;
//!
//! # fn main() -> anyhow::Result<()> {
//! let scenario = Scenario::load("scenarios/intersection.toml".as_ref(), &[])?;
//! let protocol = Protocol::new(10, 100, 1)?; // 10 trials × 100 episodes, run seed 1
//! let mut policy = Policy::Baseline(Baseline::Idle);
//! let program = std::path::Path::new("target/release/cosim");
//! let out = std::path::Path::new("results/idle");
//! let done = evaluate(scenario, &mut policy, &protocol, BackendKind::Libsumo, out, program)?;
//! println!("{}", summary("idle", "intersection", &protocol, BackendKind::Libsumo, &done.records));
//! # Ok(())
//! # }
//! ```

mod book;
pub mod eval;
pub mod folder;
pub mod job;
pub mod manifest;
pub mod seeds;
pub mod sweep;
pub mod train;
