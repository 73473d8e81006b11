//! The sans-IO codec: byte for byte what SUMO's own Python client sends, values that survive a
//! round trip, and a decoder that no input makes panic or over-allocate.

use std::collections::HashMap;
use std::path::Path;
use std::process::Command as Process;

use bytes::BytesMut;
use cosim::traci::codec::{self, DecodeError, Reader, SubscriptionResult, Value, put_value};
use cosim::traci::constants::*;
use cosim::traci::domain::{
    Color, Command, Domain, Filter, Subscription, control, gui, route, simulation, vehicle,
    vehicletype,
};
use proptest::prelude::*;

use crate::support::root;

/// `name → hex` of every message in tests/it/reference/traci_messages.py, from the official
/// Python client.
fn python_messages() -> HashMap<String, String> {
    let python = root().join(".venv/bin/python");
    let out = Process::new(&python)
        .arg(root().join("tests/it/reference/traci_messages.py"))
        .output()
        .unwrap_or_else(|e| {
            panic!("cannot run {} (the set-up installs it): {e}", python.display())
        });
    assert!(out.status.success(), "traci_messages.py: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| {
            let (name, hex) = l.split_once(' ').unwrap();
            (name.to_owned(), hex.to_owned())
        })
        .collect()
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn bytes_of(commands: &[Command]) -> String {
    commands.iter().map(|c| hex(&c.bytes)).collect()
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

/// Every command the Python reference also encodes, by the reference's name.
fn our_commands() -> Vec<(&'static str, Vec<Command>)> {
    let s = strings;
    let long_route: Vec<String> = (0..40).map(|i| format!("edge_{i:03}")).collect();
    let add = vehicle::AddVehicle {
        route: "ego_route".into(),
        vtype: "ego".into(),
        depart: "now".into(),
        depart_lane: "best".into(),
        depart_pos: "140".into(),
        depart_speed: "9".into(),
        ..Default::default()
    };
    vec![
        ("get_version", vec![control::get_version()]),
        ("close", vec![control::close()]),
        ("simulation_step", vec![control::simulation_step(12.5)]),
        ("set_order", vec![control::set_order(2)]),
        ("load", vec![control::load(&s(&["-c", "x.sumocfg", "--seed", "3"]))]),
        ("vehicle_speed", vec![vehicle::speed("ego").command]),
        ("vehicle_id_list", vec![vehicle::id_list().command]),
        ("vehicle_parameter", vec![vehicle::parameter("ego", "has.ssm.device").command]),
        ("simulation_time", vec![simulation::time().command]),
        ("set_speed", vec![vehicle::set_speed("ego", 5.5).command]),
        ("set_speed_mode", vec![vehicle::set_speed_mode("ego", 32).command]),
        ("change_lane", vec![vehicle::change_lane("ego", 1, 3.0).command]),
        ("slow_down", vec![vehicle::slow_down("ego", 4.5, 1.0).command]),
        (
            "move_to_xy",
            vec![vehicle::move_to_xy("ego", "south_in", 0, 1.6, -60.0, 0.0, 1, 100.0).command],
        ),
        ("add_full", vec![vehicle::add("ego", &add).command]),
        ("set_route", vec![vehicle::set_route("ego", &s(&["south_in", "west_out"])).command]),
        ("set_route_long", vec![vehicle::set_route("ego", &long_route).command]),
        (
            "set_color",
            vec![vehicle::set_color("ego", Color { r: 220, g: 30, b: 30, a: 255 }).command],
        ),
        ("set_parameter", vec![vehicle::set_parameter("ego", "key", "value").command]),
        ("remove", vec![vehicle::remove("ego", 2).command]),
        ("route_add", vec![route::add("r1", &s(&["a", "b", "c"])).command]),
        ("vtype_copy", vec![vehicletype::copy("car", "car2").command]),
        ("gui_offset", vec![gui::set_offset(gui::DEFAULT_VIEW, (10.0, -20.0)).command]),
        (
            "subscribe_vehicle",
            Subscription::variables(Domain::VEHICLE, "ego", &[VAR_POSITION, VAR_SPEED]).commands(),
        ),
        (
            "subscribe_simulation",
            Subscription::variables(
                Domain::SIMULATION,
                "",
                &[VAR_COLLIDING_VEHICLES_IDS, VAR_TIME],
            )
            .between(0.0, 100.0)
            .commands(),
        ),
        (
            "subscribe_context",
            Subscription::context(
                Domain::VEHICLE,
                "ego",
                Domain::VEHICLE,
                180.0,
                &[VAR_POSITION, VAR_SPEED, VAR_ANGLE],
            )
            .commands(),
        ),
    ]
}

#[test]
fn commands_match_the_official_python_client_byte_for_byte() {
    let s = strings;
    let ours = our_commands();
    let filters = [
        ("filter_lanes", Filter::Lanes(vec![0, 1, -1])),
        ("filter_downstream", Filter::Downstream(50.0)),
        ("filter_upstream", Filter::Upstream(20.0)),
        ("filter_vtype", Filter::VType(s(&["car", "anomalous"]))),
    ];
    let python = python_messages();
    let mut checked = 0;
    for (name, commands) in &ours {
        assert_eq!(&bytes_of(commands), &python[*name], "{name}");
        checked += 1;
    }
    for (name, filter) in filters {
        let sub =
            Subscription::context(Domain::VEHICLE, "ego", Domain::VEHICLE, 1.0, &[]).filter(filter);
        assert_eq!(bytes_of(&sub.commands()[1..]), python[name], "{name}");
        checked += 1;
    }
    assert_eq!(checked, python.len(), "every message of the Python reference is compared");
    // The long route needs the extended command length (0, then four bytes).
    assert!(python["set_route_long"].starts_with("00"));
}

#[test]
fn golden_values_from_the_traci_protocol_docs() {
    // Each value with its type id, as TraCI's "Data types" page lays them out.
    let cases: Vec<(Value, &str)> = vec![
        (Value::UByte(200), "07c8"),
        (Value::Byte(-2), "08fe"),
        (Value::Int(-1073741824), "09c0000000"),
        (Value::Double(1.5), "0b3ff8000000000000"),
        (Value::String("ab".into()), "0c000000026162"),
        (Value::StringList(vec!["a".into(), "".into()]), "0e00000002000000016100000000"),
        (Value::DoubleList(vec![0.5]), "10000000013fe0000000000000"),
        (
            Value::Compound(vec![Value::Int(7), Value::String("x".into())]),
            "0f0000000209000000070c0000000178",
        ),
        (Value::Position2D(1.0, -1.0), "013ff0000000000000bff0000000000000"),
        (Value::Position3D(0.0, 0.0, 2.0), "03000000000000000000000000000000004000000000000000"),
        (Value::RoadMap("e".into(), 2.5, 1), "040000000165400400000000000001"),
        (Value::LonLat(0.0, 1.0), "0000000000000000003ff0000000000000"),
        (Value::Color(1, 2, 3, 4), "1101020304"),
        (Value::Polygon(vec![(1.0, 2.0)]), "06013ff00000000000004000000000000000"),
        (Value::Polygon(vec![]), "060000000000"),
    ];
    for (value, expected) in cases {
        let mut b = BytesMut::new();
        put_value(&mut b, &value);
        assert_eq!(hex(&b), expected, "{value:?}");
        let mut r = Reader::new(&b);
        assert_eq!(r.value().unwrap(), value);
        assert!(r.is_empty());
    }
}

#[test]
fn status_and_response_replies_decode() {
    // A refusal: [len 11][cmd 0xa4][0xff]["err!"]; a success: [len 7][0xa4][0x00][""]; the
    // response of a successful get: [len 17][0xb4][var 0x40][id "v"][double 3.0].
    let reply = hex_bytes("0ba4ff0000000465727221");
    let mut r = Reader::new(&reply);
    let status = codec::read_status(&mut r).unwrap();
    assert_eq!(
        (status.command, status.result, status.description.as_str()),
        (0xa4, RTYPE_ERR, "err!")
    );
    let ok = hex_bytes("07a40000000000");
    let status = codec::read_status(&mut Reader::new(&ok)).unwrap();
    assert!(status.is_ok());
    let response = hex_bytes("11b44000000001760b4008000000000000");
    let (id, mut body) = Reader::new(&response).command().unwrap();
    assert_eq!(id, RESPONSE_GET_VEHICLE_VARIABLE);
    let v = codec::read_variable_response(&mut body).unwrap();
    assert_eq!((v.variable, v.object.as_str(), v.value), (VAR_SPEED, "v", Value::Double(3.0)));
}

#[test]
fn context_subscription_response_decodes() {
    // A vehicle context around "ego" with two vehicles and one variable each; the second
    // variable result is an error (status 0xff with a string).
    let mut b = BytesMut::new();
    codec::put_command(&mut b, RESPONSE_SUBSCRIBE_VEHICLE_CONTEXT, |b| {
        codec::put_string(b, "ego");
        bytes::BufMut::put_u8(b, CMD_GET_VEHICLE_VARIABLE);
        bytes::BufMut::put_u8(b, 1);
        bytes::BufMut::put_i32(b, 2);
        for (id, ok) in [("a", true), ("b", false)] {
            codec::put_string(b, id);
            bytes::BufMut::put_u8(b, VAR_SPEED);
            bytes::BufMut::put_u8(b, if ok { RTYPE_OK } else { RTYPE_ERR });
            put_value(b, &if ok { Value::Double(4.0) } else { Value::String("gone".into()) });
        }
    });
    let (id, mut body) = Reader::new(&b).command().unwrap();
    let SubscriptionResult::Context(c) = codec::read_subscription(id, &mut body).unwrap() else {
        panic!("not a context")
    };
    assert_eq!(
        (c.object.as_str(), c.context_domain, c.objects.len()),
        ("ego", CMD_GET_VEHICLE_VARIABLE, 2)
    );
    assert_eq!(c.objects[0], ("a".to_owned(), vec![(VAR_SPEED, Ok(Value::Double(4.0)))]));
    assert_eq!(c.objects[1], ("b".to_owned(), vec![(VAR_SPEED, Err("gone".to_owned()))]));
}

#[test]
fn lengths_that_lie_are_refused_not_allocated() {
    // A string list that claims two billion items in a 9-byte buffer.
    let mut r = Reader::new(&[TYPE_STRINGLIST, 0x7f, 0xff, 0xff, 0xff, 0, 0, 0, 0]);
    assert!(matches!(r.value(), Err(DecodeError::Truncated { .. })));
    // A negative string length.
    let mut r = Reader::new(&[TYPE_STRING, 0xff, 0xff, 0xff, 0xfe]);
    assert!(matches!(r.value(), Err(DecodeError::Invalid { .. })));
    // Compounds nested beyond the limit.
    let mut deep = Vec::new();
    for _ in 0..=codec::MAX_DEPTH {
        deep.extend([TYPE_COMPOUND, 0, 0, 0, 1]);
    }
    deep.extend([TYPE_UBYTE, 1]);
    assert!(matches!(Reader::new(&deep).value(), Err(DecodeError::TooDeep { .. })));
    // A command whose length is shorter than its own header, and one longer than the buffer.
    assert!(matches!(Reader::new(&[1, 0xa4]).command(), Err(DecodeError::Invalid { .. })));
    assert!(matches!(Reader::new(&[9, 0xa4, 0]).command(), Err(DecodeError::Truncated { .. })));
    assert!(matches!(
        Reader::new(&[0, 0x7f, 0xff, 0xff, 0xff, 0xa4]).command(),
        Err(DecodeError::Truncated { .. })
    ));
    assert!(matches!(Reader::new(&[0x99]).value(), Err(DecodeError::UnknownType { id: 0x99, .. })));
}

fn hex_bytes(s: &str) -> Vec<u8> {
    (0..s.len()).step_by(2).map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap()).collect()
}

