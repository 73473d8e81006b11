//! TraCI's control commands (getVersion, simulationStep, load, setOrder, close): no domain of
//! their own, but plain commands like the others.

use bytes::BufMut;

use super::{Command, Expect};
use crate::traci::codec::{self, Reader, Value};
use crate::traci::constants::*;

/// getVersion; its response body is the API version and SUMO's version text.
pub fn get_version() -> Command {
    Command::raw(CMD_GETVERSION, Expect::Response(CMD_GETVERSION), |_| {})
}

pub fn decode_version(r: &mut Reader<'_>) -> Result<(i32, String), codec::DecodeError> {
    Ok((r.int()?, r.string()?))
}

/// simulationStep to `target_time` seconds (0: one step).
pub fn simulation_step(target_time: f64) -> Command {
    Command::raw(CMD_SIMSTEP, Expect::Step, |b| b.put_f64(target_time))
}

/// load: a new simulation from SUMO's command-line options.
pub fn load(args: &[String]) -> Command {
    Command::raw(CMD_LOAD, Expect::Status, |b| {
        codec::put_value(b, &Value::StringList(args.to_vec()))
    })
}

pub fn set_order(order: i32) -> Command {
    Command::raw(CMD_SETORDER, Expect::Status, |b| b.put_i32(order))
}

pub fn close() -> Command {
    Command::raw(CMD_CLOSE, Expect::Status, |_| {})
}
