//! sumo-gui's views (`traci.gui`), one line per variable. Only a sumo-gui server answers.

use super::Domain;
use crate::traci::constants::*;
use crate::{getters, setters};

pub const DOMAIN: Domain = Domain::GUI;

/// The id of sumo-gui's first view.
pub const DEFAULT_VIEW: &str = "View #0";

getters! { DOMAIN;
    id_list() -> Vec<String> = TRACI_ID_LIST;
    zoom(id) -> f64 = VAR_VIEW_ZOOM;
    offset(id) -> (f64, f64) = VAR_VIEW_OFFSET;
    schema(id) -> String = VAR_VIEW_SCHEMA;
    boundary(id) -> Vec<(f64, f64)> = VAR_VIEW_BOUNDARY;
}

setters! { DOMAIN;
    set_zoom(id, zoom: f64) = VAR_VIEW_ZOOM;
    set_offset(id, offset: (f64, f64)) = VAR_VIEW_OFFSET;
    set_schema(id, schema: &str) = VAR_VIEW_SCHEMA;
    /// Keeps the view centred on a vehicle.
    track_vehicle(id, vehicle: &str) = VAR_TRACK_VEHICLE;
    screenshot(id, file: &str, width: i32, height: i32) = VAR_SCREENSHOT;
}
