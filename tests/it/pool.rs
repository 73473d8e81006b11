//! The state pool (`traffic.start = "pool"`, the default): an episode started from a saved
//! state repeats on every backend and in other processes; every backend builds the same state,
//! and an episode only its own; the pool is named by what defines it and a damaged state is
//! built again; training and test seeds never share a state; and pool starts measure what
//! warm-up starts measure.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use cosim::agent::baseline::Baseline;
use cosim::backend::BackendKind;
use cosim::env::JunctionEnv;
use cosim::env::pool::{StatePool, state_index};
use cosim::env::seeds::{test_seed, train_seed};
use cosim::scenario::{LoadedScenario, Scenario};
use cosim::study::starts::compare_starts;

use crate::env::scripted;
use crate::support::scenario_path;

fn program() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_cosim"))
}

fn pooled(name: &str, more: &[&str]) -> LoadedScenario {
    let overrides: Vec<_> =
        ["traffic.start=pool"].iter().chain(more).map(|o| o.parse().unwrap()).collect();
    Scenario::load(&scenario_path(name), &overrides).unwrap()
}

#[test]
fn training_and_test_seeds_start_from_disjoint_halves_of_the_pool() {
    for size in [2, 9, 2000] {
        let half = size / 2;
        for run in 0..4 {
            for episode in (0..20_000).step_by(7) {
                assert!(state_index(train_seed(run, episode), size) < half, "size {size}");
            }
            for trial in 0..12 {
                for episode in 0..100 {
                    let index = state_index(test_seed(run, trial, 100, episode), size);
                    assert!((half..2 * half).contains(&index), "size {size}: {index}");
                }
            }
        }
    }
    // The default pool: the study's whole test protocol of a model (100 trials of 100
    // episodes) and 10 000 training episodes each use a state once.
    let size =
        Scenario::load(&scenario_path("roundabout"), &[]).unwrap().scenario.traffic.pool_size;
    let tests: BTreeSet<u32> = (0..100)
        .flat_map(|trial| (0..100).map(move |e| state_index(test_seed(3, trial, 100, e), size)))
        .collect();
    assert_eq!(tests.len(), 10_000);
    let training: BTreeSet<u32> =
        (0..10_000).map(|e| state_index(train_seed(3, e), size)).collect();
    assert_eq!(training.len(), 10_000);
}

/// The same (state, seed) and actions give the same episode on each backend, each in two
/// processes; another seed from the same state gives another episode.
#[test]
fn a_pool_start_gives_the_same_episode_on_every_backend_and_in_another_process() {
    for name in ["intersection", "roundabout"] {
        let scenario = pooled(name, &["traffic.pool_size=6"]);
        let (train, test, reuse) = (4, test_seed(1, 0, 100, 2), 4 + 3);
        assert_eq!(state_index(train, 6), state_index(reuse, 6));
        let mut reference = None;
        for kind in BackendKind::ALL {
            for process in 0..2 {
                let case = format!("{name}, {kind:?}, process {process}");
                let backend = kind.open_apart(&program()).unwrap();
                let mut env = JunctionEnv::new(scenario.clone(), backend);
                let played = [scripted(&mut env, train), scripted(&mut env, test)];
                assert_eq!(played[0], scripted(&mut env, train), "{case}: the same seed again");
                assert_ne!(played[0], scripted(&mut env, reuse), "{case}: another seed, one state");
                let first = &played[0].0[0].obs;
                assert!(first.ids.iter().flatten().count() > 3, "{case}: traffic in view");
                let reference = reference.get_or_insert_with(|| played.clone());
                assert!(*reference == played, "{case}: not the first backend's episodes");
                env.close().unwrap();
            }
        }
    }
}

/// `cosim pool build` of the intersection's first four states in a cache of its own: how many
/// it found whole, and how many it built.
fn build(cache: &Path, more: &[&str]) -> (u32, u32) {
    build_size(cache, 4, more)
}

fn build_size(cache: &Path, size: u32, more: &[&str]) -> (u32, u32) {
    let out = assert_cmd::Command::new(program())
        .env("COSIM_CACHE_DIR", cache)
        .args(["-q", "pool", "build"])
        .arg(scenario_path("intersection"))
        .args(["--size", &size.to_string()])
        .args(more)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{text}{}", String::from_utf8_lossy(&out.stderr));
    let number = |before: &str| {
        let end = text.find(before).unwrap_or_else(|| panic!("{before:?} in {text}"));
        let start = text[..end].trim_end().rfind(' ').map_or(0, |i| i + 1);
        text[start..end].trim().parse().unwrap()
    };
    (number(" states found whole"), number(" built in"))
}

fn folders(dir: &Path) -> Vec<PathBuf> {
    let mut found: Vec<PathBuf> =
        std::fs::read_dir(dir).unwrap().flatten().map(|e| e.path()).collect();
    found.sort();
    found
}

