//! The one integration-test binary (tch and polars link slowly: one binary, one link).
//! Tests that need SUMO run the real `sumo` from the set-up and fail when it is missing.

mod agent_nets;
mod backends;
mod cli;
mod collision_causes;
mod config;
mod docs;
mod dqn_step;
mod env;
mod episodes_table;
mod eval;
mod junctions;
mod layers;
mod learners;
mod library;
mod nets;
mod observation;
mod output_files;
mod policy_file;
mod pool;
mod render;
mod report;
mod report_figure;
mod safety;
mod scenarios;
mod study_learners;
mod support;
mod sweep;
mod traci_codec;
mod traci_fake;
mod traci_sumo;
mod train;
mod view;
