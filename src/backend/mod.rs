//! Simulation backends. Today: the embedded Python interpreter that hosts SUMO's `libsumo`
//! module in-process ([`python`]).

pub mod python;
