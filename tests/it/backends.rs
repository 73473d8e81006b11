//! The three backends: the same SUMO arguments and seed give the same trajectories, value for
//! value, with and without an ego under TraCI control; libsumo and the native backend hold one
//! simulation per process; saved states restore the traffic on each.

use std::path::Path;
use std::process::Command as Process;

use cosim::backend::{BackendError, BackendKind, Control};

use crate::support::{children_named, load, root};

fn trace(net: &str, backend: &str, ego: Option<&[&str]>, out: &Path) -> String {
    let mut cmd = Process::new(assert_cmd::cargo::cargo_bin("cosim"));
    cmd.args(["-q", "trace", "--seed", "11", "--steps", "1000", "--backend", backend, "--sumocfg"])
        .arg(root().join(format!("sumo_nets/{net}.sumocfg")))
        .arg("--out")
        .arg(out);
    if let Some(route) = ego {
        cmd.arg("--ego-route").arg(route.join(",")).args(["--ego-depart-pos", "100"]);
    }
    let output = cmd.output().unwrap();
    assert!(
        output.status.success(),
        "{net}/{backend}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    std::fs::read_to_string(out).unwrap()
}

#[test]
fn every_backend_writes_the_same_trace() {
    let dir = tempfile::tempdir().unwrap();
    let intersection: &[&str] = &["south_in", "west_out"];
    let roundabout: &[&str] = &["south_in", "ring_south_east", "ring_east_north", "north_out"];
    for (net, route) in [("intersection", intersection), ("roundabout", roundabout)] {
        for ego in [None, Some(route)] {
            let case = format!("{net}{}", if ego.is_some() { " with an ego" } else { "" });
            let traci = trace(net, "traci", ego, &dir.path().join("traci.csv"));
            let rows = traci.lines().count();
            assert!(rows > 5000, "{case}: only {rows} rows");
            let ego_rows = traci.lines().filter(|l| l.contains(",ego,")).count();
            assert_eq!(ego_rows > 100, ego.is_some(), "{case}: {ego_rows} ego rows");
            for other in ["libsumo", "native"] {
                let theirs = trace(net, other, ego, &dir.path().join(format!("{other}.csv")));
                if let Some(i) = traci.lines().zip(theirs.lines()).position(|(a, b)| a != b) {
                    panic!(
                        "{case}: first difference at line {}:\n traci   {}\n {other:<7} {}",
                        i + 1,
                        traci.lines().nth(i).unwrap(),
                        theirs.lines().nth(i).unwrap()
                    );
                }
                assert_eq!(rows, theirs.lines().count(), "{case}: {other}");
            }
        }
    }
}

#[test]
fn a_second_in_process_simulation_is_refused() {
    for kind in [BackendKind::Libsumo, BackendKind::Native] {
        let mut first = kind.open().expect("the first simulation in this process");
        let err = kind.open().err().expect("a second one is refused");
        assert!(
            matches!(&err, BackendError::Unavailable(m) if m.contains("one simulation per process")),
            "{kind:?}: {err}"
        );
        // The first is untouched by the refusal and runs.
        first.load(&load("intersection").sumo_args(1)).unwrap();
        assert!((first.step(5.0).unwrap().time - 5.0).abs() < 1e-9, "{kind:?}");
        drop(first);
        // Once the first is gone, a new one may start.
        assert!(kind.open().is_ok(), "{kind:?}");
    }
}

/// What SUMO's saved state carries, on every backend: the traffic restored as it was saved
/// (every vehicle's position, speed, lane and distance), whatever ran in between.
#[test]
fn a_saved_state_restores_the_traffic_on_every_backend() {
    let dir = tempfile::tempdir().unwrap();
    let program = assert_cmd::cargo::cargo_bin("cosim");
    for kind in BackendKind::ALL {
        let mut backend = kind.open_apart(&program).unwrap();
        // Refused before anything is loaded, without a panic.
        backend.load_state(&dir.path().join("none.xml")).unwrap_err();
        backend.load(&load("intersection").sumo_args(5)).unwrap();
        backend.step(30.0).unwrap();
        let saved = backend.vehicles().unwrap();
        assert!(saved.len() > 5, "{kind:?}: traffic to save: {saved:?}");
        let file = |format: &str| dir.path().join(format!("{kind:?}.{format}"));
        for format in ["xml", "xml.gz"] {
            backend.save_state(&file(format)).unwrap();
            assert!(file(format).is_file(), "{kind:?}: {}", file(format).display());
        }
        for format in ["xml", "xml.gz"] {
            backend.step(47.0).unwrap();
            assert_ne!(backend.vehicles().unwrap(), saved, "{kind:?}: the traffic moved on");
            assert!((backend.load_state(&file(format)).unwrap() - 30.0).abs() < 1e-9, "{kind:?}");
            let restored = backend.vehicles().unwrap();
            assert_eq!(restored.len(), saved.len(), "{kind:?} {format}");
            for (a, b) in saved.iter().zip(&restored) {
                assert_eq!((&a.id, &a.lane), (&b.id, &b.lane), "{kind:?} {format}");
                for (x, y) in [(a.x, b.x), (a.y, b.y), (a.speed, b.speed), (a.distance, b.distance)]
                {
                    assert!((x - y).abs() < 0.01, "{kind:?} {format}: {a:?} became {b:?}");
                }
            }
            // The simulation goes on from the state, with the step's events.
            let report = backend.step(40.0).unwrap();
            assert!((report.time - 40.0).abs() < 1e-9, "{kind:?}");
            assert!(!report.departed.is_empty(), "{kind:?} {format}: departures after the state");
        }
        let missing = backend.load_state(&dir.path().join("missing.xml")).unwrap_err();
        assert!(missing.to_string().contains("missing.xml"), "{kind:?}: {missing}");
        backend.close().unwrap();
    }
}

/// The same scripted episode on each backend: the watched ego's surroundings and the events.
#[test]
fn every_backend_reports_the_same_steps() {
    let args = load("intersection").sumo_args(3);
    let reports: Vec<_> = BackendKind::ALL
        .into_iter()
        .map(|kind| {
            let mut backend = kind.open().unwrap();
            backend.load(&args).unwrap();
            backend.step(30.0).unwrap();
            backend
                .apply(&[Control::AddVehicle {
                    id: "ego".into(),
                    route: vec!["south_in".into(), "west_out".into()],
                    vtype: "ego".into(),
                    depart_lane: "best".into(),
                    depart_pos: 140.0,
                    depart_speed: 9.0,
                }])
                .unwrap();
            backend.step(30.1).unwrap();
            backend.watch("ego", 180.0).unwrap();
            backend.apply(&[Control::SetSpeedMode { id: "ego".into(), mode: 32 }]).unwrap();
            let mut steps = Vec::new();
            for k in 1..=12 {
                backend
                    .apply(&[Control::SetSpeed { id: "ego".into(), speed: [0.0, 9.0][k % 2] }])
                    .unwrap();
                steps.push(backend.step(30.1 + k as f64).unwrap());
            }
            backend.close().unwrap();
            steps
        })
        .collect();
    assert_eq!(reports[0], reports[1], "TraCI and libsumo");
    assert_eq!(reports[0], reports[2], "TraCI and native");
    let first = &reports[0][0];
    assert_eq!(
        first.watched.first().map(|v| v.id.as_str()),
        Some("ego"),
        "the watched vehicle comes first"
    );
    assert!(first.watched.len() > 2, "traffic around the ego: {:?}", first.watched);
    assert!(
        reports[0].iter().any(|r| !r.departed.is_empty()),
        "vehicles depart during the episode"
    );
}

fn kill(pid: u32) {
    assert!(Process::new("kill").args(["-9", &pid.to_string()]).status().unwrap().success());
    std::thread::sleep(std::time::Duration::from_millis(100));
}

fn alive(pid: u32) -> bool {
    // A zombie is dead for our purpose: it runs nothing.
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|s| !s.contains(") Z "))
}

