//! `cosim report` on hand-made tables: hand-computed means, standard deviations, confidence
//! intervals and Welch p-values, and the files it writes.

use std::process::Command as Process;

use cosim::env::outcome::Outcome;
use cosim::metrics::stats::{mean_ci95, t95, welch};
use cosim::metrics::summary::summarize;
use cosim::metrics::{EpisodeRecord, Place, RunLabels, write_episodes};

use crate::support::root;

pub(crate) fn record(
    run: &str,
    algo: &str,
    trial: u32,
    episode: u64,
    outcome: Outcome,
    reward: f64,
) -> EpisodeRecord {
    let labels = RunLabels {
        run_id: run.into(),
        scenario: "intersection".into(),
        algo: algo.into(),
        backend: "libsumo".into(),
        phase: "test".into(),
        sumo_version: "1.28.0".into(),
    };
    let summary = crate::support::summary(outcome, reward, episode as f64);
    let at = Place { seed: episode, sumo_seed: episode, trial, episode, global_step: 0 };
    EpisodeRecord {
        cosim_version: "test".into(),
        ..EpisodeRecord::new(&labels, at, 0.01, &summary).unwrap()
    }
}

/// A trial of four episodes with `collisions` collisions (the rest successes).
fn trial(run: &str, algo: &str, trial: u32, collisions: usize) -> Vec<EpisodeRecord> {
    (0..4)
        .map(|i| {
            let outcome = if i < collisions { Outcome::Collision } else { Outcome::Success };
            record(
                run,
                algo,
                trial,
                u64::from(trial) * 10 + i as u64,
                outcome,
                if i < collisions { -5.0 } else { 1.0 },
            )
        })
        .collect()
}

/// DQN runs A (trials 50 %, 25 %) and B (75 %, 50 %); attention runs C (0, 0) and D (25, 25),
/// plus a sim_error episode in D that the rates must ignore, and training rows to skip.
fn tables() -> Vec<Vec<EpisodeRecord>> {
    let mut d = [trial("D", "attn-dqn", 0, 1), trial("D", "attn-dqn", 1, 1)].concat();
    d.push(record("D", "attn-dqn", 1, 99, Outcome::SimError, 0.0));
    let mut a = [trial("A", "dqn", 0, 2), trial("A", "dqn", 1, 1)].concat();
    let mut training = record("A", "dqn", 0, 500, Outcome::Collision, -5.0);
    training.phase = "train".into();
    a.push(training);
    vec![
        a,
        [trial("B", "dqn", 0, 3), trial("B", "dqn", 1, 2)].concat(),
        [trial("C", "attn-dqn", 0, 0), trial("C", "attn-dqn", 1, 0)].concat(),
        d,
    ]
}

fn close(a: f64, b: f64, tolerance: f64) -> bool {
    (a - b).abs() < tolerance
}

