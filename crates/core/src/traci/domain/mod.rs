//! TraCI's domains (vehicle, simulation, route, ...) as tables: each variable is one line in a
//! [`getters!`] or [`setters!`] table that names SUMO's variable id, and the macro writes the
//! function that builds the command. Commands are plain values ([`Get`], [`Set`]): the client
//! sends them alone or batched with others in one message.
//!
//! Names follow SUMO's Python client without `get`: `vehicle::speed(id)`,
//! `vehicle::set_speed(id, v)`, `simulation::time()`.

use std::marker::PhantomData;

use bytes::{BufMut, BytesMut};

use super::codec::{self, DecodeError, Reader, Value, put_string, put_value};
use super::constants::*;

pub mod control;
pub mod edge;
pub mod gui;
pub mod lane;
pub mod route;
pub mod simulation;
pub mod trafficlight;
pub mod vehicle;
pub mod vehicletype;

/// A TraCI domain, named by its get-variable command id; the other ids follow from it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Domain(pub u8);

impl Domain {
    pub const LANE: Domain = Domain(CMD_GET_LANE_VARIABLE);
    pub const VEHICLE: Domain = Domain(CMD_GET_VEHICLE_VARIABLE);
    pub const VEHICLETYPE: Domain = Domain(CMD_GET_VEHICLETYPE_VARIABLE);
    pub const ROUTE: Domain = Domain(CMD_GET_ROUTE_VARIABLE);
    pub const EDGE: Domain = Domain(CMD_GET_EDGE_VARIABLE);
    pub const GUI: Domain = Domain(CMD_GET_GUI_VARIABLE);
    pub const SIMULATION: Domain = Domain(CMD_GET_SIM_VARIABLE);
    pub const TRAFFICLIGHT: Domain = Domain(CMD_GET_TL_VARIABLE);

    pub const fn get(self) -> u8 {
        self.0
    }
    pub const fn get_response(self) -> u8 {
        self.0 + 0x10
    }
    pub const fn set(self) -> u8 {
        self.0 + 0x20
    }
    pub const fn subscribe(self) -> u8 {
        self.0 + 0x30
    }
    pub const fn subscribe_response(self) -> u8 {
        self.0 + 0x40
    }
    pub const fn subscribe_context(self) -> u8 {
        self.0 - 0x20
    }
    pub const fn subscribe_context_response(self) -> u8 {
        self.0 - 0x10
    }
}

/// What follows a command's status in the reply.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Expect {
    /// Nothing.
    Status,
    /// One response command with this id.
    Response(u8),
    /// One subscription response (when the subscription has variables).
    Subscription,
    /// A count, then that many subscription responses (simulationStep).
    Step,
}

/// One encoded command and what its reply holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    pub id: u8,
    pub variable: Option<u8>,
    pub object: String,
    pub expect: Expect,
    /// The whole command as it goes on the wire (length, id, body).
    pub bytes: BytesMut,
}

impl Command {
    /// A get or set command on one variable of one object.
    pub fn variable(
        cmd: u8,
        var: u8,
        object: &str,
        value: Option<&Value>,
        expect: Expect,
    ) -> Command {
        let mut bytes = BytesMut::with_capacity(16 + object.len());
        codec::put_variable_command(&mut bytes, cmd, var, object, value);
        Command { id: cmd, variable: Some(var), object: object.to_owned(), expect, bytes }
    }

    /// A command with a free-form body.
    pub fn raw(id: u8, expect: Expect, body: impl FnOnce(&mut BytesMut)) -> Command {
        let mut bytes = BytesMut::new();
        codec::put_command(&mut bytes, id, body);
        Command { id, variable: None, object: String::new(), expect, bytes }
    }
}

