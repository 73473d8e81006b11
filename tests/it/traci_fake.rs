//! The TraCI client's error paths against a scripted fake TraCI server on loopback.

use std::fmt::Debug;
use std::net::SocketAddr;
use std::time::{Duration, Instant};

use cosim::traci::client::SUPPORTED_API;
use cosim::traci::constants::*;
use cosim::traci::domain::vehicle;
use cosim::traci::{Client, CommandError, ConnectOptions, Error, FatalError};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::task::JoinHandle;

use crate::support::assert_mentions;

const SUMO: &str = "SUMO 1.28.0";

// ---------------------------------------------------------------------------------------
// Replies, built byte by byte (not with the client's codec, so a codec bug is not mirrored)

fn string(s: &str) -> Vec<u8> {
    [&(s.len() as u32).to_be_bytes()[..], s.as_bytes()].concat()
}

/// A short-form command: length byte (counting itself), id, body.
fn command(id: u8, body: &[u8]) -> Vec<u8> {
    let len = u8::try_from(2 + body.len()).expect("a short command");
    [&[len, id][..], body].concat()
}

fn status(id: u8, result: u8, description: &str) -> Vec<u8> {
    command(id, &[&[result][..], &string(description)].concat())
}

fn ok(id: u8) -> Vec<u8> {
    status(id, RTYPE_OK, "")
}

/// A message: its 4-byte length (counting itself), then `parts`.
fn message(parts: &[Vec<u8>]) -> Vec<u8> {
    let body = parts.concat();
    [&((body.len() + 4) as u32).to_be_bytes()[..], &body].concat()
}

fn version_reply(api: i32) -> Vec<u8> {
    message(&[
        ok(CMD_GETVERSION),
        command(CMD_GETVERSION, &[&api.to_be_bytes()[..], &string(SUMO)].concat()),
    ])
}

/// A get response command holding a double: `[response][var][object][TYPE_DOUBLE][value]`.
fn double_response(response: u8, var: u8, object: &str, value: f64) -> Vec<u8> {
    command(response, &[&[var][..], &string(object), &[TYPE_DOUBLE], &value.to_be_bytes()].concat())
}

/// The right answer to `vehicle::speed(object)`, except possibly for the variable and object.
fn speed_reply(var: u8, object: &str, value: f64) -> Vec<u8> {
    message(&[
        ok(CMD_GET_VEHICLE_VARIABLE),
        double_response(RESPONSE_GET_VEHICLE_VARIABLE, var, object, value),
    ])
}

/// A simulationStep reply announcing `count` subscription responses (and holding none).
fn step_reply(count: i32) -> Vec<u8> {
    message(&[ok(CMD_SIMSTEP), count.to_be_bytes().to_vec()])
}

// ---------------------------------------------------------------------------------------
// The fake server

/// What the fake server does with the next request.
enum Step {
    /// Reads one request and writes these bytes.
    Answer(Vec<u8>),
    /// Reads one request, waits this long, then writes these bytes.
    AnswerAfter(Duration, Vec<u8>),
    /// Reads one request, writes these bytes and closes the connection.
    AnswerAndClose(Vec<u8>),
    /// Reads only the request's length prefix and drops the socket with the rest unread, so
    /// the kernel resets the connection.
    Reset,
}

/// One request message, length prefix included.
async fn read_request(socket: &mut TcpStream) -> Vec<u8> {
    let len = socket.read_u32().await.expect("a request's length");
    assert!((4..1 << 16).contains(&len), "the client sent a request of length {len}");
    let mut request = len.to_be_bytes().to_vec();
    request.resize(len as usize, 0);
    socket.read_exact(&mut request[4..]).await.expect("a whole request");
    request
}

