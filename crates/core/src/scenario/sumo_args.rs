//! The scenario's SUMO command line: its network, demand and vehicle types, step length,
//! density and extra options, with the episode's SUMO seed.

use super::LoadedScenario;
use crate::sumo::args::{Inputs, SumoArgs};

impl LoadedScenario {
    /// The command line of this scenario with SUMO seed `seed` (the vehicle-type file carries
    /// the anomalous share, see [`LoadedScenario::sumo_additional`]).
    pub fn sumo_args(&self, seed: u64) -> SumoArgs {
        let s = &self.scenario;
        SumoArgs {
            inputs: Inputs::Files {
                net: s.sumo.net.clone(),
                routes: s.sumo.routes.clone(),
                additional: self.sumo_additional.clone(),
            },
            step_length_s: s.sumo.step_length_s,
            seed,
            scale: s.traffic.density,
            extra: s.sumo.extra_args.clone(),
        }
    }
}
