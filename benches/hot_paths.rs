//! Criterion benches of cosim's hot pure-Rust paths: decoding a simulationStep reply that
//! carries a 15-vehicle context subscription, and building the 15 × 7 observation. The rest of
//! the speed figures (SUMO, backends, Python clients, learners) come from `cosim bench`.

use bytes::{BufMut, BytesMut};
use cosim::backend::VehicleState;
use cosim::env::observation::{EgoOnly, observe};
use cosim::scenario::Scenario;
use cosim::traci::codec::{self, Reader, Value};
use cosim::traci::constants::*;
use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;

/// The variables the backends read of every watched vehicle.
const VARS: [u8; 9] = cosim::backend::VEHICLE_VARS;

/// A plausible value of vehicle variable `var` for the `i`-th vehicle.
fn value_of(var: u8, i: usize) -> Value {
    match var {
        VAR_POSITION => Value::Position2D(1.6 + i as f64, -60.0),
        VAR_SPEED => Value::Double(8.5),
        VAR_ANGLE => Value::Double(90.0),
        VAR_LANE_ID => Value::String("east_in_0".into()),
        VAR_LANE_INDEX => Value::Int(0),
        VAR_LANEPOSITION => Value::Double(42.0),
        VAR_LENGTH => Value::Double(5.0),
        VAR_WIDTH => Value::Double(1.8),
        VAR_DISTANCE => Value::Double(120.0),
        other => panic!("the bench has no value for vehicle variable {other:#x}"),
    }
}

/// A simulationStep reply: OK status, one context response of 15 vehicles × the backends'
/// vehicle variables.
fn step_reply() -> BytesMut {
    let mut b = BytesMut::new();
    codec::put_command(&mut b, CMD_SIMSTEP, |b| {
        b.put_u8(RTYPE_OK);
        codec::put_string(b, "");
    });
    b.put_i32(1);
    codec::put_command(&mut b, RESPONSE_SUBSCRIBE_VEHICLE_CONTEXT, |b| {
        codec::put_string(b, "ego");
        b.put_u8(CMD_GET_VEHICLE_VARIABLE);
        b.put_u8(VARS.len() as u8);
        b.put_i32(15);
        for i in 0..15 {
            codec::put_string(b, &format!("east.{i}"));
            for var in VARS {
                b.put_u8(var);
                b.put_u8(RTYPE_OK);
                codec::put_value(b, &value_of(var, i));
            }
        }
    });
    b
}

fn decode(c: &mut Criterion) {
    let reply = step_reply().freeze();
    c.bench_function("codec/decode_step_reply_15x9", |b| {
        b.iter(|| {
            let mut r = Reader::new(&reply);
            let status = codec::read_status(&mut r).unwrap();
            let n = r.int().unwrap();
            let (id, mut body) = r.command().unwrap();
            std::hint::black_box((status, n, codec::read_subscription(id, &mut body).unwrap()))
        })
    });
}

fn observation(c: &mut Criterion) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = Scenario::load(&root.join("scenarios/intersection.toml"), &[])
        .unwrap()
        .scenario
        .observation;
    let vehicles: Vec<VehicleState> = (0..30)
        .map(|i| VehicleState {
            id: format!("v{i}"),
            x: (i as f64 * 7.0) % 150.0 - 75.0,
            y: (i as f64 * 13.0) % 150.0 - 75.0,
            speed: 8.0,
            angle: (i * 37 % 360) as f64,
            lane: "east_in_0".into(),
            lane_index: 0,
            lane_position: 10.0,
            length: 5.0,
            width: 1.8,
            distance: 0.0,
        })
        .collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    c.bench_function("observation/15x7_from_30_vehicles", |b| {
        b.iter(|| {
            std::hint::black_box(observe(
                &config,
                [0.0, 0.0],
                EgoOnly { signal: None, time_left: 1.0 },
                None,
                &vehicles[0],
                &vehicles,
                &mut rng,
            ))
        })
    });
}

criterion_group!(benches, decode, observation);
criterion_main!(benches);
