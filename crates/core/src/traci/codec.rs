//! Sans-IO encoding and decoding of TraCI: typed values, commands with short or extended
//! length, status replies and the bodies of responses. Pure functions over byte buffers.
//!
//! Every byte decoded is untrusted: each length is checked against what is left of the
//! buffer before anything is allocated, compound values nest at most [`MAX_DEPTH`] deep, and
//! no input makes the decoder panic.

use bytes::{BufMut, BytesMut};

use super::constants::*;

/// How deep compound values may nest before the decoder refuses them.
pub const MAX_DEPTH: usize = 16;

/// A typed TraCI value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    UByte(u8),
    Byte(i8),
    Int(i32),
    Double(f64),
    String(String),
    StringList(Vec<String>),
    DoubleList(Vec<f64>),
    Compound(Vec<Value>),
    Position2D(f64, f64),
    Position3D(f64, f64, f64),
    /// Edge id, position on the lane, lane index.
    RoadMap(String, f64, u8),
    LonLat(f64, f64),
    LonLatAlt(f64, f64, f64),
    Polygon(Vec<(f64, f64)>),
    /// Red, green, blue, alpha.
    Color(u8, u8, u8, u8),
}

impl Value {
    /// The type id that precedes this value on the wire.
    pub fn type_id(&self) -> u8 {
        match self {
            Value::UByte(_) => TYPE_UBYTE,
            Value::Byte(_) => TYPE_BYTE,
            Value::Int(_) => TYPE_INTEGER,
            Value::Double(_) => TYPE_DOUBLE,
            Value::String(_) => TYPE_STRING,
            Value::StringList(_) => TYPE_STRINGLIST,
            Value::DoubleList(_) => TYPE_DOUBLELIST,
            Value::Compound(_) => TYPE_COMPOUND,
            Value::Position2D(..) => POSITION_2D,
            Value::Position3D(..) => POSITION_3D,
            Value::RoadMap(..) => POSITION_ROADMAP,
            Value::LonLat(..) => POSITION_LON_LAT,
            Value::LonLatAlt(..) => POSITION_LON_LAT_ALT,
            Value::Polygon(_) => TYPE_POLYGON,
            Value::Color(..) => TYPE_COLOR,
        }
    }

    /// A short name of the value's type, for error messages.
    pub fn type_name(&self) -> &'static str {
        type_name(self.type_id())
    }
}

/// The name of a TraCI type id, for error messages.
pub fn type_name(id: u8) -> &'static str {
    match id {
        TYPE_UBYTE => "ubyte",
        TYPE_BYTE => "byte",
        TYPE_INTEGER => "int",
        TYPE_DOUBLE => "double",
        TYPE_STRING => "string",
        TYPE_STRINGLIST => "stringList",
        TYPE_DOUBLELIST => "doubleList",
        TYPE_COMPOUND => "compound",
        POSITION_2D => "position2D",
        POSITION_3D => "position3D",
        POSITION_ROADMAP => "roadMapPosition",
        POSITION_LON_LAT => "lonLat",
        POSITION_LON_LAT_ALT => "lonLatAlt",
        TYPE_POLYGON => "polygon",
        TYPE_COLOR => "color",
        _ => "unknown",
    }
}

/// Why bytes could not be decoded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DecodeError {
    #[error("the message ends early: {needed} more bytes needed at offset {offset}")]
    Truncated { offset: usize, needed: usize },
    #[error("unknown type id 0x{id:02x} at offset {offset}")]
    UnknownType { offset: usize, id: u8 },
    #[error("expected a {expected} at offset {offset}, found a {found}")]
    WrongType { offset: usize, expected: &'static str, found: &'static str },
    #[error("{what} at offset {offset}")]
    Invalid { offset: usize, what: String },
    #[error("compound values nested deeper than {MAX_DEPTH} at offset {offset}")]
    TooDeep { offset: usize },
}

// ---------------------------------------------------------------------------------------
// Encoding

/// Appends `value` with its type id.
pub fn put_value(buf: &mut BytesMut, value: &Value) {
    buf.put_u8(value.type_id());
    put_untyped(buf, value);
}

