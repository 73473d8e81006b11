//! The TraCI client's speed, side by side in one run:
//! - `codec/decode_step_reply`: decoding a simulationStep reply that carries a context
//!   subscription of 15 vehicles × 4 variables (pure Rust, no socket);
//! - `decision/*`: one decision (setSpeed, then simulationStep over 1 s = 10 SUMO steps, with a
//!   context subscription around the ego and a simulation subscription) on the intersection's
//!   demand, by cosim's client and by SUMO's official Python client (the same loop in
//!   scripts/reference/traci_decision_loop.py), next to raw SUMO: the `sumo` binary running
//!   the same configuration with no client, per 10 steps;
//! - the same loops `windowed`: SUMO evaluates every subscription after every internal step,
//!   so the context is subscribed anew each decision for its target time alone (cosim batches
//!   that with the setSpeed; Python sends it as a command of its own).
//!
//! `cargo bench --bench traci`; the summary printed last gives each client's overhead above raw
//! SUMO and their ratio.

use std::path::PathBuf;
use std::process::Command as Process;
use std::time::{Duration, Instant};

use bytes::{BufMut, BytesMut};
use cosim::scenario::Scenario;
use cosim::sumo::{SumoArgs, binary};
use cosim::traci::codec::{self, Reader, Value};
use cosim::traci::constants::*;
use cosim::traci::domain::{Domain, Subscription, route, vehicle};
use cosim::traci::{Batch, Client, ConnectOptions};
use criterion::{Criterion, criterion_group, criterion_main};

const WARMUP_S: f64 = 30.0;
const DECISIONS_PER_EPISODE: usize = 13;
const CONTEXT_VARS: [u8; 4] = [VAR_POSITION, VAR_SPEED, VAR_ANGLE, VAR_LANE_INDEX];
const SPEEDS: [f64; 3] = [0.0, 4.5, 9.0];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn intersection_args() -> SumoArgs {
    let scenario = Scenario::load(&root().join("scenarios/intersection.toml"), &[]).expect("scenario");
    SumoArgs::for_scenario(&scenario, 1).expect("SUMO arguments")
}

/// A simulationStep reply: OK status, one context response of 15 vehicles × 4 variables.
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
        b.put_u8(CONTEXT_VARS.len() as u8);
        b.put_i32(15);
        for i in 0..15 {
            codec::put_string(b, &format!("east.{i}"));
            for (var, value) in CONTEXT_VARS.iter().zip([
                Value::Position2D(1.6 + i as f64, -60.0),
                Value::Double(8.5),
                Value::Double(90.0),
                Value::Int(0),
            ]) {
                b.put_u8(*var);
                b.put_u8(RTYPE_OK);
                codec::put_value(b, &value);
            }
        }
    });
    b
}

fn bench_codec(c: &mut Criterion) {
    let reply = step_reply().freeze();
    c.bench_function("codec/decode_step_reply_15x4", |b| {
        b.iter(|| {
            let mut r = Reader::new(&reply);
            let status = codec::read_status(&mut r).unwrap();
            let n = r.int().unwrap();
            let (id, mut body) = r.command().unwrap();
            let sub = codec::read_subscription(id, &mut body).unwrap();
            std::hint::black_box((status, n, sub))
        })
    });
}

/// cosim's client: `decisions` timed decisions over as many episodes as that takes.
async fn cosim_decisions(client: &mut Client, base: &SumoArgs, decisions: u64, seed: &mut u64, windowed: bool) -> Duration {
    let context = |begin: f64, end: f64| {
        Subscription::context(Domain::VEHICLE, "ego", Domain::VEHICLE, 180.0, &CONTEXT_VARS).between(begin, end)
    };
    let (mut timed, mut done) = (Duration::ZERO, 0);
    while done < decisions {
        let mut args = base.clone();
        args.seed = *seed;
        *seed += 1;
        client.load(&args.to_args()).await.unwrap();
        client.step(WARMUP_S).await.unwrap();
        client.set(route::add("ego_route", &["south_in".into(), "west_out".into()])).await.unwrap();
        let ego = vehicle::AddVehicle {
            route: "ego_route".into(),
            vtype: "ego".into(),
            depart_pos: "140".into(),
            depart_speed: "9".into(),
            ..Default::default()
        };
        client.set(vehicle::add("ego", &ego)).await.unwrap();
        client.step(0.0).await.unwrap();
        if !windowed {
            client.subscribe(&context(INVALID_DOUBLE_VALUE, INVALID_DOUBLE_VALUE)).await.unwrap();
        }
        client
            .subscribe(&Subscription::variables(
                Domain::SIMULATION,
                "",
                &[VAR_COLLIDING_VEHICLES_IDS, VAR_ARRIVED_VEHICLES_IDS],
            ))
            .await
            .unwrap();
        let mut now = client.get(cosim::traci::domain::simulation::time()).await.unwrap();
        for k in 0..DECISIONS_PER_EPISODE {
            if done >= decisions {
                break;
            }
            let started = Instant::now();
            now += 1.0;
            let mut batch = Batch::new();
            let set = batch.set(vehicle::set_speed("ego", SPEEDS[k % 3]));
            let subscribed = if windowed { batch.subscribe(&context(now, now)) } else { Vec::new() };
            let replies = client.execute(batch).await.unwrap();
            replies.take(&set).unwrap();
            subscribed.iter().for_each(|s| replies.take(s).unwrap());
            let results = client.step(now).await.unwrap();
            timed += started.elapsed();
            done += 1;
            let ego_present = results.iter().any(|r| matches!(r, codec::SubscriptionResult::Context(_)));
            if !ego_present {
                break;
            }
        }
    }
    timed
}