/// Decodes a reply's response body into `T`.
pub type Decoder<T> = fn(&mut Reader<'_>) -> Result<T, DecodeError>;

/// A command that reads a variable, typed by its result.
#[derive(Debug, Clone)]
pub struct Get<T> {
    pub command: Command,
    pub decode: Decoder<T>,
    _result: PhantomData<fn() -> T>,
}

impl<T: FromValue> Get<T> {
    pub fn new(domain: Domain, var: u8, object: &str, param: Option<Value>) -> Get<T> {
        Get::with_decoder(domain, var, object, param, decode_value::<T>)
    }
}

impl<T> Get<T> {
    /// A getter whose reply needs its own decoder (e.g. getCollisions).
    pub fn with_decoder(
        domain: Domain,
        var: u8,
        object: &str,
        param: Option<Value>,
        decode: Decoder<T>,
    ) -> Get<T> {
        let command = Command::variable(
            domain.get(),
            var,
            object,
            param.as_ref(),
            Expect::Response(domain.get_response()),
        );
        Get { command, decode, _result: PhantomData }
    }
}

/// The default decoder: the typed value, converted by [`FromValue`].
pub fn decode_value<T: FromValue>(r: &mut Reader<'_>) -> Result<T, DecodeError> {
    let offset = r.offset();
    let value = r.value()?;
    T::from_value(value).map_err(|found| DecodeError::WrongType {
        offset,
        expected: T::EXPECTED,
        found,
    })
}

/// A command that changes something; its reply is a status.
#[derive(Debug, Clone, PartialEq)]
pub struct Set {
    pub command: Command,
}

impl Set {
    pub fn new(domain: Domain, var: u8, object: &str, value: Value) -> Set {
        Set { command: Command::variable(domain.set(), var, object, Some(&value), Expect::Status) }
    }
}

/// Rust values that go on the wire as one TraCI type.
pub trait ToValue {
    fn to_value(&self) -> Value;
}

macro_rules! to_value {
    ($($t:ty => |$v:ident| $e:expr;)*) => {
        $(impl ToValue for $t {
            fn to_value(&self) -> Value {
                let $v = self;
                $e
            }
        })*
    };
}

to_value! {
    f64 => |v| Value::Double(*v);
    i32 => |v| Value::Int(*v);
    u8 => |v| Value::UByte(*v);
    i8 => |v| Value::Byte(*v);
    &str => |v| Value::String((*v).to_owned());
    String => |v| Value::String(v.clone());
    &[&str] => |v| Value::StringList(v.iter().map(|s| (*s).to_owned()).collect());
    &[String] => |v| Value::StringList(v.to_vec());
    (f64, f64) => |v| Value::Position2D(v.0, v.1);
    Color => |v| Value::Color(v.r, v.g, v.b, v.a);
    Value => |v| v.clone();
}

/// Rust values that a TraCI value converts into; `Err` carries the type actually found.
pub trait FromValue: Sized {
    /// The TraCI type expected, for error messages.
    const EXPECTED: &'static str;
    fn from_value(value: Value) -> Result<Self, &'static str>;
}

macro_rules! from_value {
    ($($t:ty, $name:literal: $pat:pat => $e:expr;)*) => {
        $(impl FromValue for $t {
            const EXPECTED: &'static str = $name;
            fn from_value(value: Value) -> Result<Self, &'static str> {
                match value {
                    $pat => Ok($e),
                    other => Err(other.type_name()),
                }
            }
        })*
    };
}

from_value! {
    f64, "double": Value::Double(v) => v;
    i32, "int": Value::Int(v) => v;
    u8, "ubyte": Value::UByte(v) => v;
    i8, "byte": Value::Byte(v) => v;
    String, "string": Value::String(v) => v;
    Vec<String>, "stringList": Value::StringList(v) => v;
    Vec<f64>, "doubleList": Value::DoubleList(v) => v;
    (f64, f64), "position2D": Value::Position2D(x, y) => (x, y);
    (f64, f64, f64), "position3D": Value::Position3D(x, y, z) => (x, y, z);
    Vec<(f64, f64)>, "polygon": Value::Polygon(points) => points;
    Color, "color": Value::Color(r, g, b, a) => Color { r, g, b, a };
}