#[test]
fn a_killed_member_is_lost_then_restarted_while_the_others_go_on() {
    let program = assert_cmd::cargo::cargo_bin("cosim");
    for (kind, process) in [
        (BackendKind::Libsumo, "cosim"),
        (BackendKind::Native, "cosim"),
        (BackendKind::Traci, "sumo"),
    ] {
        let mut vec = cosim::backend::vector::VecBackend::new(kind, 2, &program);
        let args: Vec<_> = (1..=2).map(|seed| load("roundabout").sumo_args(seed)).collect();
        assert!(vec.load_all(&args).iter().all(Result::is_ok));
        let step = |vec: &mut cosim::backend::vector::VecBackend, t: f64| {
            vec.step_all(vec![(Vec::new(), t), (Vec::new(), t)])
        };
        assert!(step(&mut vec, 5.0).iter().all(Result::is_ok));
        let pids = children_named(process);
        assert_eq!(pids.len(), 2, "{kind:?}: two {process} processes: {pids:?}");
        kill(pids[0]);
        let after = step(&mut vec, 6.0);
        assert_eq!(
            after.iter().filter(|r| matches!(r, Err(e) if e.is_lost())).count(),
            1,
            "{kind:?}: {after:?}"
        );
        assert_eq!(
            after.iter().filter(|r| r.is_ok()).count(),
            1,
            "{kind:?}: the other member goes on"
        );
        // The next episode starts a new process in place of the dead one.
        assert!(vec.load_all(&args).iter().all(Result::is_ok), "{kind:?}: restart");
        assert!(
            step(&mut vec, 3.0)
                .iter()
                .all(|r| r.as_ref().is_ok_and(|r| (r.time - 3.0).abs() < 1e-9))
        );
        let restarted = children_named(process);
        assert_eq!(restarted.len(), 2, "{kind:?}: {restarted:?}");
        drop(vec);
        for pid in restarted {
            assert!(!alive(pid), "{kind:?}: {process} {pid} outlived the vector");
        }
    }
}

