//! Lanes (`traci.lane`), one line per variable.

use super::Domain;
use crate::traci::constants::*;
use crate::{getters, setters};

pub const DOMAIN: Domain = Domain::LANE;

getters! { DOMAIN;
    id_list() -> Vec<String> = TRACI_ID_LIST;
    length(id) -> f64 = VAR_LENGTH;
    max_speed(id) -> f64 = VAR_MAXSPEED;
    width(id) -> f64 = VAR_WIDTH;
    edge_id(id) -> String = LANE_EDGE_ID;
    shape(id) -> Vec<(f64, f64)> = VAR_SHAPE;
    vehicle_ids(id) -> Vec<String> = LAST_STEP_VEHICLE_ID_LIST;
    vehicle_number(id) -> i32 = LAST_STEP_VEHICLE_NUMBER;
    mean_speed(id) -> f64 = LAST_STEP_MEAN_SPEED;
    parameter(id, key: &str) -> String = VAR_PARAMETER;
}

setters! { DOMAIN;
    set_max_speed(id, speed: f64) = VAR_MAXSPEED;
    set_parameter(id, key: &str, value: &str) = VAR_PARAMETER;
}
