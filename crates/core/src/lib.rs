//! cosim-core: the simulation side of cosim — SUMO, its TraCI client and in-process backends,
//! scenarios, the junction environment, the study's test protocol and its episode tables —
//! without libtorch. The `cosim` crate (learners, the command line) and the Python package's
//! extension are built on it.
//!
//! # Layout
//!
//! From the top layer down; a module uses only the modules listed after it (the test
//! `layers` holds the code to this order):
//!
//! - [`protocol`]: the study's test protocol for any player: its seeds, the episodes it plays,
//!   its table row, the run folder's manifest.
//! - [`render`]: episode pictures drawn from above — the network's lanes, every vehicle, the
//!   ego's route, attention lines — to GIFs, PNG/SVG frames or RGB buffers.
//! - [`metrics`]: episode records and `episodes.parquet`, rates, statistics, the study's
//!   tables and plots.
//! - [`env`]: `JunctionEnv`, the gymnasium-shaped environment (its one episode start,
//!   actions, observation, reward, outcomes), prefetching, vectors of it, and traces.
//! - [`backend`]: trait `Backend` over TraCI, libsumo and SUMO's C++ library, worker
//!   processes, vectors of simulations.
//! - [`traci`]: the native async TraCI client (codec, connection, client, domain tables).
//! - [`scenario`]: a scenario file — network, demand, ego route and goal, horizon, actions,
//!   reward, observation — validated against its network; builds its SUMO command line.
//! - [`sumo`]: SUMO's programs, the one builder of SUMO command lines ([`sumo::SumoArgs`]),
//!   network and demand files, SUMO processes, headless runs.
//! - [`config`]: TOML files with `--set` overrides and errors that name file, line and key.
//! - [`exec`]: where work runs: CPU placement, child processes that die with cosim, pools of
//!   pinned threads.
//! - [`atomic_file`]: output files written whole or not at all.
//! - [`interrupt`]: Ctrl-C, SIGTERM and SIGUSR1 as requests to stop after the current
//!   episode.
//! - [`progress`]: the progress of long work: a bar on a terminal, plain log lines elsewhere.
//!
//! # Data flow
//!
//! `scenarios/X.toml` + `--set` → [`config`] → [`scenario::LoadedScenario`] →
//! [`sumo::SumoArgs`] → [`backend::Backend`] (TraCI | libsumo | native, in-process or in a
//! worker) → [`env::JunctionEnv`] → a player → [`metrics`] (`episodes.parquet`).

pub mod atomic_file;
pub mod backend;
pub mod config;
pub mod env;
pub mod exec;
pub mod interrupt;
pub mod metrics;
pub mod progress;
pub mod protocol;
pub mod render;
pub mod scenario;
pub mod sumo;
pub mod traci;