#[test]
fn a_killed_or_interrupted_cosim_leaves_no_sumo_behind() {
    let dir = tempfile::tempdir().unwrap();
    for signal in ["-9", "-INT"] {
        let mut child = Process::new(assert_cmd::cargo::cargo_bin("cosim"))
            .args(["-q", "trace", "--backend", "traci", "--steps", "100000000", "--out"])
            .arg(dir.path().join("trace.csv"))
            .arg("--sumocfg")
            .arg(root().join("sumo_nets/intersection.sumocfg"))
            .spawn()
            .unwrap();
        let sumo = (0..200)
            .find_map(|_| {
                std::thread::sleep(std::time::Duration::from_millis(25));
                let children =
                    std::fs::read_to_string(format!("/proc/{0}/task/{0}/children", child.id()))
                        .unwrap_or_default();
                children.split_whitespace().next().and_then(|p| p.parse::<u32>().ok())
            })
            .expect("cosim trace starts SUMO");
        assert!(
            Process::new("kill")
                .args([signal, &child.id().to_string()])
                .status()
                .unwrap()
                .success()
        );
        child.wait().unwrap();
        let gone = (0..100).any(|_| {
            std::thread::sleep(std::time::Duration::from_millis(20));
            !alive(sumo)
        });
        assert!(gone, "SUMO {sumo} outlived cosim after kill {signal}");
    }
}

#[test]
fn a_panic_in_the_driver_leaves_no_worker_or_sumo_behind() {
    let program = assert_cmd::cargo::cargo_bin("cosim");
    for (kind, process) in [
        (BackendKind::Libsumo, "cosim"),
        (BackendKind::Native, "cosim"),
        (BackendKind::Traci, "sumo"),
    ] {
        let pids = std::sync::Mutex::new(Vec::new());
        let outcome = std::panic::catch_unwind(|| {
            let mut vec = cosim::backend::vector::VecBackend::new(kind, 2, &program);
            let args: Vec<_> = (1..=2).map(|s| load("intersection").sumo_args(s)).collect();
            assert!(vec.load_all(&args).iter().all(Result::is_ok));
            *pids.lock().unwrap() = children_named(process);
            panic!("the driver fails mid-episode");
        });
        assert!(outcome.is_err());
        let pids = pids.into_inner().unwrap();
        assert_eq!(pids.len(), 2, "{kind:?}: {pids:?}");
        for pid in pids {
            assert!(!alive(pid), "{kind:?}: {process} {pid} outlived the panic");
        }
    }
}

#[test]
fn a_refused_control_is_reported_and_the_simulation_goes_on() {
    for kind in BackendKind::ALL {
        let mut backend = kind.open().unwrap();
        backend.load(&load("roundabout").sumo_args(1)).unwrap();
        backend.apply(&[Control::SetSpeed { id: "nobody".into(), speed: 3.0 }]).unwrap();
        let err = backend.step(1.0).unwrap_err();
        assert!(
            matches!(&err, BackendError::Refused(m) if m.contains("nobody")),
            "{kind:?}: {err}"
        );
        assert!(
            (backend.step(2.0).unwrap().time - 2.0).abs() < 1e-9,
            "{kind:?}: the simulation goes on"
        );
    }
}