fn value_strategy() -> impl Strategy<Value = Value> {
    let finite = -1e12f64..1e12;
    let leaf = prop_oneof![
        any::<u8>().prop_map(Value::UByte),
        any::<i8>().prop_map(Value::Byte),
        any::<i32>().prop_map(Value::Int),
        any::<f64>()
            .prop_filter("NaN never equals itself", |v| !v.is_nan())
            .prop_map(Value::Double),
        ".{0,12}".prop_map(Value::String),
        prop::collection::vec(".{0,6}", 0..5).prop_map(Value::StringList),
        prop::collection::vec(finite.clone(), 0..5).prop_map(Value::DoubleList),
        (finite.clone(), finite.clone()).prop_map(|(x, y)| Value::Position2D(x, y)),
        (finite.clone(), finite.clone(), finite.clone())
            .prop_map(|(x, y, z)| Value::Position3D(x, y, z)),
        (".{0,6}", finite.clone(), any::<u8>()).prop_map(|(e, p, l)| Value::RoadMap(e, p, l)),
        prop::collection::vec((finite.clone(), finite.clone()), 0..300).prop_map(Value::Polygon),
        any::<[u8; 4]>().prop_map(|[r, g, b, a]| Value::Color(r, g, b, a)),
    ];
    leaf.prop_recursive(3, 24, 6, |inner| {
        prop::collection::vec(inner, 0..6).prop_map(Value::Compound)
    })
}

