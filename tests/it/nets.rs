//! The SUMO networks in sumo_nets/ run in the real `sumo` with their demand.

use std::process::Command;

use cosim::scenario::{LoadedScenario, Scenario};
use cosim::sumo::{binary, headless};

use crate::support::{load, root, scenario_path};

const ARMS: [&str; 4] = ["east", "north", "west", "south"];

fn run(scenario: &LoadedScenario, seed: u64, end_s: f64) -> headless::HeadlessRun {
    let args = scenario.sumo_args(seed);
    headless::run(&args, end_s).unwrap_or_else(|e| panic!("{}: {e}", scenario.scenario.name))
}

/// Scenario `name` with SUMO's own drivers only (`traffic.anomalous_share` 0).
fn own_drivers(name: &str) -> LoadedScenario {
    Scenario::load(&scenario_path(name), &["traffic.anomalous_share=0".parse().unwrap()]).unwrap()
}

#[test]
fn both_networks_run_120_s_with_traffic_on_every_arm() {
    for name in ["intersection", "roundabout"] {
        // The networks with SUMO's own drivers only (no drivers who ignore right of way).
        let scenario = own_drivers(name);
        let r = run(&scenario, 42, 120.0);
        for arm in ARMS {
            let departed = r.departed_by_edge.get(&format!("{arm}_in")).copied().unwrap_or(0);
            let arrived = r.arrived_by_edge.get(&format!("{arm}_out")).copied().unwrap_or(0);
            assert!(departed > 0, "{name}: no vehicle inserted on {arm}_in: {r:?}");
            assert!(arrived > 0, "{name}: no vehicle arrived on {arm}_out: {r:?}");
        }
        assert_eq!(r.teleports, 0, "{name}: {r:?}");
        assert_eq!(r.collisions, 0, "{name}: {r:?}");
        // Random arrivals may leave a vehicle or two waiting for its insertion at any moment;
        // a backed-up arm leaves a growing queue of them.
        assert!(r.waiting <= 2, "{name}: insertion backed up: {r:?}");
        assert!(r.warnings.is_empty(), "{name}: SUMO warned: {:?}", r.warnings);
        assert_eq!(r.by_vtype.keys().collect::<Vec<_>>(), ["car"], "{name}: {r:?}");
    }
}

#[test]
fn density_scales_the_demand() {
    let base = load("roundabout");
    let dense =
        Scenario::load(&scenario_path("roundabout"), &["traffic.density=2".parse().unwrap()])
            .unwrap();
    let (a, b) = (run(&base, 3, 300.0), run(&dense, 3, 300.0));
    let ratio = b.loaded as f64 / a.loaded as f64;
    assert!((1.6..2.4).contains(&ratio), "density 2 loaded {} vs {} vehicles", b.loaded, a.loaded);
}

#[test]
fn anomalous_share_brings_drivers_who_ignore_right_of_way() {
    let overrides = ["traffic.anomalous_share=0.5".parse().unwrap()];
    let scenario = Scenario::load(&scenario_path("intersection"), &overrides).unwrap();
    let r = run(&scenario, 5, 300.0);
    let (cars, anomalous) = (
        r.by_vtype.get("car").copied().unwrap_or(0),
        r.by_vtype.get("anomalous").copied().unwrap_or(0),
    );
    assert!(cars > 20 && anomalous > 20, "{:?}", r.by_vtype);
    let share = anomalous as f64 / (cars + anomalous) as f64;
    assert!((0.35..0.65).contains(&share), "share {share}: {:?}", r.by_vtype);
}

#[test]
fn same_seed_same_simulation() {
    let scenario = load("intersection");
    let (a, b, c) =
        (run(&scenario, 11, 200.0), run(&scenario, 11, 200.0), run(&scenario, 12, 200.0));
    assert_eq!(
        (a.loaded, &a.departed_by_edge, &a.arrived_by_edge),
        (b.loaded, &b.departed_by_edge, &b.arrived_by_edge)
    );
    assert_ne!(
        (a.loaded, &a.arrived_by_edge),
        (c.loaded, &c.arrived_by_edge),
        "seeds 11 and 12 gave the same run"
    );
}