#[test]
fn the_summary_has_the_hand_computed_numbers() {
    let records: Vec<EpisodeRecord> = tables().concat();
    let rows = summarize(&records);
    assert_eq!(rows.iter().map(|r| r.algo.as_str()).collect::<Vec<_>>(), ["attn-dqn", "dqn"]);
    let (attn, dqn) = (&rows[0], &rows[1]);
    // DQN trials 50, 25, 75, 50: mean 50, sample std √(1250/3).
    assert!(
        close(dqn.collision.0, 50.0, 1e-9)
            && close(dqn.collision.1, (1250.0f64 / 3.0).sqrt(), 1e-9),
        "{dqn:?}"
    );
    assert!(close(dqn.success.0, 50.0, 1e-9) && close(dqn.freezing.0, 0.0, 1e-12));
    // Attention trials 0, 0, 25, 25 (the sim_error left out): mean 12.5, std √(625/3).
    assert!(
        close(attn.collision.0, 12.5, 1e-9)
            && close(attn.collision.1, (625.0f64 / 3.0).sqrt(), 1e-9),
        "{attn:?}"
    );
    assert_eq!((attn.n_runs, attn.n_trials, attn.n_episodes, attn.sim_error_count), (2, 4, 17, 1));
    // Attention: run C's trials 0, 0 and run D's 25, 25: no spread within a run, all of it
    // between the runs (std of 0 and 25).
    assert_eq!(attn.spread.within_run[0], 0.0, "{:?}", attn.spread);
    assert!(close(attn.spread.between_run[0], 12.5 * 2f64.sqrt(), 1e-9), "{:?}", attn.spread);
    assert_eq!(
        (dqn.n_runs, dqn.n_trials, dqn.n_episodes),
        (2, 4, 16),
        "training rows are not test episodes"
    );
    // Mean reward per trial: DQN (−5·2 + 2)/4 = −2, −0.5, −3.5, −2 → mean −2.
    assert!(close(dqn.reward.0, -2.0, 1e-9), "{}", dqn.reward.0);
    // Runs: attention 0 and 25, DQN 37.5 and 62.5. Equal variances, two each: Welch's df = 2,
    // t = −37.5 / √312.5, p = 2·(1 − F₂(|t|)) with F₂(t) = ½ + t / (2√(2 + t²)).
    let w = attn.collision_vs_dqn.expect("two runs each");
    assert!(close(w.difference, -37.5, 1e-9) && close(w.df, 2.0, 1e-9), "{w:?}");
    let t = 37.5 / 312.5f64.sqrt();
    let p = 2.0 * (1.0 - (0.5 + t / (2.0 * (2.0 + t * t).sqrt())));
    assert!(close(w.p, p, 1e-6), "{} vs {p}", w.p);
    let half = 4.302_652_729_911 * 312.5f64.sqrt();
    assert!(close(w.ci_low, -37.5 - half, 1e-4) && close(w.ci_high, -37.5 + half, 1e-4), "{w:?}");
    assert!(dqn.collision_vs_dqn.is_none(), "DQN is not compared with itself");
    // Near misses (TTC below 1.5 s without a collision; an episode's TTC is its number):
    // attention's trials 2/4, 0, 1/4 (episode 0 collided), 0 → 50, 0, 25, 0 %; DQN's none,
    // its episodes 0 and 1 having collided. Below 3 s: DQN's trial 0 of run A has episode 2.
    let ttc_1_5 = attn.scorecard[0].expect("the SSM extremes are in every table");
    let std = ((31.25f64.powi(2) + 3.0 * 18.75f64.powi(2) - 18.75f64.powi(2) + 6.25f64.powi(2))
        / 3.0)
        .sqrt();
    assert!(close(ttc_1_5.0, 18.75, 1e-9) && close(ttc_1_5.1, std, 1e-9), "{ttc_1_5:?}");
    assert_eq!(dqn.scorecard[0], Some((0.0, 0.0)));
    let vs = attn.scorecard_vs_dqn[0].expect("two runs each");
    assert!(close(vs.difference, 18.75, 1e-9), "runs 25 and 12.5 against 0 and 0: {vs:?}");
    assert!(close(dqn.scorecard[1].unwrap().0, 25.0 / 4.0, 1e-9), "{:?}", dqn.scorecard);
    assert!(
        dqn.scorecard[4].is_none(),
        "no per-step measures in these tables: {:?}",
        dqn.scorecard
    );
    assert!(
        close(dqn.min_ttc_median_s, 6.5, 1e-9),
        "median of 0..=3 and 10..=13, twice each: {}",
        dqn.min_ttc_median_s
    );
}

#[test]
fn student_t_quantiles_and_intervals() {
    // Table values of t(0.975).
    for (df, t) in
        [(1.0, 12.706_204_736), (2.0, 4.302_652_730), (4.0, 2.776_445_105), (30.0, 2.042_272_456)]
    {
        assert!(close(t95(df), t, 1e-6), "df {df}: {}", t95(df));
    }
    let (m, half) = mean_ci95(&[1.0, 2.0, 3.0]);
    assert!(close(m, 2.0, 1e-12) && close(half, 4.302_652_730 * 1.0 / 3f64.sqrt(), 1e-6));
    assert!(welch(&[1.0], &[2.0, 3.0]).is_none(), "fewer than two runs: no comparison");
}