/// Appends `value` without its type id (the body of a typed value).
pub fn put_untyped(buf: &mut BytesMut, value: &Value) {
    match value {
        Value::UByte(v) => buf.put_u8(*v),
        Value::Byte(v) => buf.put_i8(*v),
        Value::Int(v) => buf.put_i32(*v),
        Value::Double(v) => buf.put_f64(*v),
        Value::String(s) => put_string(buf, s),
        Value::StringList(list) => {
            buf.put_i32(list.len() as i32);
            for s in list {
                put_string(buf, s);
            }
        }
        Value::DoubleList(list) => {
            buf.put_i32(list.len() as i32);
            for v in list {
                buf.put_f64(*v);
            }
        }
        Value::Compound(items) => {
            buf.put_i32(items.len() as i32);
            for item in items {
                put_value(buf, item);
            }
        }
        Value::Position2D(x, y) | Value::LonLat(x, y) => {
            buf.put_f64(*x);
            buf.put_f64(*y);
        }
        Value::Position3D(x, y, z) | Value::LonLatAlt(x, y, z) => {
            buf.put_f64(*x);
            buf.put_f64(*y);
            buf.put_f64(*z);
        }
        Value::RoadMap(edge, pos, lane) => {
            put_string(buf, edge);
            buf.put_f64(*pos);
            buf.put_u8(*lane);
        }
        Value::Polygon(points) => {
            // A zero count byte announces a 4-byte count, so an empty polygon takes that form.
            if (1..=255).contains(&points.len()) {
                buf.put_u8(points.len() as u8);
            } else {
                buf.put_u8(0);
                buf.put_i32(points.len() as i32);
            }
            for (x, y) in points {
                buf.put_f64(*x);
                buf.put_f64(*y);
            }
        }
        Value::Color(r, g, b, a) => buf.put_slice(&[*r, *g, *b, *a]),
    }
}

/// Appends a string: 4-byte length, then its UTF-8 bytes.
pub fn put_string(buf: &mut BytesMut, s: &str) {
    buf.put_i32(s.len() as i32);
    buf.put_slice(s.as_bytes());
}

/// Appends one command: its length (one byte when the whole command fits in 255 bytes, else a
/// zero byte and a 4-byte length), its id, then what `body` writes. The length is reserved,
/// the body written, and the length filled in afterwards.
pub fn put_command(buf: &mut BytesMut, id: u8, body: impl FnOnce(&mut BytesMut)) {
    let start = buf.len();
    buf.put_u8(0);
    buf.put_u8(id);
    body(buf);
    let short = buf.len() - start;
    if short <= 255 {
        buf[start] = short as u8;
    } else {
        // Extended form: 0, then a 4-byte length that counts all of the command.
        buf.put_slice(&[0; 4]);
        buf.copy_within(start + 1..start + short, start + 5);
        let total = (short + 4) as u32;
        buf[start + 1..start + 5].copy_from_slice(&total.to_be_bytes());
    }
}

/// Appends a get or set command: `[cmd][var][object id][value?]`.
pub fn put_variable_command(
    buf: &mut BytesMut,
    cmd: u8,
    var: u8,
    object: &str,
    value: Option<&Value>,
) {
    put_command(buf, cmd, |b| {
        b.put_u8(var);
        put_string(b, object);
        if let Some(v) = value {
            put_value(b, v);
        }
    });
}

// ---------------------------------------------------------------------------------------
// Decoding

/// A cursor over untrusted bytes.
#[derive(Debug, Clone)]
pub struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
    /// Offset of `buf[0]` in the message, so errors report message offsets.
    base: usize,
}

