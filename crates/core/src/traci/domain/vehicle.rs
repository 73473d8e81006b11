//! Vehicles (`traci.vehicle`), one line per variable.

use super::{Color, Domain, ToValue};
use crate::traci::codec::Value;
use crate::traci::constants::*;
use crate::{getters, setters};

pub const DOMAIN: Domain = Domain::VEHICLE;

getters! { DOMAIN;
    /// Ids of every vehicle in the network.
    id_list() -> Vec<String> = TRACI_ID_LIST;
    id_count() -> i32 = ID_COUNT;
    speed(id) -> f64 = VAR_SPEED;
    lateral_speed(id) -> f64 = VAR_SPEED_LAT;
    acceleration(id) -> f64 = VAR_ACCELERATION;
    /// The front bumper's centre, metres.
    position(id) -> (f64, f64) = VAR_POSITION;
    position3d(id) -> (f64, f64, f64) = VAR_POSITION3D;
    /// Navigational degrees: 0 is north, clockwise.
    angle(id) -> f64 = VAR_ANGLE;
    road_id(id) -> String = VAR_ROAD_ID;
    lane_id(id) -> String = VAR_LANE_ID;
    lane_index(id) -> i32 = VAR_LANE_INDEX;
    lane_position(id) -> f64 = VAR_LANEPOSITION;
    length(id) -> f64 = VAR_LENGTH;
    width(id) -> f64 = VAR_WIDTH;
    type_id(id) -> String = VAR_TYPE;
    route_id(id) -> String = VAR_ROUTE_ID;
    /// The edges of the vehicle's route.
    route(id) -> Vec<String> = VAR_EDGES;
    route_index(id) -> i32 = VAR_ROUTE_INDEX;
    max_speed(id) -> f64 = VAR_MAXSPEED;
    allowed_speed(id) -> f64 = VAR_ALLOWED_SPEED;
    speed_mode(id) -> i32 = VAR_SPEEDSETMODE;
    lane_change_mode(id) -> i32 = VAR_LANECHANGE_MODE;
    /// Distance driven since departure, metres.
    distance(id) -> f64 = VAR_DISTANCE;
    waiting_time(id) -> f64 = VAR_WAITING_TIME;
    signals(id) -> i32 = VAR_SIGNALS;
    color(id) -> Color = VAR_COLOR;
    accel(id) -> f64 = VAR_ACCEL;
    decel(id) -> f64 = VAR_DECEL;
    parameter(id, key: &str) -> String = VAR_PARAMETER;
}

setters! { DOMAIN;
    /// Holds this speed (within the speed mode's limits) until set to -1.
    set_speed(id, speed: f64) = VAR_SPEED;
    /// SUMO's speed-mode bit field (e.g. 32: every safety check off).
    set_speed_mode(id, mode: i32) = VAR_SPEEDSETMODE;
    set_lane_change_mode(id, mode: i32) = VAR_LANECHANGE_MODE;
    /// Changes to lane `lane` of the current edge and stays there for `duration` seconds.
    change_lane(id, lane: i8, duration: f64) = CMD_CHANGELANE;
    /// Slows down (or speeds up) linearly to `speed` over `duration` seconds.
    slow_down(id, speed: f64, duration: f64) = CMD_SLOWDOWN;
    move_to_xy(id, edge: &str, lane: i32, x: f64, y: f64, angle: f64, keep_route: i8, match_threshold: f64) = MOVE_TO_XY;
    /// Adds a vehicle (SUMO's `add` with every field).
    add(id, vehicle: &AddVehicle) = ADD_FULL;
    remove(id, reason: i8) = REMOVE;
    set_route(id, edges: &[String]) = VAR_ROUTE;
    set_route_id(id, route: &str) = VAR_ROUTE_ID;
    set_type(id, vtype: &str) = VAR_TYPE;
    set_max_speed(id, speed: f64) = VAR_MAXSPEED;
    set_color(id, color: Color) = VAR_COLOR;
    set_parameter(id, key: &str, value: &str) = VAR_PARAMETER;
}

/// The fields of SUMO's `vehicle.add`, with its defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct AddVehicle {
    pub route: String,
    pub vtype: String,
    /// Seconds, or "now".
    pub depart: String,
    pub depart_lane: String,
    pub depart_pos: String,
    pub depart_speed: String,
    pub arrival_lane: String,
    pub arrival_pos: String,
    pub arrival_speed: String,
    pub from_taz: String,
    pub to_taz: String,
    pub line: String,
    pub person_capacity: i32,
    pub person_number: i32,
}

impl Default for AddVehicle {
    fn default() -> Self {
        let s = |v: &str| v.to_owned();
        AddVehicle {
            route: String::new(),
            vtype: s("DEFAULT_VEHTYPE"),
            depart: s("now"),
            depart_lane: s("first"),
            depart_pos: s("base"),
            depart_speed: s("0"),
            arrival_lane: s("current"),
            arrival_pos: s("max"),
            arrival_speed: s("current"),
            from_taz: String::new(),
            to_taz: String::new(),
            line: String::new(),
            person_capacity: 0,
            person_number: 0,
        }
    }
}

impl ToValue for &AddVehicle {
    fn to_value(&self) -> Value {
        let strings = [
            &self.route,
            &self.vtype,
            &self.depart,
            &self.depart_lane,
            &self.depart_pos,
            &self.depart_speed,
            &self.arrival_lane,
            &self.arrival_pos,
            &self.arrival_speed,
            &self.from_taz,
            &self.to_taz,
            &self.line,
        ];
        let mut items: Vec<Value> = strings.iter().map(|s| Value::String((*s).clone())).collect();
        items.extend([Value::Int(self.person_capacity), Value::Int(self.person_number)]);
        Value::Compound(items)
    }
}
