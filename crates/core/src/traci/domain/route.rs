//! Routes (`traci.route`), one line per variable.

use super::Domain;
use crate::traci::constants::*;
use crate::{getters, setters};

pub const DOMAIN: Domain = Domain::ROUTE;

getters! { DOMAIN;
    id_list() -> Vec<String> = TRACI_ID_LIST;
    edges(id) -> Vec<String> = VAR_EDGES;
    parameter(id, key: &str) -> String = VAR_PARAMETER;
}

setters! { DOMAIN;
    /// Adds a route with these edges.
    add(id, edges: &[String]) = ADD;
    set_parameter(id, key: &str, value: &str) = VAR_PARAMETER;
}