impl<'a> Reader<'a> {
    pub fn new(buf: &'a [u8]) -> Self {
        Reader { buf, pos: 0, base: 0 }
    }

    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }

    pub fn is_empty(&self) -> bool {
        self.remaining() == 0
    }

    /// The bytes this reader covers, as a range of the whole message.
    pub fn span(&self) -> std::ops::Range<usize> {
        self.base..self.base + self.buf.len()
    }

    /// The offset of the next byte in the whole message.
    pub fn offset(&self) -> usize {
        self.base + self.pos
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], DecodeError> {
        if n > self.remaining() {
            return Err(DecodeError::Truncated {
                offset: self.offset(),
                needed: n - self.remaining(),
            });
        }
        let bytes = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(bytes)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], DecodeError> {
        let mut out = [0; N];
        out.copy_from_slice(self.take(N)?);
        Ok(out)
    }

    pub fn ubyte(&mut self) -> Result<u8, DecodeError> {
        Ok(self.array::<1>()?[0])
    }

    pub fn byte(&mut self) -> Result<i8, DecodeError> {
        Ok(i8::from_be_bytes(self.array()?))
    }

    pub fn int(&mut self) -> Result<i32, DecodeError> {
        Ok(i32::from_be_bytes(self.array()?))
    }

    pub fn double(&mut self) -> Result<f64, DecodeError> {
        Ok(f64::from_be_bytes(self.array()?))
    }

    /// A count of items of at least `item_size` bytes each: refused when negative or when
    /// the rest of the buffer cannot hold that many (so no allocation exceeds the input).
    fn count(&mut self, item_size: usize) -> Result<usize, DecodeError> {
        let offset = self.offset();
        let n = self.int()?;
        let n = usize::try_from(n)
            .map_err(|_| DecodeError::Invalid { offset, what: format!("negative count {n}") })?;
        if n.saturating_mul(item_size.max(1)) > self.remaining() {
            let needed = n.saturating_mul(item_size.max(1)) - self.remaining();
            return Err(DecodeError::Truncated { offset: self.offset(), needed });
        }
        Ok(n)
    }

    pub fn string(&mut self) -> Result<String, DecodeError> {
        let len = self.count(1)?;
        // SUMO sends UTF-8; anything else is kept readable rather than refused.
        Ok(String::from_utf8_lossy(self.take(len)?).into_owned())
    }

    pub fn string_list(&mut self) -> Result<Vec<String>, DecodeError> {
        let n = self.count(4)?;
        (0..n).map(|_| self.string()).collect()
    }

    pub fn double_list(&mut self) -> Result<Vec<f64>, DecodeError> {
        let n = self.count(8)?;
        (0..n).map(|_| self.double()).collect()
    }

    /// A typed value: its type id, then its body.
    pub fn value(&mut self) -> Result<Value, DecodeError> {
        self.value_at_depth(0)
    }

    fn value_at_depth(&mut self, depth: usize) -> Result<Value, DecodeError> {
        let offset = self.offset();
        let id = self.ubyte()?;
        Ok(match id {
            TYPE_UBYTE => Value::UByte(self.ubyte()?),
            TYPE_BYTE => Value::Byte(self.byte()?),
            TYPE_INTEGER => Value::Int(self.int()?),
            TYPE_DOUBLE => Value::Double(self.double()?),
            TYPE_STRING => Value::String(self.string()?),
            TYPE_STRINGLIST => Value::StringList(self.string_list()?),
            TYPE_DOUBLELIST => Value::DoubleList(self.double_list()?),
            TYPE_COMPOUND => {
                if depth >= MAX_DEPTH {
                    return Err(DecodeError::TooDeep { offset });
                }
                // Each item takes at least two bytes (type id and a one-byte body).
                let n = self.count(2)?;
                Value::Compound(
                    (0..n).map(|_| self.value_at_depth(depth + 1)).collect::<Result<_, _>>()?,
                )
            }
            POSITION_2D => Value::Position2D(self.double()?, self.double()?),
            POSITION_3D => Value::Position3D(self.double()?, self.double()?, self.double()?),
            POSITION_ROADMAP => Value::RoadMap(self.string()?, self.double()?, self.ubyte()?),
            POSITION_LON_LAT => Value::LonLat(self.double()?, self.double()?),
            POSITION_LON_LAT_ALT => {
                Value::LonLatAlt(self.double()?, self.double()?, self.double()?)
            }
            TYPE_POLYGON => {
                let short = self.ubyte()?;
                let n = if short == 0 { self.count(16)? } else { short as usize };
                if n * 16 > self.remaining() {
                    return Err(DecodeError::Truncated {
                        offset: self.offset(),
                        needed: n * 16 - self.remaining(),
                    });
                }
                Value::Polygon(
                    (0..n)
                        .map(|_| Ok((self.double()?, self.double()?)))
                        .collect::<Result<_, DecodeError>>()?,
                )
            }
            TYPE_COLOR => {
                let [r, g, b, a] = self.array()?;
                Value::Color(r, g, b, a)
            }
            id => return Err(DecodeError::UnknownType { offset, id }),
        })
    }

    /// The next command: its id and a reader over its body. Reads the short (one length
    /// byte) or extended (zero, then a 4-byte length) form.
    pub fn command(&mut self) -> Result<(u8, Reader<'a>), DecodeError> {
        let offset = self.offset();
        let short = self.ubyte()? as usize;
        let (header, total) = if short == 0 {
            let total = self.int()?;
            let total = usize::try_from(total).map_err(|_| DecodeError::Invalid {
                offset,
                what: format!("negative command length {total}"),
            })?;
            (5, total)
        } else {
            (1, short)
        };
        if total < header + 1 {
            return Err(DecodeError::Invalid {
                offset,
                what: format!("command length {total} is shorter than its header"),
            });
        }
        let id = self.ubyte()?;
        let body_start = self.offset();
        let body = self.take(total - header - 1)?;
        Ok((id, Reader { buf: body, pos: 0, base: body_start }))
    }

    /// Fails unless every byte was read.
    pub fn finish(&self, what: &str) -> Result<(), DecodeError> {
        if self.is_empty() {
            Ok(())
        } else {
            Err(DecodeError::Invalid {
                offset: self.offset(),
                what: format!("{} unread bytes after {what}", self.remaining()),
            })
        }
    }
}

/// The status part of every reply: one per command sent, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Status {
    /// The id of the command this answers.
    pub command: u8,
    /// [`RTYPE_OK`], [`RTYPE_NOTIMPLEMENTED`] or [`RTYPE_ERR`].
    pub result: u8,
    /// SUMO's message (empty when OK).
    pub description: String,
}