/// Serves one connection on a loopback port following `script`; once the script is done it
/// reads and never answers until the client hangs up. The task returns the requests read.
async fn serve(script: Vec<Step>) -> (SocketAddr, JoinHandle<Vec<Vec<u8>>>) {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let server = tokio::spawn(async move {
        let (mut socket, _) = listener.accept().await.unwrap();
        let mut requests = Vec::new();
        for step in script {
            if let Step::Reset = step {
                socket.read_u32().await.unwrap();
                return requests;
            }
            requests.push(read_request(&mut socket).await);
            match step {
                Step::Answer(bytes) => socket.write_all(&bytes).await.unwrap(),
                Step::AnswerAfter(delay, bytes) => {
                    tokio::time::sleep(delay).await;
                    socket.write_all(&bytes).await.unwrap();
                }
                Step::AnswerAndClose(bytes) => {
                    socket.write_all(&bytes).await.unwrap();
                    return requests;
                }
                Step::Reset => unreachable!(),
            }
        }
        let mut sink = [0; 256];
        while matches!(socket.read(&mut sink).await, Ok(n) if n > 0) {}
        requests
    });
    (addr, server)
}

/// Short enough that no test hangs; a client that waits where it should not fails with
/// a Timeout rather than the error asserted.
fn options() -> ConnectOptions {
    ConnectOptions {
        connect_within: Duration::from_secs(2),
        retry_every: Duration::from_millis(10),
        reply_timeout: Duration::from_secs(3),
        ..ConnectOptions::default()
    }
}

/// A client past the handshake with a fake SUMO that then follows `script`.
async fn connected(
    script: Vec<Step>,
    options: &ConnectOptions,
) -> (Client, JoinHandle<Vec<Vec<u8>>>) {
    let script =
        std::iter::once(Step::Answer(version_reply(SUPPORTED_API))).chain(script).collect();
    let (addr, server) = serve(script).await;
    let client = Client::connect(addr, options).await.unwrap_or_else(|e| panic!("handshake: {e}"));
    (client, server)
}

/// Ego's speed, asked of a fake SUMO that answers the get with `step`.
async fn speed_answered_by(step: Step) -> Result<f64, Error> {
    let (mut client, _server) = connected(vec![step], &options()).await;
    client.get(vehicle::speed("ego")).await
}

/// Why connecting to a fake SUMO that answers the handshake with `step` fails.
async fn handshake_error(step: Step) -> (SocketAddr, FatalError) {
    let (addr, _server) = serve(vec![step]).await;
    match Client::connect(addr, &options()).await {
        Ok(_) => panic!("connected to a server that should have been refused"),
        Err(e) => (addr, e),
    }
}

#[track_caller]
fn command_error<T: Debug>(result: Result<T, Error>) -> CommandError {
    match result {
        Err(Error::Command(e)) => e,
        other => panic!("expected a command error, got {other:?}"),
    }
}

#[track_caller]
fn fatal<T: Debug>(result: Result<T, Error>) -> FatalError {
    match result {
        Err(Error::Fatal(e)) => e,
        other => panic!("expected a fatal error, got {other:?}"),
    }
}

#[track_caller]
fn protocol_detail<T: Debug>(result: Result<T, Error>) -> String {
    match fatal(result) {
        FatalError::Protocol { detail, .. } => detail,
        other => panic!("expected a protocol violation, got {other:?}"),
    }
}

// ---------------------------------------------------------------------------------------
// SUMO refuses a command: the connection stays usable

#[tokio::test]
async fn refused_get_keeps_sumos_message_and_the_connection() {
    let refusal =
        message(&[status(CMD_GET_VEHICLE_VARIABLE, RTYPE_ERR, "Vehicle 'ego' is not known")]);
    let script = vec![Step::Answer(refusal), Step::Answer(speed_reply(VAR_SPEED, "ego", 13.9))];
    let (mut client, server) = connected(script, &options()).await;

    let e = command_error(client.get(vehicle::speed("ego")).await);
    let expected = CommandError {
        command: CMD_GET_VEHICLE_VARIABLE,
        variable: Some(VAR_SPEED),
        object: "ego".into(),
        status: RTYPE_ERR,
        message: "Vehicle 'ego' is not known".into(),
    };
    assert_eq!(e, expected);
    assert!(e.is_error() && !e.is_not_implemented());
    assert_mentions(
        &e.to_string(),
        &["refused", "0xa4", "0x40", "\"ego\"", "Vehicle 'ego' is not known"],
    );

    assert_eq!(client.get(vehicle::speed("ego")).await.unwrap(), 13.9);

    drop(client);
    let requests = server.await.unwrap();
    let get_speed_ego =
        [&[0, 0, 0, 14, 10, CMD_GET_VEHICLE_VARIABLE, VAR_SPEED][..], &string("ego")].concat();
    assert_eq!(
        requests,
        [vec![0, 0, 0, 6, 2, CMD_GETVERSION], get_speed_ego.clone(), get_speed_ego]
    );
}

