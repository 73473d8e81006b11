//! Vehicle types (`traci.vehicletype`), one line per variable.

use super::{Color, Domain};
use crate::traci::constants::*;
use crate::{getters, setters};

pub const DOMAIN: Domain = Domain::VEHICLETYPE;

getters! { DOMAIN;
    id_list() -> Vec<String> = TRACI_ID_LIST;
    length(id) -> f64 = VAR_LENGTH;
    width(id) -> f64 = VAR_WIDTH;
    min_gap(id) -> f64 = VAR_MINGAP;
    max_speed(id) -> f64 = VAR_MAXSPEED;
    accel(id) -> f64 = VAR_ACCEL;
    decel(id) -> f64 = VAR_DECEL;
    emergency_decel(id) -> f64 = VAR_EMERGENCY_DECEL;
    /// The driver imperfection sigma.
    imperfection(id) -> f64 = VAR_IMPERFECTION;
    tau(id) -> f64 = VAR_TAU;
    speed_factor(id) -> f64 = VAR_SPEED_FACTOR;
    speed_deviation(id) -> f64 = VAR_SPEED_DEVIATION;
    vehicle_class(id) -> String = VAR_VEHICLECLASS;
    impatience(id) -> f64 = VAR_IMPATIENCE;
    color(id) -> Color = VAR_COLOR;
    parameter(id, key: &str) -> String = VAR_PARAMETER;
}

setters! { DOMAIN;
    /// Copies type `id` as a new type `new_id`.
    copy(id, new_id: &str) = COPY;
    set_length(id, length: f64) = VAR_LENGTH;
    set_width(id, width: f64) = VAR_WIDTH;
    set_min_gap(id, gap: f64) = VAR_MINGAP;
    set_max_speed(id, speed: f64) = VAR_MAXSPEED;
    set_accel(id, accel: f64) = VAR_ACCEL;
    set_decel(id, decel: f64) = VAR_DECEL;
    set_emergency_decel(id, decel: f64) = VAR_EMERGENCY_DECEL;
    set_imperfection(id, sigma: f64) = VAR_IMPERFECTION;
    set_tau(id, tau: f64) = VAR_TAU;
    set_speed_factor(id, factor: f64) = VAR_SPEED_FACTOR;
    set_speed_deviation(id, deviation: f64) = VAR_SPEED_DEVIATION;
    set_vehicle_class(id, class: &str) = VAR_VEHICLECLASS;
    set_impatience(id, impatience: f64) = VAR_IMPATIENCE;
    set_color(id, color: Color) = VAR_COLOR;
    set_parameter(id, key: &str, value: &str) = VAR_PARAMETER;
}
