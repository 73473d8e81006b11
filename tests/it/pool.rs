//! The state pool (`traffic.start = "pool"`): an episode started from a saved state repeats
//! on every backend and in other processes; the pool is named by what defines it and rebuilt
//! when damaged; training and test seeds never share a state; and pool starts measure what
//! warm-up starts measure.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use cosim::agent::baseline::Baseline;
use cosim::backend::BackendKind;
use cosim::env::JunctionEnv;
use cosim::env::pool::state_index;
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
    // The default pool: a test trial of the study's 100 episodes, and 1 000 training episodes,
    // each use a state once.
    let trial: BTreeSet<u32> =
        (0..100).map(|e| state_index(test_seed(3, 4, 100, e), 2000)).collect();
    assert_eq!(trial.len(), 100);
    let training: BTreeSet<u32> = (0..1000).map(|e| state_index(train_seed(3, e), 2000)).collect();
    assert_eq!(training.len(), 1000);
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

/// `cosim pool build` in a cache of its own; what it printed.
fn build(cache: &Path, more: &[&str]) -> String {
    let out = assert_cmd::Command::new(program())
        .env("COSIM_CACHE_DIR", cache)
        .args(["-q", "pool", "build"])
        .arg(scenario_path("intersection"))
        .args(["--size", "4"])
        .args(more)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{text}{}", String::from_utf8_lossy(&out.stderr));
    text
}

fn pools(cache: &Path) -> Vec<PathBuf> {
    let mut found: Vec<PathBuf> =
        std::fs::read_dir(cache.join("pools")).unwrap().flatten().map(|e| e.path()).collect();
    found.sort();
    found
}

#[test]
fn a_pool_is_named_by_what_defines_it_and_rebuilt_when_damaged() {
    let cache = tempfile::tempdir().unwrap();
    let built = |text: &str| text.contains("was built");
    assert!(built(&build(cache.path(), &[])), "a first build");
    assert!(!built(&build(cache.path(), &[])), "the whole pool is used again");
    let [pool] = pools(cache.path()).try_into().unwrap();
    let states = |pool: &Path| std::fs::read_dir(pool).unwrap().flatten().count();
    assert_eq!(states(&pool), 5, "4 states and the manifest");
    // Keys that shape the traffic name another pool; the challenger's does not.
    assert!(!built(&build(cache.path(), &["--set", "traffic.challenger_probability=0.2"])));
    assert!(built(&build(cache.path(), &["--set", "traffic.density=0.5"])));
    assert!(built(&build(cache.path(), &["--set", "traffic.pool_seed=7"])));
    assert_eq!(pools(cache.path()).len(), 3);
    // A truncated state, and a pool without its manifest, are rebuilt.
    let state = pool.join("00002.xml");
    let whole = std::fs::read(&state).unwrap();
    std::fs::write(&state, &whole[..whole.len() / 2]).unwrap();
    assert!(built(&build(cache.path(), &[])), "a truncated state is rebuilt");
    // The same traffic again (SUMO's header says when it was written).
    let traffic = |text: &str| text[text.find("<snapshot").unwrap()..].to_owned();
    let again = std::fs::read_to_string(&state).unwrap();
    assert!(traffic(&again) == traffic(&String::from_utf8(whole).unwrap()), "the same state");
    std::fs::remove_file(pool.join("pool.toml")).unwrap();
    assert!(built(&build(cache.path(), &[])), "a pool without its manifest is rebuilt");
    assert_eq!(pools(cache.path()).len(), 3, "in place of the damaged one");
    let leftovers = std::fs::read_dir(cache.path().join("pools")).unwrap().flatten();
    assert!(leftovers.filter(|e| e.file_name().to_string_lossy().starts_with('.')).count() == 0);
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