#[tokio::test]
async fn not_implemented_set_is_a_command_error() {
    let answer =
        message(&[status(CMD_SET_VEHICLE_VARIABLE, RTYPE_NOTIMPLEMENTED, "speed cannot be set")]);
    let (mut client, _server) = connected(vec![Step::Answer(answer)], &options()).await;
    let e = command_error(client.set(vehicle::set_speed("ego", 5.0)).await);
    assert!(e.is_not_implemented() && !e.is_error(), "{e:?}");
    assert_eq!(
        (e.command, e.variable, e.object.as_str()),
        (CMD_SET_VEHICLE_VARIABLE, Some(VAR_SPEED), "ego")
    );
    assert_eq!(e.message, "speed cannot be set");
    assert_mentions(&e.to_string(), &["does not implement", "0xc4", "speed cannot be set"]);
}

// ---------------------------------------------------------------------------------------
// The handshake

#[tokio::test]
async fn other_api_version_is_refused_naming_both() {
    let (addr, e) = handshake_error(Step::Answer(version_reply(21))).await;
    assert_mentions(&e.to_string(), &["API 21", "API 22", SUMO]);
    match e {
        FatalError::Version { peer, found, sumo, supported } => {
            assert_eq!((peer, found, sumo.as_str(), supported), (addr, 21, SUMO, 22));
        }
        other => panic!("expected a version error, got {other:?}"),
    }
}

