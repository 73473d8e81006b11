//! cosim: a co-simulation bridge between Eclipse SUMO and deep reinforcement learning, for
//! measuring how safe a learned driving policy is at a road junction.
//!
//! # Layout
//!
//! - [`cli`]: the command line, one module per subcommand (`cosim check`, ...).
//! - [`config`]: TOML files with `--set` overrides and errors that name file, line and key.
//! - [`scenario`]: a scenario file — network, demand, ego route and goal, horizon, actions,
//!   reward, observation — validated against its network.
//! - [`sumo`]: SUMO's programs, the one builder of SUMO command lines ([`sumo::SumoArgs`]),
//!   network and demand files, headless runs.
//! - [`traci`]: the native async TraCI client (codec, connection, client, domain tables).
//! - [`backend`]: trait `Backend` over TraCI and libsumo, worker processes, vectors of
//!   simulations.
//! - [`env`]: `JunctionEnv`, the gymnasium-shaped environment (actions, observation, reward,
//!   outcomes).
//! - [`agent`]: policies — baselines, the study's networks and learners, checkpoints.
//! - [`train`]: the environment ↔ learner loop and run folders.
//! - [`sweep`]: grids of runs, resumable and shardable.
//! - [`metrics`]: episode records and `episodes.parquet`.
//! - [`render`]: episode pictures with attention lines.
//! - [`bench`]: the speed figures of `cosim bench`, side by side.
//! - [`pool`]: persistent threads pinned to CPUs, each owning one member (a backend, an
//!   environment), for vectors of simulations and of environments.
//! - [`atomic_file`]: output files written whole or not at all.
//! - [`progress`]: the progress of long work: a bar on a terminal, plain log lines elsewhere.
//!
//! # Data flow
//!
//! `scenarios/X.toml` + `--set` → [`config`] → [`scenario::Scenario`] → [`sumo::SumoArgs`] →
//! [`backend::Backend`] (TraCI | libsumo, in-process or in a worker) → [`env::JunctionEnv`] →
//! [`agent`] (a learner, driven by [`train`]) → [`metrics`] (`episodes.parquet`).

pub mod agent;
pub mod atomic_file;
pub mod backend;
pub mod bench;
pub mod cli;
pub mod config;
pub mod env;
pub mod interrupt;
pub mod manifest;
pub mod metrics;
pub mod pool;
pub mod progress;
pub mod render;
pub mod scenario;
pub mod sumo;
pub mod sweep;
pub mod traci;
pub mod train;
