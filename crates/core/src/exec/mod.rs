//! Where work runs: which CPU a thread (and the processes it starts) stays on ([`cpu`]),
//! child processes that die with cosim ([`child`]), and pools of persistent threads, one a
//! CPU, each owning a member ([`pool`]). Every placement decision of the project is made here;
//! the layers below (TraCI, SUMO processes) know nothing of CPUs: a process a thread starts
//! inherits that thread's CPU.

pub mod child;
pub mod cpu;
pub mod pool;

pub use pool::Pool;