/// What a state says of the traffic: SUMO's header (when and how it was written) and the seal
/// left out.
fn traffic(state: &[u8]) -> String {
    let text = String::from_utf8_lossy(state);
    let start = text.find("<snapshot").unwrap();
    let end = text.find("</snapshot>").unwrap();
    text[start..end].to_owned()
}

#[test]
fn a_pool_is_named_by_what_defines_it_and_a_damaged_state_is_built_again() {
    let cache = tempfile::tempdir().unwrap();
    assert_eq!(build(cache.path(), &[]), (0, 4), "a first build");
    assert_eq!(build(cache.path(), &[]), (4, 0), "whole states are used again");
    assert_eq!(build_size(cache.path(), 6, &[]), (4, 2), "a larger pool, the same states");
    let [pool] = folders(&cache.path().join("pools")).try_into().unwrap();
    assert_eq!(folders(&pool).len(), 7, "6 states and the manifest");
    // Keys that shape the traffic name another pool; the challenger's does not.
    assert_eq!(build(cache.path(), &["--set", "traffic.challenger_probability=0.2"]), (4, 0));
    assert_eq!(build(cache.path(), &["--set", "traffic.density=0.5"]), (0, 4));
    assert_eq!(build(cache.path(), &["--set", "traffic.pool_seed=7"]), (0, 4));
    assert_eq!(folders(&cache.path().join("pools")).len(), 3);
    // A truncated state, and one without its seal, are built again, with the same traffic.
    let state = pool.join("00002.xml");
    let whole = std::fs::read(&state).unwrap();
    let seal = whole[..whole.len() - 1].iter().rposition(|b| *b == b'\n').unwrap() + 1;
    let unsealed = &whole[..seal];
    assert!(String::from_utf8_lossy(unsealed).trim_end().ends_with("</snapshot>"));
    for damaged in [&whole[..whole.len() / 2], unsealed] {
        std::fs::write(&state, damaged).unwrap();
        assert_eq!(build(cache.path(), &[]), (3, 1), "a damaged state is built again");
        assert_eq!(traffic(&std::fs::read(&state).unwrap()), traffic(&whole), "the same state");
    }
    let hidden = |dir: &Path| {
        folders(dir).iter().any(|p| p.file_name().unwrap().to_string_lossy().starts_with('.'))
    };
    assert!(!hidden(&cache.path().join("pools")) && !hidden(&pool), "no temporary files left");
}

/// A state built on any backend holds the same traffic, and an episode builds only the state
/// it starts from.
#[test]
fn every_backend_builds_the_same_state_and_an_episode_only_its_own() {
    let scenario = pooled("roundabout", &["traffic.pool_size=40"]);
    let cache = tempfile::tempdir().unwrap();
    let seed = test_seed(2, 0, 100, 5);
    let mut built = vec![];
    for kind in BackendKind::ALL {
        let pool = StatePool::new(cache.path().join(kind.name()));
        let mut backend = kind.open_apart(&program()).unwrap();
        let state = pool.state_of(backend.as_mut(), &scenario, seed).unwrap();
        backend.close().unwrap();
        let name = format!("{:05}.xml", state_index(seed, 40));
        assert_eq!(state.file_name().unwrap().to_string_lossy(), name);
        assert_eq!(folders(pool.folder()).len(), 2, "{kind:?}: the state and the manifest");
        built.push(traffic(&std::fs::read(state).unwrap()));
    }
    assert!(built.iter().all(|t| *t == built[0]), "the backends' states differ");
}

/// The calibration check at a size that fits the suite (the 1 000-episode tables of every
/// scripted policy are in docs/performance.md): on the same test seeds, the idle policy's rates
/// and the vehicles in view at the first decision from pool starts do not differ from the
/// warm-up starts' at p < 0.001, and the vehicles in view agree within 15 % (a pool of states
/// from one long run would put about 2.5 times the traffic at the intersection).
#[test]
fn pool_starts_measure_what_warmup_starts_measure() {
    for name in ["intersection", "roundabout"] {
        let scenario = pooled(name, &["traffic.pool_size=100"]);
        let policies = [Baseline::Idle];
        let backend = (BackendKind::Traci, program());
        let compared = compare_starts(&scenario, &policies, (backend.0, &backend.1), 50).unwrap();
        for c in &compared {
            let p = c.p_values();
            assert!(p.iter().all(|p| *p > 0.001), "{name} {:?}: p {p:?}\n{c:?}", c.policy);
            let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
            let (warm, pool) = (mean(&c.warmup.in_view), mean(&c.pool.in_view));
            assert!(warm > 3.0, "{name}: traffic in view ({warm})");
            assert!((pool / warm - 1.0).abs() < 0.15, "{name}: in view {warm} against {pool}");
        }
    }
}