#[test]
fn a_pool_reports_a_member_whose_job_panicked_and_the_others_go_on() {
    use cosim::exec::pool::{MemberGone, Pool};
    let mut pool = Pool::new(3, |i, _| Ok::<usize, String>(i * 10)).unwrap();
    assert_eq!(pool.len(), 3);
    let answers = pool.each(|i, m| if i == 1 { panic!("member 1 fails") } else { *m + 1 });
    assert_eq!(answers, vec![Ok(1), Err(MemberGone(1)), Ok(21)]);
    assert_eq!(
        pool.each(|_, m| *m),
        vec![Ok(0), Err(MemberGone(1)), Ok(20)],
        "member 1 is gone for good"
    );
    let some = pool.call(vec![
        None,
        None,
        Some(Box::new(|m: &mut usize| *m * 2) as Box<dyn FnOnce(&mut usize) -> usize + Send>),
    ]);
    assert_eq!(some, vec![None, None, Some(Ok(40))]);
    let failed =
        Pool::new(2, |i, _| if i == 1 { Err(format!("member {i} cannot be made")) } else { Ok(i) });
    assert_eq!(failed.err(), Some("member 1 cannot be made".to_owned()));
}

/// The vehicles every second for `seconds` after the state at `state` is loaded into a
/// simulation just loaded with `args` (its seed).
fn continuation(
    backend: &mut dyn cosim::backend::Backend,
    args: Option<&cosim::sumo::SumoArgs>,
    state: &Path,
    seconds: u32,
) -> Vec<Vec<cosim::backend::VehicleState>> {
    if let Some(args) = args {
        backend.load(args).unwrap();
    }
    let start = backend.load_state(state).unwrap();
    (1..=seconds)
        .map(|s| {
            backend.step(start + f64::from(s)).unwrap();
            backend.vehicles().unwrap()
        })
        .collect()
}

/// What an episode start from a saved state can rest on (SUMO 1.28): a simulation loaded with
/// seed s, then the state, continues the same on every backend, in any process, however often
/// it is done, and differently with another seed. Loading the state again without loading the
/// simulation first does not repeat the continuation: the traffic's random draws go on from
/// where the process's generator stands (if this part fails, SUMO restores its generator with
/// a state now, and starts without a reload became reproducible).
#[test]
fn a_saved_state_and_a_seed_define_the_traffic_that_follows_on_every_backend() {
    let dir = tempfile::tempdir().unwrap();
    let program = assert_cmd::cargo::cargo_bin("cosim");
    for name in ["intersection", "roundabout"] {
        let scenario = load(name);
        let state = dir.path().join(format!("{name}.xml"));
        let mut saver = BackendKind::Traci.open_apart(&program).unwrap();
        saver.load(&scenario.sumo_args(5)).unwrap();
        saver.step(120.0).unwrap();
        saver.save_state(&state).unwrap();
        saver.close().unwrap();
        let (seed_9, seed_10) = (scenario.sumo_args(9), scenario.sumo_args(10));
        let mut reference = None;
        for kind in BackendKind::ALL {
            for process in 0..2 {
                let case = format!("{name}, {kind:?}, process {process}");
                let mut backend = kind.open_apart(&program).unwrap();
                let first = continuation(&mut *backend, Some(&seed_9), &state, 20);
                assert!(first[19].len() > 5, "{case}: traffic after the state: {:?}", first[19]);
                let reference = reference.get_or_insert_with(|| first.clone());
                assert!(*reference == first, "{case}: not the continuation of the first process");
                let again = continuation(&mut *backend, Some(&seed_9), &state, 20);
                assert!(again == first, "{case}: the same seed and state did not repeat");
                let other = continuation(&mut *backend, Some(&seed_10), &state, 20);
                assert!(other != first, "{case}: seed 10 continued as seed 9 did");
                let unloaded = continuation(&mut *backend, None, &state, 20);
                let unloaded_again = continuation(&mut *backend, None, &state, 20);
                assert!(
                    unloaded != unloaded_again,
                    "{case}: two loads of the state alone continued the same"
                );
                backend.close().unwrap();
            }
        }
    }
}
