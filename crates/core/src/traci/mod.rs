//! A native async TraCI client (tokio). It knows nothing of RL.
//!
//! Layers, each testable alone: [`codec`] (sans-IO bytes ↔ values and commands),
//! [`connection`] (framed TCP, one round trip per message), [`client`] (handshake, step,
//! load, batches, subscriptions), [`domain`] (one table line per variable) and
//! [`constants`] (SUMO's ids, generated from TraCIConstants.h).

pub mod client;
pub mod codec;
pub mod connection;
pub mod constants;
pub mod domain;
pub mod error;

pub use client::{Batch, Client, ConnectOptions, Replies, Slot};
pub use codec::Value;
pub use domain::{Domain, Filter, Get, Set, Subscription};
pub use error::{CommandError, Error, FatalError};
