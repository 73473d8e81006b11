//! Edges (`traci.edge`), one line per variable.

use super::Domain;
use crate::traci::constants::*;
use crate::{getters, setters};

pub const DOMAIN: Domain = Domain::EDGE;

getters! { DOMAIN;
    id_list() -> Vec<String> = TRACI_ID_LIST;
    lane_number(id) -> i32 = VAR_LANE_INDEX;
    vehicle_ids(id) -> Vec<String> = LAST_STEP_VEHICLE_ID_LIST;
    vehicle_number(id) -> i32 = LAST_STEP_VEHICLE_NUMBER;
    mean_speed(id) -> f64 = LAST_STEP_MEAN_SPEED;
    travel_time(id) -> f64 = VAR_CURRENT_TRAVELTIME;
    parameter(id, key: &str) -> String = VAR_PARAMETER;
}

setters! { DOMAIN;
    set_max_speed(id, speed: f64) = VAR_MAXSPEED;
    set_parameter(id, key: &str, value: &str) = VAR_PARAMETER;
}