#[test]
fn sumocfg_files_open_as_they_are() {
    let sumo = binary::find("sumo").expect("the set-up installs sumo");
    for name in ["intersection", "roundabout"] {
        let cfg = root().join("sumo_nets").join(format!("{name}.sumocfg"));
        let out = Command::new(&sumo).arg("-c").arg(&cfg).args(["--end", "30"]).output().unwrap();
        assert!(
            out.status.success(),
            "sumo -c {}: {}",
            cfg.display(),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn committed_nets_are_what_their_sources_build() {
    let out = tempfile::tempdir().unwrap();
    let status = Command::new("bash")
        .arg(root().join("sumo_nets/build.sh"))
        .arg(out.path())
        .output()
        .unwrap();
    assert!(status.status.success(), "build.sh: {}", String::from_utf8_lossy(&status.stderr));
    for name in ["intersection", "roundabout"] {
        let built = std::fs::read_to_string(out.path().join(format!("{name}.net.xml"))).unwrap();
        let committed =
            std::fs::read_to_string(root().join(format!("sumo_nets/{name}.net.xml"))).unwrap();
        assert!(
            built == committed,
            "sumo_nets/{name}.net.xml differs from what build.sh makes of its sources; rerun it"
        );
    }
}

#[test]
fn ego_routes_are_drivable_in_sumo() {
    // The ego's route, given to SUMO as a vehicle of its own type: it must depart and arrive.
    for name in ["intersection", "roundabout"] {
        let scenario = load(name);
        let ego = &scenario.scenario.ego;
        let dir = tempfile::tempdir().unwrap();
        let routes = dir.path().join("ego.rou.xml");
        std::fs::write(
            &routes,
            format!(
                r#"<routes><vehicle id="ego" type="{}" depart="0" departPos="{}" departSpeed="{}"><route edges="{}"/></vehicle></routes>"#,
                ego.vtype,
                scenario.start_lane_pos_m,
                ego.start_speed_mps,
                ego.route.join(" ")
            ),
        )
        .unwrap();
        let mut args = scenario.sumo_args(1);
        let cosim::sumo::args::Inputs::Files { routes: r, .. } = &mut args.inputs else {
            unreachable!()
        };
        *r = vec![routes];
        let r = headless::run(&args, 120.0).unwrap();
        let goal = ego.route.last().unwrap();
        assert_eq!(
            r.arrived_by_edge.get(goal),
            Some(&1),
            "{name}: the ego did not arrive on {goal}: {r:?}"
        );
    }
}

#[test]
fn the_intersection_carries_the_studys_demand_evenly() {
    // The study spawns 0.6 vehicles a second spread over the four arms; SUMO's drivers here
    // carry that across the junction on every arm, the minor ones included. The minor arms run
    // close to what they can take: a few vehicles may wait for their insertion at times, but
    // no queue grows without end.
    let scenario = own_drivers("intersection");
    for seed in [3, 11] {
        let r = run(&scenario, seed, 1800.0);
        let per_s = |n: u64| n as f64 / 1800.0;
        for arm in ARMS {
            let departed =
                per_s(r.departed_by_edge.get(&format!("{arm}_in")).copied().unwrap_or(0));
            assert!(
                (0.12..0.19).contains(&departed),
                "seed {seed}: {arm}_in inserted {departed:.3} veh/s: {r:?}"
            );
        }
        let arrived = per_s(r.arrived_by_edge.values().sum());
        assert!((0.5..0.66).contains(&arrived), "seed {seed}: {arrived:.3} veh/s crossed: {r:?}");
        assert!(r.waiting * 30 < r.loaded, "seed {seed}: insertion backed up: {r:?}");
    }
}
