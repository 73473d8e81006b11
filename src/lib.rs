//! cosim: a co-simulation bridge between Eclipse SUMO and deep reinforcement learning, for
//! measuring how safe a learned driving policy is at a road junction.
//!
//! # Layout
//!
//! From the top layer down; a module uses only the modules listed after it (the test
//! `layers` holds the code to this order):
//!
//! - [`cli`]: the command line, one module per subcommand: `Args` → one library call → print.
//! - [`bench`]: the speed figures of `cosim bench`, side by side, on the library's own
//!   environment, episode start and policies.
//! - [`run`]: the study's protocol: training and test seeds, run folders, the training loops,
//!   the test protocol, jobs (train then test) and sweeps of them.
//! - [`render`]: episode pictures with attention lines.
//! - [`agent`]: policies — baselines, the study's networks and learners, checkpoints, networks
//!   trained elsewhere (ONNX, TorchScript), and [`agent::policy::Policy`], what chooses
//!   actions in tests, pictures and benchmarks.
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
//! - [`interrupt`]: Ctrl-C as a request to stop after the current episode.
//! - [`progress`]: the progress of long work: a bar on a terminal, plain log lines elsewhere.
//!
//! # Data flow
//!
//! `scenarios/X.toml` + `--set` → [`config`] → [`scenario::LoadedScenario`] →
//! [`sumo::SumoArgs`] → [`backend::Backend`] (TraCI | libsumo | native, in-process or in a
//! worker) → [`env::JunctionEnv`] → [`agent`] (a learner, driven by [`run::train`]) → [`metrics`]
//! (`episodes.parquet`).

pub mod agent;
pub mod atomic_file;
pub mod backend;
pub mod bench;
pub mod cli;
pub mod config;
pub mod env;
pub mod exec;
pub mod interrupt;
pub mod metrics;
pub mod progress;
pub mod render;
pub mod run;
pub mod scenario;
pub mod sumo;
pub mod traci;