impl FromValue for Value {
    const EXPECTED: &'static str = "any value";
    fn from_value(value: Value) -> Result<Self, &'static str> {
        Ok(value)
    }
}

/// An RGBA colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Color {
    pub r: u8,
    pub g: u8,
    pub b: u8,
    pub a: u8,
}

/// Arguments to the value that goes on the wire: one argument as itself, several as a
/// compound in order.
#[doc(hidden)]
pub fn args_value(mut values: Vec<Value>) -> Value {
    if values.len() == 1 { values.remove(0) } else { Value::Compound(values) }
}

/// A table of getters: `name(id, param: Type, ...) -> Result = VARIABLE_ID;` per line. `id`
/// is the object id (absent for domain-wide variables); further parameters go with the
/// request (one as itself, several as a compound).
#[macro_export]
macro_rules! getters {
    ($domain:expr; $( $(#[$doc:meta])* $name:ident ( $($id:ident)? $(, $p:ident : $pt:ty)* ) -> $ret:ty = $var:ident; )*) => {
        $(
            $(#[$doc])*
            pub fn $name($($id: &str,)? $($p: $pt),*) -> $crate::traci::domain::Get<$ret> {
                let params: Vec<$crate::traci::codec::Value> = vec![$( $crate::traci::domain::ToValue::to_value(&$p) ),*];
                let param = if params.is_empty() { None } else { Some($crate::traci::domain::args_value(params)) };
                $crate::traci::domain::Get::new($domain, $var, $crate::getters!(@id $($id)?), param)
            }
        )*
    };
    (@id $id:ident) => { $id };
    (@id) => { "" };
}

/// A table of setters: `name(id, param: Type, ...) = VARIABLE_ID;` per line. One parameter
/// goes on the wire as itself, several as a compound in order.
#[macro_export]
macro_rules! setters {
    ($domain:expr; $( $(#[$doc:meta])* $name:ident ( $($id:ident)? $(, $p:ident : $pt:ty)+ ) = $var:ident; )*) => {
        $(
            $(#[$doc])*
            #[allow(clippy::too_many_arguments)] // as many as SUMO's command has
            pub fn $name($($id: &str,)? $($p: $pt),+) -> $crate::traci::domain::Set {
                let params = vec![$( $crate::traci::domain::ToValue::to_value(&$p) ),+];
                $crate::traci::domain::Set::new($domain, $var, $crate::getters!(@id $($id)?), $crate::traci::domain::args_value(params))
            }
        )*
    };
}

pub use {getters, setters};

/// A context subscription's filter (`CMD_ADD_SUBSCRIPTION_FILTER`), applied to the context
/// subscription it follows.
#[derive(Debug, Clone, PartialEq)]
pub enum Filter {
    /// Only these lane indices relative to the ego's (0 = its lane, -1 right, 1 left).
    Lanes(Vec<i8>),
    NoOpposite,
    /// Only vehicles downstream within this distance along the road network.
    Downstream(f64),
    /// Only vehicles upstream within this distance.
    Upstream(f64),
    LeadFollow,
    /// Foes on junctions within this distance.
    Turn(f64),
    VClass(Vec<String>),
    VType(Vec<String>),
    FieldOfVision(f64),
    LateralDistance(f64),
}

impl Filter {
    fn command(&self) -> Command {
        Command::raw(CMD_ADD_SUBSCRIPTION_FILTER, Expect::Status, |b| match self {
            Filter::Lanes(lanes) => {
                b.put_u8(FILTER_TYPE_LANES);
                b.put_u8(lanes.len() as u8);
                for lane in lanes {
                    b.put_u8(*lane as u8);
                }
            }
            Filter::NoOpposite => b.put_u8(FILTER_TYPE_NOOPPOSITE),
            Filter::LeadFollow => b.put_u8(FILTER_TYPE_LEAD_FOLLOW),
            Filter::Downstream(d) => put_filter_double(b, FILTER_TYPE_DOWNSTREAM_DIST, *d),
            Filter::Upstream(d) => put_filter_double(b, FILTER_TYPE_UPSTREAM_DIST, *d),
            Filter::Turn(d) => put_filter_double(b, FILTER_TYPE_TURN, *d),
            Filter::FieldOfVision(d) => put_filter_double(b, FILTER_TYPE_FIELD_OF_VISION, *d),
            Filter::LateralDistance(d) => put_filter_double(b, FILTER_TYPE_LATERAL_DIST, *d),
            Filter::VClass(list) => {
                b.put_u8(FILTER_TYPE_VCLASS);
                put_value(b, &Value::StringList(list.clone()));
            }
            Filter::VType(list) => {
                b.put_u8(FILTER_TYPE_VTYPE);
                put_value(b, &Value::StringList(list.clone()));
            }
        })
    }
}

fn put_filter_double(b: &mut BytesMut, filter: u8, d: f64) {
    b.put_u8(filter);
    put_value(b, &Value::Double(d));
}

/// A variable or context subscription. Its results come with every simulationStep reply.
#[derive(Debug, Clone, PartialEq)]
pub struct Subscription {
    pub domain: Domain,
    pub object: String,
    pub variables: Vec<u8>,
    /// A parameter for some of the variables (e.g. the key of VAR_PARAMETER).
    pub parameters: Vec<(u8, Value)>,
    pub begin: f64,
    pub end: f64,
    pub context: Option<Context>,
}

/// The context of a context subscription: objects of `domain` within `range` metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Context {
    pub domain: Domain,
    pub range: f64,
    pub filters: Vec<Filter>,
}

impl Subscription {
    /// `variables` of `object`, for the whole simulation.
    pub fn variables(domain: Domain, object: &str, variables: &[u8]) -> Subscription {
        Subscription {
            domain,
            object: object.to_owned(),
            variables: variables.to_vec(),
            parameters: Vec::new(),
            begin: INVALID_DOUBLE_VALUE,
            end: INVALID_DOUBLE_VALUE,
            context: None,
        }
    }

    /// `variables` of every object of `context_domain` within `range` metres of `object`.
    pub fn context(
        domain: Domain,
        object: &str,
        context_domain: Domain,
        range: f64,
        variables: &[u8],
    ) -> Subscription {
        Subscription {
            context: Some(Context { domain: context_domain, range, filters: Vec::new() }),
            ..Subscription::variables(domain, object, variables)
        }
    }

    /// Adds a filter (context subscriptions only).
    pub fn filter(mut self, filter: Filter) -> Subscription {
        if let Some(context) = self.context.as_mut() {
            context.filters.push(filter);
        }
        self
    }

    pub fn parameter(mut self, variable: u8, value: Value) -> Subscription {
        self.parameters.push((variable, value));
        self
    }

    pub fn between(mut self, begin: f64, end: f64) -> Subscription {
        (self.begin, self.end) = (begin, end);
        self
    }

    /// The commands that make this subscription: the subscribe command, then its filters.
    pub fn commands(&self) -> Vec<Command> {
        let expect = if self.variables.is_empty() { Expect::Status } else { Expect::Subscription };
        let id = match &self.context {
            Some(_) => self.domain.subscribe_context(),
            None => self.domain.subscribe(),
        };
        let mut subscribe = Command::raw(id, expect, |b| {
            b.put_f64(self.begin);
            b.put_f64(self.end);
            put_string(b, &self.object);
            if let Some(context) = &self.context {
                b.put_u8(context.domain.get());
                b.put_f64(context.range);
            }
            b.put_u8(self.variables.len() as u8);
            for var in &self.variables {
                b.put_u8(*var);
                if let Some((_, value)) = self.parameters.iter().find(|(v, _)| v == var) {
                    put_value(b, value);
                }
            }
        });
        subscribe.object = self.object.clone();
        let mut commands = vec![subscribe];
        if let Some(context) = &self.context {
            commands.extend(context.filters.iter().map(Filter::command));
        }
        commands
    }
}
