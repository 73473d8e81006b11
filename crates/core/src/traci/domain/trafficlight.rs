//! Traffic lights (`traci.trafficlight`), one line per variable.

use super::Domain;
use crate::getters;
use crate::traci::constants::*;

pub const DOMAIN: Domain = Domain::TRAFFICLIGHT;

getters! { DOMAIN;
    id_list() -> Vec<String> = TRACI_ID_LIST;
    /// One letter per link (`G`, `g`, `y`, `r`, ...), in link-index order.
    red_yellow_green_state(id) -> String = TL_RED_YELLOW_GREEN_STATE;
    phase(id) -> i32 = TL_CURRENT_PHASE;
    program(id) -> String = TL_CURRENT_PROGRAM;
    /// The simulation time of the next switch, seconds.
    next_switch(id) -> f64 = TL_NEXT_SWITCH;
}
