//! The study's protocol as a library: the seeds of training and test episodes
//! ([`seeds`]), run folders ([`folder`], [`manifest`]), the training loops ([`train`]) and the record
//! they keep (`book`: episodes, budget, the checkpoint rule), the
//! test protocol ([`eval`]), a whole job of training then testing ([`job`]), and sweeps of
//! jobs ([`sweep`]). The command line calls these and prints.

mod book;
pub mod eval;
pub mod folder;
pub mod job;
pub mod manifest;
pub mod seeds;
pub mod sweep;
pub mod train;
