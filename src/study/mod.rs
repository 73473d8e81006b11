//! The study's protocol as a library: the seeds of training and test episodes
//! ([`seeds`], from the simulation side), run folders ([`folder`], [`manifest`]), the training
//! loops ([`train`]) and the record they keep (`book`: episodes, budget, checkpoints),
//! the test protocol with cosim's policies ([`eval`]), a whole job of training then testing
//! ([`job`]), sweeps of jobs ([`sweep`]), which of their cells a process runs ([`shard`]) and
//! the lease that keeps a cell to one runner ([`lease`]),
//! the calibration of a made scenario ([`calibrate`]) and the check that pool starts measure
//! what warm-up starts do ([`starts`]). The command line calls these and
//! prints.
//!
//! `tests/it/library.rs` runs the study's test protocol from Rust, as a user of the crate
//! would write it (what `cosim eval` does): `Scenario::load`, `Protocol::new`, a `Policy`,
//! `evaluate` and `summary`. Worker processes run the cosim binary, whose path these calls
//! take.

mod book;
mod error;
pub use error::StudyError;
pub mod calibrate;
pub mod eval;
pub mod folder;
pub mod job;
pub mod lease;
pub mod manifest;
pub use cosim_core::env::seeds;
pub mod shard;
pub mod starts;
pub mod sweep;
pub mod train;