/// SUMO's Python client running the same loop; returns the time it measured itself. With
/// `cpu`, Python and its SUMO are pinned to that CPU as cosim's client and its SUMO are.
fn python_decisions(args_file: &std::path::Path, decisions: u64, cpu: Option<usize>, windowed: bool) -> Duration {
    let sumo_home = binary::find("sumo").unwrap().parent().unwrap().parent().unwrap().to_owned();
    let python = root().join(".venv/bin/python");
    let mut command = match cpu {
        Some(cpu) => {
            let mut c = Process::new("taskset");
            c.args(["-c", &cpu.to_string()]).arg(python);
            c
        }
        None => Process::new(python),
    };
    let out = command
        .arg(root().join("scripts/reference/traci_decision_loop.py"))
        .arg(args_file)
        .arg(decisions.to_string())
        .args(windowed.then_some("--windowed"))
        .env("SUMO_HOME", sumo_home)
        .output()
        .expect("run the Python reference");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // traci prints its own connection retries on stdout: the figure is the last line.
    let text = String::from_utf8_lossy(&out.stdout);
    Duration::from_secs_f64(text.lines().last().unwrap_or_default().trim().parse().expect("seconds"))
}

/// Raw SUMO: the wall time of `decisions` seconds of simulation after the warm-up, with no
/// client, measured as the difference of two runs (so loading the network cancels out).
fn raw_sumo_decisions(args: &SumoArgs, decisions: u64) -> Duration {
    let sumo = binary::find("sumo").unwrap();
    let run = |end: f64| {
        let started = Instant::now();
        let status = Process::new(&sumo)
            .args(args.to_args())
            .args(["--end", &end.to_string()])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .status()
            .unwrap();
        assert!(status.success());
        started.elapsed()
    };
    run(WARMUP_S + decisions as f64).saturating_sub(run(WARMUP_S))
}

fn bench_decisions(c: &mut Criterion) {
    let args = intersection_args();
    let runtime = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
    let mut client = runtime.block_on(async {
        Client::launch(&binary::find("sumo").unwrap(), &args, &ConnectOptions::co_located()).await.unwrap()
    });
    let dir = tempfile::tempdir().unwrap();
    let args_file = dir.path().join("sumo-args.txt");
    std::fs::write(&args_file, args.to_args().join("\n")).unwrap();

    let mut group = c.benchmark_group("decision");
    group.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(8));
    let mut seed = 1;
    let cpu = cosim::sumo::process::current_cpu();
    for windowed in [false, true] {
        let suffix = if windowed { "_windowed" } else { "" };
        group.bench_function(format!("cosim_traci{suffix}"), |b| {
            b.iter_custom(|iters| runtime.block_on(cosim_decisions(&mut client, &args, iters, &mut seed, windowed)))
        });
        for (name, pin) in [("python_traci", None), ("python_traci_same_cpu", cpu)] {
            group.bench_function(format!("{name}{suffix}"), |b| {
                b.iter_custom(|iters| {
                    python_decisions(&args_file, iters.max(50), pin, windowed).mul_f64(iters as f64 / iters.max(50) as f64)
                })
            });
        }
    }
    group.bench_function("raw_sumo", |b| {
        b.iter_custom(|iters| raw_sumo_decisions(&args, iters.max(200)).mul_f64(iters as f64 / iters.max(200) as f64))
    });
    group.finish();

    // One summary, measured side by side now, over the same number of decisions each.
    let n = 600;
    let raw = raw_sumo_decisions(&args, n) / n as u32;
    let us = |d: Duration| d.as_secs_f64() * 1e6;
    println!("\nper decision (10 SUMO steps), {n} decisions each; overhead = time above raw SUMO");
    println!("  raw SUMO                      {:>8.1} µs", us(raw));
    for windowed in [false, true] {
        let label = if windowed { "windowed context" } else { "context every step" };
        let cosim = runtime.block_on(cosim_decisions(&mut client, &args, n, &mut seed, windowed)) / n as u32;
        let python = python_decisions(&args_file, n, None, windowed) / n as u32;
        let pinned = python_decisions(&args_file, n, cpu, windowed) / n as u32;
        for (who, d) in [("cosim TraCI", cosim), ("Python traci", python), ("Python traci, 1 CPU", pinned)] {
            println!("  {who:<21} {label:<18} {:>8.1} µs  overhead {:>7.1} µs  ({:.2} × raw)", us(d), us(d) - us(raw), us(d) / us(raw));
        }
        let ratio = |p: Duration| (us(p) - us(raw)) / (us(cosim) - us(raw)).max(1e-3);
        println!("  overhead Python / cosim, {label}: {:.1} × ({:.1} × with Python on one CPU too)", ratio(python), ratio(pinned));
    }
    runtime.block_on(client.close()).ok();
}

criterion_group!(benches, bench_codec, bench_decisions);
criterion_main!(benches);