#[tokio::test]
async fn garbage_handshake_reply_is_not_sumo() {
    let cases = [
        ("junk in a valid frame", message(&[vec![0xde, 0xad, 0xbe, 0xef, 0x13, 0x37, 0xc0, 0xde]])),
        ("an HTTP banner", b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n".to_vec()),
        ("a status without the version", message(&[ok(CMD_GETVERSION)])),
        ("a refused getVersion", message(&[status(CMD_GETVERSION, RTYPE_ERR, "no versions here")])),
    ];
    for (case, reply) in cases {
        match handshake_error(Step::Answer(reply)).await {
            (addr, e @ FatalError::NotSumo { peer, .. }) if peer == addr => {
                assert_mentions(&e.to_string(), &["does not answer like SUMO"]);
            }
            (_, other) => panic!("{case}: expected NotSumo, got {other:?}"),
        }
    }
}

#[tokio::test]
async fn accepted_but_silent_fails_the_handshake_in_the_handshake_timeout() {
    // Accepts, reads the getVersion and never answers.
    let (addr, _server) = serve(Vec::new()).await;
    // A reply timeout far beyond the test's patience: only the handshake timeout may end the wait.
    let (handshake_timeout, reply_timeout) = (Duration::from_millis(300), Duration::from_secs(600));
    let options = ConnectOptions { handshake_timeout, reply_timeout, ..options() };
    let e = match tokio::time::timeout(Duration::from_secs(30), Client::connect(addr, &options))
        .await
    {
        Err(_) => {
            panic!("still waiting for the handshake after 30 s: the handshake timeout was not used")
        }
        Ok(Ok(_)) => panic!("connected to a server that never answered"),
        Ok(Err(e)) => e,
    };
    let timed_out = matches!(e, FatalError::NoHandshake { peer, timeout } if peer == addr && timeout == handshake_timeout);
    assert!(timed_out, "{e:?}");
    let text = e.to_string();
    assert_mentions(
        &text,
        &["accepted the connection", "did not answer TraCI's version handshake within 0.3 s"],
    );
    assert_mentions(&text, &[&addr.to_string()]);
}

#[tokio::test]
async fn the_handshake_timeout_is_for_the_handshake_only() {
    let (handshake_timeout, reply_timeout) = (Duration::from_millis(200), Duration::from_secs(5));
    let options = ConnectOptions { handshake_timeout, reply_timeout, ..options() };
    let slow_reply =
        Step::AnswerAfter(Duration::from_millis(700), speed_reply(VAR_SPEED, "ego", 2.5));
    let (mut client, _server) = connected(vec![slow_reply], &options).await;
    assert_eq!(client.get(vehicle::speed("ego")).await.unwrap(), 2.5);
}

// ---------------------------------------------------------------------------------------
// Broken framing and broken connections

#[tokio::test]
async fn truncated_frame_then_close_is_fatal() {
    let ten_of_a_hundred = [&100u32.to_be_bytes()[..], &ok(CMD_GET_VEHICLE_VARIABLE)[..6]].concat();
    assert_eq!(ten_of_a_hundred.len(), 10);
    match fatal(speed_answered_by(Step::AnswerAndClose(ten_of_a_hundred)).await) {
        FatalError::Closed { .. } | FatalError::Io { .. } | FatalError::Protocol { .. } => {}
        other => panic!("expected Closed, Io or Protocol, got {other:?}"),
    }
}

#[tokio::test]
async fn command_lengths_that_lie_are_protocol_violations() {
    let mut status_200 = ok(CMD_GET_VEHICLE_VARIABLE);
    status_200[0] = 200;
    let mut status_1 = ok(CMD_GET_VEHICLE_VARIABLE);
    status_1[0] = 1;
    let status_extended_3 = [&[0][..], &3u32.to_be_bytes(), &status_1[1..]].concat();
    let mut response_200 = double_response(RESPONSE_GET_VEHICLE_VARIABLE, VAR_SPEED, "ego", 1.0);
    response_200[0] = 200;
    let good = speed_reply(VAR_SPEED, "ego", 1.0);
    let cases = [
        ("a status longer than the message", message(&[status_200]), "ends early"),
        ("a status shorter than its header", message(&[status_1]), "shorter than its header"),
        (
            "an extended status shorter than its header",
            message(&[status_extended_3]),
            "shorter than its header",
        ),
        (
            "a response longer than the message",
            message(&[ok(CMD_GET_VEHICLE_VARIABLE), response_200]),
            "ends early",
        ),
        (
            "bytes after the last reply",
            message(&[good[4..].to_vec(), vec![0xde, 0xad]]),
            "2 unread bytes",
        ),
    ];
    for (case, reply, expected) in cases {
        let detail = protocol_detail(speed_answered_by(Step::Answer(reply)).await);
        assert!(detail.contains(expected), "{case}: expected {expected:?} in {detail:?}");
    }
}

#[tokio::test]
async fn connection_dropped_mid_exchange_is_fatal() {
    let half_reply = speed_reply(VAR_SPEED, "ego", 1.0)[..7].to_vec();
    match fatal(speed_answered_by(Step::AnswerAndClose(Vec::new())).await) {
        e @ FatalError::Closed { .. } => {
            assert_mentions(&e.to_string(), &["closed the connection"])
        }
        other => panic!("closed before answering: expected Closed, got {other:?}"),
    }
    match fatal(speed_answered_by(Step::AnswerAndClose(half_reply)).await) {
        FatalError::Io { .. } | FatalError::Closed { .. } => {}
        other => panic!("closed mid-reply: expected Io or Closed, got {other:?}"),
    }
    match fatal(speed_answered_by(Step::Reset).await) {
        FatalError::Io { .. } | FatalError::Closed { .. } => {}
        other => panic!("reset: expected Io or Closed, got {other:?}"),
    }
}

#[tokio::test]
async fn silent_server_times_out() {
    let options = ConnectOptions { reply_timeout: Duration::from_millis(300), ..options() };
    let (mut client, _server) = connected(Vec::new(), &options).await;
    let started = Instant::now();
    let e = fatal(client.get(vehicle::speed("ego")).await);
    assert!(started.elapsed() < Duration::from_secs(5), "took {:?}", started.elapsed());
    assert!(
        matches!(e, FatalError::Timeout { timeout, .. } if timeout == options.reply_timeout),
        "{e:?}"
    );
    assert_mentions(&e.to_string(), &["did not answer within 300ms"]);
    // The late reply may still arrive: the client refuses to be used rather than hand it to
    // the next request.
    let again = fatal(client.get(vehicle::speed("ego")).await);
    assert!(
        matches!(&again, FatalError::GivenUp { first } if first.contains("did not answer")),
        "{again:?}"
    );
}

#[tokio::test]
async fn huge_length_prefix_is_refused_at_once() {
    let started = Instant::now();
    let detail = protocol_detail(
        speed_answered_by(Step::Answer(0x7fff_fff0u32.to_be_bytes().to_vec())).await,
    );
    assert!(started.elapsed() < options().reply_timeout, "took {:?}", started.elapsed());
    assert_mentions(&detail, &["unreadable reply frame"]);
}

/// A length prefix below 4 cannot even hold itself: a protocol violation like any other
/// unreadable frame, not an I/O failure.
#[tokio::test]
async fn length_prefix_shorter_than_itself_is_a_protocol_violation() {
    for len in [0u32, 3] {
        let result = speed_answered_by(Step::Answer(len.to_be_bytes().to_vec())).await;
        match fatal(result) {
            FatalError::Protocol { detail, .. } => {
                assert_mentions(&detail, &["unreadable reply frame"])
            }
            other => panic!("length prefix {len}: expected a protocol violation, got {other:?}"),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Replies that answer something else

#[tokio::test]
async fn answer_for_another_command_is_a_protocol_violation() {
    let cases = [
        (
            "a status for simulation",
            message(&[
                ok(CMD_GET_SIM_VARIABLE),
                double_response(RESPONSE_GET_SIM_VARIABLE, VAR_SPEED, "ego", 1.0),
            ]),
            "answer for command 0xab where 0xa4 was asked",
        ),
        (
            "a simulation response",
            message(&[
                ok(CMD_GET_VEHICLE_VARIABLE),
                double_response(RESPONSE_GET_SIM_VARIABLE, VAR_SPEED, "ego", 1.0),
            ]),
            "response 0xbb where 0xb4 was expected",
        ),
    ];
    for (case, reply, expected) in cases {
        let detail = protocol_detail(speed_answered_by(Step::Answer(reply)).await);
        assert!(detail.contains(expected), "{case}: expected {expected:?} in {detail:?}");
    }
}

#[tokio::test]
async fn response_for_another_variable_or_object_is_a_protocol_violation() {
    let cases = [
        (VAR_ANGLE, "ego", "answer for variable 0x43 of \"ego\" where 0x40 of \"ego\" was asked"),
        (
            VAR_SPEED,
            "other",
            "answer for variable 0x40 of \"other\" where 0x40 of \"ego\" was asked",
        ),
    ];
    for (var, object, expected) in cases {
        let detail =
            protocol_detail(speed_answered_by(Step::Answer(speed_reply(var, object, 1.0))).await);
        assert!(detail.contains(expected), "expected {expected:?} in {detail:?}");
    }
}

#[tokio::test]
async fn step_count_the_reply_cannot_hold_is_a_protocol_violation() {
    let script = vec![Step::Answer(step_reply(0)), Step::Answer(step_reply(1000))];
    let (mut client, _server) = connected(script, &options()).await;
    assert_eq!(client.step(0.0).await.unwrap(), []);
    assert_mentions(
        &protocol_detail(client.step(0.0).await),
        &["announces 1000 subscription responses"],
    );
}

// ---------------------------------------------------------------------------------------
// Nobody there

#[tokio::test]
async fn nothing_listening_fails_to_connect_in_time() {
    let addr = TcpListener::bind("127.0.0.1:0").await.unwrap().local_addr().unwrap();
    let options = ConnectOptions { connect_within: Duration::from_millis(200), ..options() };
    let started = Instant::now();
    let e = match Client::connect(addr, &options).await {
        Ok(_) => panic!("connected to {addr}, where nothing listens"),
        Err(e) => e,
    };
    assert!(started.elapsed() < Duration::from_secs(5), "took {:?}", started.elapsed());
    assert_mentions(&e.to_string(), &["cannot connect", &addr.to_string()]);
    match e {
        FatalError::Connect { addr: a, waited, source } => {
            assert_eq!(a, addr);
            assert!(waited >= options.connect_within, "gave up after {waited:?}");
            assert_eq!(source.kind(), std::io::ErrorKind::ConnectionRefused);
        }
        other => panic!("expected a connect error, got {other:?}"),
    }
}