#[test]
fn report_writes_its_tables_from_run_folders() {
    let dir = tempfile::tempdir().unwrap();
    for (i, table) in tables().iter().enumerate() {
        write_episodes(&dir.path().join(format!("runs/{i}/episodes.parquet")), table).unwrap();
    }
    let out = Process::new(assert_cmd::cargo::cargo_bin("cosim"))
        .arg("report")
        .arg(dir.path().join("runs"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("| collision | 50.00 (20.41) | 12.50 (14.43) |"), "{stdout}");
    let report = dir.path().join("runs/report");
    assert!(
        std::fs::read_to_string(report.join("summary.md")).unwrap().contains("## intersection")
    );
    let py = Process::new(root().join(".venv/bin/python"))
        .args(["-c", "import sys, pyarrow.parquet as pq; t = pq.read_table(sys.argv[1]); print(','.join(t.column_names)); print(t.num_rows)"])
        .arg(report.join("summary.parquet"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&py.stdout);
    assert_eq!(
        text.lines().next().unwrap(),
        "scenario,algo,n_runs,n_trials,n_episodes,collision_mean,collision_std,success_mean,success_std,freezing_mean,\
freezing_std,blocked_count,sim_error_count,reward_mean,reward_std,min_ttc_median_s,min_pet_median_s,collision_vs_dqn_diff,\
collision_vs_dqn_ci_low,collision_vs_dqn_ci_high,collision_vs_dqn_p,no_start_count,collision_within_run_std,\
success_within_run_std,freezing_within_run_std,collision_between_run_std,success_between_run_std,freezing_between_run_std,\
near_miss_ttc_1_5_mean,near_miss_ttc_1_5_std,near_miss_ttc_1_5_vs_dqn_diff,near_miss_ttc_1_5_vs_dqn_p,near_miss_ttc_3_mean,\
near_miss_ttc_3_std,near_miss_ttc_3_vs_dqn_diff,near_miss_ttc_3_vs_dqn_p,near_miss_pet_1_mean,near_miss_pet_1_std,\
near_miss_pet_1_vs_dqn_diff,near_miss_pet_1_vs_dqn_p,near_miss_drac_3_4_mean,near_miss_drac_3_4_std,\
near_miss_drac_3_4_vs_dqn_diff,near_miss_drac_3_4_vs_dqn_p,tet_mean,tet_std,tet_vs_dqn_diff,tet_vs_dqn_p,tit_mean,tit_std,\
tit_vs_dqn_diff,tit_vs_dqn_p,tet_serious_mean,tet_serious_std,tet_serious_vs_dqn_diff,tet_serious_vs_dqn_p,serious_conflicts_mean,serious_conflicts_std,\
serious_conflicts_vs_dqn_diff,serious_conflicts_vs_dqn_p,rms_jerk_mean,\
rms_jerk_std,rms_jerk_vs_dqn_diff,rms_jerk_vs_dqn_p,max_decel_mean,max_decel_std,max_decel_vs_dqn_diff,max_decel_vs_dqn_p,\
hard_brakings_mean,hard_brakings_std,hard_brakings_vs_dqn_diff,hard_brakings_vs_dqn_p"
    );
    assert_eq!(text.lines().nth(1), Some("2"));
    // The pictures: PNG and SVG, at their sizes.
    for (name, (w, h), word) in [
        ("training-intersection", (1400u32, 1000u32), "collision"),
        ("training-intersection-cumulative", (1400, 1000), "collision"),
        ("test-rates", (1400, 600), "collision"),
        ("min-ttc", (1400, 600), "min TTC"),
    ] {
        let png = std::fs::read(report.join(format!("plots/{name}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG", "{name}");
        let size = (
            u32::from_be_bytes(png[16..20].try_into().unwrap()),
            u32::from_be_bytes(png[20..24].try_into().unwrap()),
        );
        assert_eq!(size, (w, h), "{name}");
        assert!(png.len() > 10_000, "{name}: {} bytes is too little to hold a figure", png.len());
        let svg = std::fs::read_to_string(report.join(format!("plots/{name}.svg"))).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains(word), "{name}.svg");
    }
    let empty = tempfile::tempdir().unwrap();
    let out = Process::new(assert_cmd::cargo::cargo_bin("cosim"))
        .arg("report")
        .arg(empty.path())
        .output()
        .unwrap();
    assert!(
        !out.status.success()
            && String::from_utf8_lossy(&out.stderr).contains("no episodes.parquet under")
    );
}

#[test]
fn a_tally_gives_the_rates_of_the_episodes_added_so_far() {
    use cosim::metrics::{Rates, Tally};
    let episodes = [
        (Outcome::Collision, -5.0),
        (Outcome::Success, 1.0),
        (Outcome::SimError, 9.0),
        (Outcome::Frozen, 0.5),
        (Outcome::Blocked, 0.0),
    ];
    let mut tally = Tally::default();
    for (i, &(outcome, reward)) in episodes.iter().enumerate() {
        tally.add(outcome, reward);
        assert_eq!(tally.rates(), Rates::of_outcomes(episodes[..=i].iter().copied()), "after {i}");
    }
    // Four count: 25 % collision, 25 % success, 50 % freezing (blocked included).
    let r = tally.rates();
    assert_eq!((r.collision, r.success, r.freezing, r.mean_reward), (25.0, 25.0, 50.0, -0.875));
}
