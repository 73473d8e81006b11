//! The training figure's curves and what is drawn of them: the mean over runs, a 95% band
//! only from three runs on with its edges at the mean ∓ the t-interval's half-width, and the
//! points kept of each pixel column.

use cosim::env::outcome::Outcome::{Collision, Success};
use cosim::metrics::EpisodeRecord;
use cosim::metrics::plots::{Band, Window, band_polygon, curves, line_points};

use crate::report::record;

/// Training runs of `algo`, one per string of outcomes ('c' a collision, 's' a success).
fn runs(algo: &str, outcomes: &[&str]) -> Vec<EpisodeRecord> {
    outcomes
        .iter()
        .enumerate()
        .flat_map(|(run, episodes)| {
            episodes.chars().enumerate().map(move |(episode, c)| {
                let outcome = if c == 'c' { Collision } else { Success };
                record(&format!("{algo}-{run}"), algo, 0, episode as u64, outcome, 0.0)
            })
        })
        .collect()
}

#[test]
fn a_band_needs_three_runs_and_its_edges_are_the_mean_and_the_t_interval() {
    let records =
        [runs("dqn", &["cssc", "sscc", "ccss"]), runs("attn-dqn", &["cs", "sc"])].concat();
    let refs: Vec<&EpisodeRecord> = records.iter().collect();
    let cs = curves(&refs, |r| r.collision, Window::Rolling);
    assert_eq!(
        cs.iter().map(|c| (c.algo.as_str(), c.runs)).collect::<Vec<_>>(),
        [("attn-dqn", 2), ("dqn", 3)]
    );
    assert_eq!(cs[0].mean, [50.0, 50.0], "two runs: a mean");
    assert!(cs[0].band.is_none(), "two runs: no band");
    // dqn's collision rates: 100, 0, 100 after the first episode (mean 66.7, std 57.7), then
    // 50, 0, 100 (mean 50, std 50), 33.3, 33.3, 66.7 and 50, 50, 50 (no spread).
    let t = 4.302_652_729_911 / 3f64.sqrt();
    let expected = [
        (200.0 / 3.0, t * (10_000.0f64 / 3.0).sqrt()),
        (50.0, t * 50.0),
        (400.0 / 9.0, t * 100.0 * 3f64.sqrt() / 9.0),
        (50.0, 0.0),
    ];
    let dqn = &cs[1];
    let band = dqn.band.as_ref().expect("three runs: a band");
    for (i, (mean, half)) in expected.iter().enumerate() {
        assert!((dqn.mean[i] - mean).abs() < 1e-9, "episode {i}: mean {}", dqn.mean[i]);
        assert!((band.low[i] - (mean - half)).abs() < 1e-6, "episode {i}: low {}", band.low[i]);
        assert!((band.high[i] - (mean + half)).abs() < 1e-6, "episode {i}: high {}", band.high[i]);
    }
}

#[test]
fn the_line_keeps_each_pixel_columns_first_last_lowest_and_highest_point() {
    let values = [3.0, 8.0, 1.0, 5.0, 9.0, 4.0, 6.0, 6.5, 2.0, 7.0, 0.0, 6.0];
    // Two columns of six episodes: 0..6 keeps 0 (first), 2 (lowest), 4 (highest), 5 (last);
    // 6..12 keeps 6, 9 (highest), 10 (lowest), 11.
    let kept: Vec<usize> = line_points(&values, 12, 2).into_iter().map(|(i, _)| i).collect();
    assert_eq!(kept, [0, 2, 4, 5, 6, 9, 10, 11]);
    let every: Vec<(usize, f64)> = values.iter().copied().enumerate().collect();
    assert_eq!(line_points(&values, 12, 400), every, "a pixel or more an episode: every point");
}

#[test]
fn the_band_is_one_polygon_along_its_upper_edge_and_back_along_its_lower() {
    let high = [5.0, 7.0, 6.0, 9.0, 8.0, 4.0];
    let low = [1.0, 0.0, 2.0, 3.0, -1.0, 2.5];
    let band = Band { low: low.to_vec(), high: high.to_vec() };
    let mut edges: Vec<(usize, f64)> = high.iter().copied().enumerate().collect();
    edges.extend(low.iter().copied().enumerate().rev());
    assert_eq!(band_polygon(&band, 6, 400), edges, "a column an episode: the edges themselves");
    // Two columns of three: each column's highest top and lowest bottom, at its middle episode.
    assert_eq!(band_polygon(&band, 6, 2), [(1, 7.0), (4, 9.0), (4, -1.0), (1, 0.0)]);
}