proptest! {
    #[test]
    fn every_value_round_trips(value in value_strategy()) {
        let mut b = BytesMut::new();
        put_value(&mut b, &value);
        let mut r = Reader::new(&b);
        prop_assert_eq!(r.value().unwrap(), value);
        prop_assert!(r.is_empty());
    }

    #[test]
    fn commands_round_trip_in_short_and_extended_form(id in any::<u8>(), body in prop::collection::vec(any::<u8>(), 0..600)) {
        let mut b = BytesMut::new();
        codec::put_command(&mut b, id, |b| b.extend_from_slice(&body));
        prop_assert_eq!(b[0] == 0, body.len() + 2 > 255);
        let mut r = Reader::new(&b);
        let (got, payload) = r.command().unwrap();
        prop_assert_eq!(got, id);
        prop_assert_eq!(&b[payload.span()], &body[..]);
        prop_assert!(r.is_empty());
    }

    /// Arbitrary bytes: every decoder returns, with a value or an error, and never panics.
    #[test]
    fn arbitrary_bytes_never_panic_the_decoder(bytes in prop::collection::vec(any::<u8>(), 0..256)) {
        let _ = Reader::new(&bytes).value();
        let _ = codec::read_status(&mut Reader::new(&bytes));
        let mut r = Reader::new(&bytes);
        if let Ok((id, mut body)) = r.command() {
            let _ = codec::read_subscription(id, &mut body.clone());
            let _ = codec::read_variable_response(&mut body);
        }
    }

    /// Corrupting one byte of a valid message: still no panic.
    #[test]
    fn corrupted_messages_never_panic(value in value_strategy(), at in any::<prop::sample::Index>(), byte in any::<u8>()) {
        let mut b = BytesMut::new();
        put_value(&mut b, &value);
        let i = at.index(b.len());
        b[i] = byte;
        let _ = Reader::new(&b).value();
    }
}

#[test]
fn constants_are_generated_from_the_installed_traci_constants_header() {
    let header = binary_sumo_home().join("include/libsumo/TraCIConstants.h");
    let out = Process::new(root().join(".venv/bin/python"))
        .arg(root().join("crates/core/src/traci/gen_constants.py"))
        .arg(&header)
        .output()
        .unwrap();
    assert!(out.status.success(), "gen_constants.py: {}", String::from_utf8_lossy(&out.stderr));
    let committed =
        std::fs::read_to_string(root().join("crates/core/src/traci/constants.rs")).unwrap();
    assert!(
        String::from_utf8(out.stdout).unwrap() == committed,
        "crates/core/src/traci/constants.rs differs from what gen_constants.py makes of {}; regenerate it",
        header.display()
    );
    assert_eq!(TRACI_VERSION, 22);
}

fn binary_sumo_home() -> std::path::PathBuf {
    let sumo = cosim::sumo::binary::find("sumo").expect("the set-up installs sumo");
    sumo.parent().and_then(Path::parent).unwrap().to_owned()
}