impl Status {
    pub fn is_ok(&self) -> bool {
        self.result == RTYPE_OK
    }
}

/// Reads one status command.
pub fn read_status(reader: &mut Reader<'_>) -> Result<Status, DecodeError> {
    let (command, mut body) = reader.command()?;
    let status = Status { command, result: body.ubyte()?, description: body.string()? };
    body.finish("a status")?;
    Ok(status)
}

/// The body of a get-variable response: `[var][object id][typed value]`.
#[derive(Debug, Clone, PartialEq)]
pub struct VariableResponse {
    pub variable: u8,
    pub object: String,
    pub value: Value,
}

pub fn read_variable_response(body: &mut Reader<'_>) -> Result<VariableResponse, DecodeError> {
    let response =
        VariableResponse { variable: body.ubyte()?, object: body.string()?, value: body.value()? };
    body.finish("a variable response")?;
    Ok(response)
}

/// One subscribed variable's result: its value, or SUMO's error text for it.
pub type VarResult = (u8, Result<Value, String>);

/// A variable subscription's results for one object.
#[derive(Debug, Clone, PartialEq)]
pub struct VariableResults {
    /// The response id (`RESPONSE_SUBSCRIBE_<DOMAIN>_VARIABLE`).
    pub response: u8,
    pub object: String,
    pub values: Vec<VarResult>,
}

/// A context subscription's results: the objects around one object.
#[derive(Debug, Clone, PartialEq)]
pub struct ContextResults {
    /// The response id (`RESPONSE_SUBSCRIBE_<DOMAIN>_CONTEXT`).
    pub response: u8,
    /// The object the context is around (e.g. the ego).
    pub object: String,
    /// The domain of the objects in the context (e.g. `CMD_GET_VEHICLE_VARIABLE`).
    pub context_domain: u8,
    /// Every object in range with its variables.
    pub objects: Vec<(String, Vec<VarResult>)>,
}

/// A subscription result of either kind.
#[derive(Debug, Clone, PartialEq)]
pub enum SubscriptionResult {
    Variable(VariableResults),
    Context(ContextResults),
}

/// Whether a response id answers a variable subscription (rather than a context one).
pub fn is_variable_subscription_response(response: u8) -> bool {
    (RESPONSE_SUBSCRIBE_INDUCTIONLOOP_VARIABLE..=RESPONSE_SUBSCRIBE_BUSSTOP_VARIABLE)
        .contains(&response)
        || (RESPONSE_SUBSCRIBE_PARKINGAREA_VARIABLE..=RESPONSE_SUBSCRIBE_OVERHEADWIRE_VARIABLE)
            .contains(&response)
}

/// Whether a response id answers a context subscription.
pub fn is_context_subscription_response(response: u8) -> bool {
    (RESPONSE_SUBSCRIBE_INDUCTIONLOOP_CONTEXT..=RESPONSE_SUBSCRIBE_BUSSTOP_CONTEXT)
        .contains(&response)
        || (RESPONSE_SUBSCRIBE_PARKINGAREA_CONTEXT..=RESPONSE_SUBSCRIBE_OVERHEADWIRE_CONTEXT)
            .contains(&response)
}

fn var_results(body: &mut Reader<'_>, n: usize) -> Result<Vec<VarResult>, DecodeError> {
    (0..n)
        .map(|_| {
            let var = body.ubyte()?;
            let status = body.ubyte()?;
            let value = body.value()?;
            Ok((var, if status == RTYPE_OK { Ok(value) } else { Err(error_text(&value)) }))
        })
        .collect()
}

fn error_text(value: &Value) -> String {
    match value {
        Value::String(s) => s.clone(),
        other => format!("{other:?}"),
    }
}

/// Reads the body of a subscription response with id `response`.
pub fn read_subscription(
    response: u8,
    body: &mut Reader<'_>,
) -> Result<SubscriptionResult, DecodeError> {
    let object = body.string()?;
    let result = if is_variable_subscription_response(response) {
        let n = body.ubyte()? as usize;
        SubscriptionResult::Variable(VariableResults {
            response,
            object,
            values: var_results(body, n)?,
        })
    } else {
        let context_domain = body.ubyte()?;
        let n_vars = body.ubyte()? as usize;
        // Each object takes at least its id's 4-byte length.
        let n_objects = body.count(4)?;
        let mut objects = Vec::with_capacity(n_objects);
        for _ in 0..n_objects {
            let id = body.string()?;
            objects.push((id, var_results(body, n_vars)?));
        }
        SubscriptionResult::Context(ContextResults { response, object, context_domain, objects })
    };
    body.finish("a subscription response")?;
    Ok(result)
}
