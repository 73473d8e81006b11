//! The report's pictures, as PNG and SVG: the study's 4-panel training figure per scenario
//! (collision, success and freezing rate and total reward against training episode, each a
//! rolling 100-episode window, mean over runs with a 95% Student-t band from three runs on,
//! one colour per algorithm), the same with cumulative rates since the start of training (as the study's
//! experiment-1 figures plot them), a bar chart of the test rates (mean with the std over
//! trials), and the distribution of the test episodes' min TTC per algorithm (an ECDF).
//!
//! Text is drawn with the Roboto font that SUMO ships in its data folder.

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::coord::types::{RangedCoordf64, RangedCoordusize};
use plotters::prelude::*;

use super::stats::mean_ci95;
use super::summary::SummaryRow;
use super::{EpisodeRecord, Rates, Tally};

#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("no font for the plots: {0}")]
    Font(String),
    #[error("drawing {}: {message}", path.display())]
    Draw { path: PathBuf, message: String },
    #[error("drawing a frame in memory: {0}")]
    InMemory(String),
    #[error(transparent)]
    Write(#[from] crate::atomic_file::WriteError),
}

const FONT: &str = "sans-serif";

/// A figure of the rates of a window of episodes, for a training panel.
pub type OfRates = fn(&Rates) -> f64;
/// A rate (mean, std) of a summary row, for a bar.
type RateOf = fn(&SummaryRow) -> (f64, f64);
/// Episodes in a rolling window.
pub const WINDOW: usize = 100;
const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Registers SUMO's Roboto as the plots' font (once).
pub fn load_font() -> Result<(), PlotError> {
    static LOADED: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    LOADED
        .get_or_init(|| {
            let homes = [
                crate::sumo::binary::sumo_home().map(Path::to_path_buf),
                option_env!("COSIM_SUMO_HOME").map(PathBuf::from),
            ];
            let file = homes
                .into_iter()
                .flatten()
                .map(|h| h.join("data/font/Roboto-Medium.ttf"))
                .find(|p| p.is_file())
                .ok_or("SUMO's data/font/Roboto-Medium.ttf was not found (run the set-up)")?;
            let bytes = std::fs::read(&file).map_err(|e| format!("{}: {e}", file.display()))?;
            plotters::style::register_font(
                FONT,
                FontStyle::Normal,
                Box::leak(bytes.into_boxed_slice()),
            )
            .map_err(|_| format!("{} is not a font", file.display()))
        })
        .clone()
        .map_err(PlotError::Font)
}

/// Runs a 95% band needs: the t-interval of two runs is 12.7 standard errors either side of
/// the mean, which swings between nothing (where the runs agree) and the whole axis.
pub const BAND_MIN_RUNS: usize = 3;

/// A training curve of one algorithm: per episode, the mean over its runs and, from
/// [`BAND_MIN_RUNS`] runs on, the 95% band.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    pub algo: String,
    pub runs: usize,
    pub mean: Vec<f64>,
    pub band: Option<Band>,
}

/// The edges of a 95% band: per episode, the mean ∓ the half-width of its Student-t interval.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    pub low: Vec<f64>,
    pub high: Vec<f64>,
}

/// Which episodes each point of a training curve is the rates of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Window {
    /// The last [`WINDOW`] episodes.
    Rolling,
    /// Every episode since the start of training.
    Cumulative,
}

impl Window {
    /// `f` of the rates at every episode of a run's `episodes`, in order.
    fn over(self, episodes: &[&EpisodeRecord], f: OfRates) -> Vec<f64> {
        match self {
            Window::Rolling => (0..episodes.len())
                .map(|i| f(&Rates::of(episodes[i.saturating_sub(WINDOW - 1)..=i].iter().copied())))
                .collect(),
            Window::Cumulative => {
                let mut tally = Tally::default();
                episodes
                    .iter()
                    .map(|r| {
                        tally.add(r.outcome, r.summary.reward);
                        f(&tally.rates())
                    })
                    .collect()
            }
        }
    }

    fn title(self) -> String {
        match self {
            Window::Rolling => format!("rolling {WINDOW}-episode window"),
            Window::Cumulative => "cumulative since the start of training".into(),
        }
    }
}

/// Per algorithm of `records`, `f` of the rates of `window` at every episode of each run;
/// across its runs, the mean and band up to the shortest run.
pub fn curves(records: &[&EpisodeRecord], f: OfRates, window: Window) -> Vec<Curve> {
    let mut by_algo: BTreeMap<&str, BTreeMap<&str, Vec<&EpisodeRecord>>> = BTreeMap::new();
    for r in records {
        by_algo.entry(r.algo.as_str()).or_default().entry(r.run_id.as_str()).or_default().push(r);
    }
    by_algo
        .into_iter()
        .map(|(algo, runs)| {
            let per_run: Vec<Vec<f64>> = runs
                .into_values()
                .map(|mut episodes| {
                    episodes.sort_by_key(|r| r.at.episode);
                    window.over(&episodes, f)
                })
                .collect();
            across_runs(algo, &per_run)
        })
        .collect()
}

/// The mean of `per_run` at each episode up to the shortest run, and its band when there are
/// runs enough.
fn across_runs(algo: &str, per_run: &[Vec<f64>]) -> Curve {
    let len = per_run.iter().map(Vec::len).min().unwrap_or(0);
    let stats: Vec<(f64, f64)> =
        (0..len).map(|i| mean_ci95(&per_run.iter().map(|r| r[i]).collect::<Vec<_>>())).collect();
    let band = (per_run.len() >= BAND_MIN_RUNS).then(|| Band {
        low: stats.iter().map(|(m, half)| m - half).collect(),
        high: stats.iter().map(|(m, half)| m + half).collect(),
    });
    Curve {
        algo: algo.to_owned(),
        runs: per_run.len(),
        mean: stats.iter().map(|(m, _)| *m).collect(),
        band,
    }
}

/// Episodes `0..len` grouped by the pixel column they fall in, with `px` columns across
/// `0..span` episodes.
fn columns(len: usize, span: usize, px: usize) -> Vec<Range<usize>> {
    let column = |i: usize| i * px / span.max(1);
    let mut out: Vec<Range<usize>> = Vec::new();
    for i in 0..len {
        match out.last_mut() {
            Some(r) if column(r.start) == column(i) => r.end = i + 1,
            _ => out.push(i..i + 1),
        }
    }
    out
}

/// The points of a curve to draw its line through, `px` pixel columns across `span` episodes:
/// per column its first, lowest, highest and last point, in order: at most four a column,
/// and the line through them spans each column as the line through every point does.
pub fn line_points(values: &[f64], span: usize, px: usize) -> Vec<(usize, f64)> {
    let by_value = |a: &usize, b: &usize| values[*a].total_cmp(&values[*b]);
    columns(values.len(), span, px)
        .into_iter()
        .flat_map(|r| {
            let lowest = r.clone().min_by(by_value).unwrap_or(r.start);
            let highest = r.clone().max_by(by_value).unwrap_or(r.start);
            let mut keep = vec![r.start, lowest, highest, r.end - 1];
            keep.sort_unstable();
            keep.dedup();
            keep
        })
        .map(|i| (i, values[i]))
        .collect()
}

/// A band as one polygon, `px` pixel columns across `span` episodes: along the top the
/// highest upper edge of each column, back along the bottom the lowest lower edge, each at
/// the column's middle episode, so that the filled area has one top and one bottom a column.
pub fn band_polygon(band: &Band, span: usize, px: usize) -> Vec<(usize, f64)> {
    let cols = columns(band.low.len().min(band.high.len()), span, px);
    let middle = |r: &Range<usize>| (r.start + r.end - 1) / 2;
    let top = cols
        .iter()
        .map(|r| (middle(r), band.high[r.clone()].iter().copied().fold(f64::MIN, f64::max)));
    let bottom = cols
        .iter()
        .rev()
        .map(|r| (middle(r), band.low[r.clone()].iter().copied().fold(f64::MAX, f64::min)));
    top.chain(bottom).collect()
}

fn draw_err(path: &Path) -> impl Fn(String) -> PlotError + '_ {
    move |message| PlotError::Draw { path: path.to_owned(), message }
}

/// How a line wider than a pixel is drawn. SVG viewers stroke a path whole; plotters' bitmap
/// fills it as one polygon of its outline, which holes wherever a jagged line crosses that
/// outline, so there each segment is drawn on its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stroke {
    Whole,
    BySegment,
}

/// The training figure of a scenario's `records`: four panels, their lines drawn by `stroke`.
fn training_panels<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    scenario: &str,
    records: &[&EpisodeRecord],
    (window, stroke): (Window, Stroke),
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let title = format!(
        "{scenario}: training ({}; mean over runs, 95% band from {BAND_MIN_RUNS} runs on)",
        window.title()
    );
    let root = root.titled(&title, (FONT, 22)).map_err(|e| e.to_string())?;
    let panels: [(&str, OfRates); 4] = [
        ("collision rate (%)", |r| r.collision),
        ("success rate (%)", |r| r.success),
        ("freezing rate (%)", |r| r.freezing),
        ("total reward", |r| r.mean_reward),
    ];
    // The window runs over the episodes that count in rates.
    let valid: Vec<&EpisodeRecord> =
        records.iter().copied().filter(|r| r.outcome.counts_in_rates()).collect();
    for (area, (label, f)) in root.split_evenly((2, 2)).into_iter().zip(panels) {
        training_panel(&area, label, &curves(&valid, f, window), stroke)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// The y range of a panel: 0–100 for a rate, else the means' with a margin (bands over few
/// runs are wide: they are cut at its ends).
fn y_range(label: &str, cs: &[Curve]) -> Range<f64> {
    let (lo, hi) = cs
        .iter()
        .flat_map(|c| c.mean.iter())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
    let margin = 0.15 * (hi - lo).max(1e-3);
    if label.ends_with("(%)") {
        0.0..100.0
    } else if lo.is_finite() {
        lo - margin..hi + margin
    } else {
        -1.0..1.0
    }
}

/// One panel of the training figure: the curves `cs` of the value `label`, on a light grid.
fn training_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    label: &str,
    cs: &[Curve],
    stroke: Stroke,
) -> Result<(), String> {
    let episodes = cs.iter().map(|c| c.mean.len()).max().unwrap_or(1).max(2);
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(52)
        .build_cartesian_2d(0..episodes, y_range(label, cs))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_labels(8)
        .y_labels(6)
        .bold_line_style(BLACK.mix(0.1))
        .light_line_style(TRANSPARENT)
        .x_desc("training episode")
        .y_desc(label)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .draw()
        .map_err(|e| e.to_string())?;
    let columns = (episodes, chart.plotting_area().dim_in_pixel().0 as usize);
    let colour = |i: usize| COLOURS[i % COLOURS.len()];
    // Every band under every line.
    for (i, c) in cs.iter().enumerate() {
        if let Some(band) = &c.band {
            draw_band(&mut chart, band, colour(i), columns)?;
        }
    }
    for (i, c) in cs.iter().enumerate() {
        draw_line(&mut chart, c, colour(i), columns, stroke)?;
    }
    let corner = legend_corner(cs, &chart.y_range());
    draw_legend(&mut chart, corner)
}

/// The corner of a panel for its legend: the first of upper right, upper left, lower right
/// and lower left that the fewest points of the means fall in (a corner as wide as a third
/// of the panel, and as tall as the legend's lines).
fn legend_corner(cs: &[Curve], y: &Range<f64>) -> SeriesLabelPosition {
    use SeriesLabelPosition::{LowerLeft, LowerRight, UpperLeft, UpperRight};
    let span = cs.iter().map(|c| c.mean.len()).max().unwrap_or(0).max(1) as f64;
    let tall = 0.05 + 0.07 * cs.len() as f64;
    let inside = |right: bool, upper: bool| {
        let points = cs.iter().flat_map(|c| c.mean.iter().enumerate());
        points
            .filter(|(i, v)| {
                let (fx, fy) = (*i as f64 / span, (*v - y.start) / (y.end - y.start));
                (if right { fx > 2.0 / 3.0 } else { fx < 1.0 / 3.0 })
                    && (if upper { fy > 1.0 - tall } else { fy < tall })
            })
            .count()
    };
    let corners = [
        (UpperRight, true, true),
        (UpperLeft, false, true),
        (LowerRight, true, false),
        (LowerLeft, false, false),
    ];
    corners
        .into_iter()
        .min_by_key(|(_, right, upper)| inside(*right, *upper))
        .map_or(UpperRight, |(corner, ..)| corner)
}

/// A curve's band in `colour`, cut at the axis' ends, `px` pixel columns across `span`
/// episodes.
fn draw_band<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordusize, RangedCoordf64>>,
    band: &Band,
    colour: RGBColor,
    (span, px): (usize, usize),
) -> Result<(), String> {
    let y = chart.y_range();
    let polygon: Vec<(usize, f64)> = band_polygon(band, span, px)
        .into_iter()
        .map(|(x, v)| (x, v.clamp(y.start, y.end)))
        .collect();
    chart
        .draw_series(std::iter::once(Polygon::new(polygon, colour.mix(0.2).filled())))
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// A curve's line in `colour`, `px` pixel columns across `span` episodes, with its legend
/// entry.
fn draw_line<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordusize, RangedCoordf64>>,
    c: &Curve,
    colour: RGBColor,
    (span, px): (usize, usize),
    stroke: Stroke,
) -> Result<(), String> {
    let points = line_points(&c.mean, span, px);
    let style = colour.stroke_width(2);
    let paths: Vec<PathElement<(usize, f64)>> = match stroke {
        Stroke::Whole => vec![PathElement::new(points, style)],
        Stroke::BySegment => {
            points.windows(2).map(|w| PathElement::new(w.to_vec(), style)).collect()
        }
    };
    let label = match c.band {
        Some(_) => format!("{} (n = {})", c.algo, c.runs),
        None => format!("{} (n = {}: no band)", c.algo, c.runs),
    };
    chart
        .draw_series(paths)
        .map_err(|e| e.to_string())?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(3)));
    Ok(())
}

fn test_bars<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    rows: &[SummaryRow],
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let root = root
        .titled("test rates: mean over trials, std as error bars", (FONT, 22))
        .map_err(|e| e.to_string())?;
    let scenarios: Vec<&str> = rows
        .iter()
        .map(|r| r.scenario.as_str())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    let areas = root.split_evenly((1, scenarios.len().max(1)));
    for (area, scenario) in areas.into_iter().zip(&scenarios) {
        let here: Vec<&SummaryRow> = rows.iter().filter(|r| r.scenario == *scenario).collect();
        let groups = here.len() * 4;
        let mut chart = ChartBuilder::on(&area)
            .caption(*scenario, (FONT, 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(52)
            // Room below 0 for the algorithms' names under their groups of bars.
            .build_cartesian_2d(0.0..groups as f64, -9.0..100.0)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .y_label_formatter(&|y: &f64| if *y < 0.0 { String::new() } else { format!("{y:.0}") })
            .y_desc("% of test episodes")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(|e| e.to_string())?;
        let centred = TextStyle::from((FONT, 15)).pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Center,
        ));
        chart
            .draw_series(here.iter().enumerate().map(|(g, r)| {
                Text::new(r.algo.clone(), (g as f64 * 4.0 + 2.0, -4.5), centred.clone())
            }))
            .map_err(|e| e.to_string())?;
        let metrics: [(&str, RateOf, RGBColor); 3] = [
            ("collision", |r| r.collision, COLOURS[3]),
            ("success", |r| r.success, COLOURS[2]),
            ("freezing", |r| r.freezing, COLOURS[0]),
        ];
        for (m, (label, value, colour)) in metrics.into_iter().enumerate() {
            let bars = here.iter().enumerate().map(|(g, r)| {
                let x = g as f64 * 4.0 + 0.5 + m as f64;
                Rectangle::new([(x, 0.0), (x + 0.9, value(r).0)], colour.filled())
            });
            chart.draw_series(bars).map_err(|e| e.to_string())?.label(label).legend(
                move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled()),
            );
            let errors = here.iter().enumerate().map(|(g, r)| {
                let (mu, s) = value(r);
                let x = g as f64 * 4.0 + 0.95 + m as f64;
                ErrorBar::new_vertical(
                    x,
                    (mu - s).max(0.0),
                    mu,
                    (mu + s).min(100.0),
                    BLACK.filled(),
                    6,
                )
            });
            chart.draw_series(errors).map_err(|e| e.to_string())?;
        }
        draw_legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// The x axis of [`min_ttc_ecdf`], seconds.
const ECDF_TTC_S: f64 = 6.0;

/// Per scenario, one curve per algorithm: the percent of its test episodes counting in rates
/// that did not collide and whose min TTC (SUMO's SSM) was at most x — at 1.5 s and 3 s the
/// scorecard's near misses; episodes without a conflict never rise.
fn min_ttc_ecdf<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    test: &[&EpisodeRecord],
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let root = root
        .titled("min TTC of the test episodes that did not collide (SUMO's SSM)", (FONT, 22))
        .map_err(|e| e.to_string())?;
    let mut by: BTreeMap<&str, BTreeMap<&str, Vec<&EpisodeRecord>>> = BTreeMap::new();
    for r in test.iter().filter(|r| r.outcome.counts_in_rates()) {
        by.entry(r.scenario.as_str()).or_default().entry(r.algo.as_str()).or_default().push(r);
    }
    let areas = root.split_evenly((1, by.len().max(1)));
    for (area, (scenario, algos)) in areas.into_iter().zip(&by) {
        let mut chart = ChartBuilder::on(&area)
            .caption(*scenario, (FONT, 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(52)
            .build_cartesian_2d(0.0..ECDF_TTC_S, 0.0..100.0)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .bold_line_style(BLACK.mix(0.1))
            .light_line_style(TRANSPARENT)
            .y_label_formatter(&|y: &f64| format!("{y:.0}"))
            .x_desc("min TTC (s)")
            .y_desc("% of test episodes with min TTC ≤ x")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(|e| e.to_string())?;
        for threshold in [1.5, 3.0] {
            let line =
                PathElement::new(vec![(threshold, 0.0), (threshold, 100.0)], BLACK.mix(0.35));
            chart.draw_series(std::iter::once(line)).map_err(|e| e.to_string())?;
        }
        for (i, (algo, episodes)) in algos.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let mut ttc: Vec<f64> = episodes
                .iter()
                .filter(|r| r.outcome != crate::env::outcome::Outcome::Collision)
                .filter_map(|r| r.summary.ssm.min_ttc_s)
                .collect();
            ttc.sort_by(f64::total_cmp);
            let share = |k: usize| 100.0 * k as f64 / episodes.len() as f64;
            let mut steps = vec![(0.0, 0.0)];
            for (k, t) in ttc.iter().enumerate().filter(|(_, t)| **t <= ECDF_TTC_S) {
                steps.extend([(*t, share(k)), (*t, share(k + 1))]);
            }
            let last = steps.last().map_or(0.0, |p| p.1);
            steps.push((ECDF_TTC_S, last));
            chart
                .draw_series(std::iter::once(PathElement::new(steps, colour.stroke_width(2))))
                .map_err(|e| e.to_string())?
                .label(format!("{algo} (n = {})", episodes.len()))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(3))
                });
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Draws every picture into `dir`: `training-<scenario>.{png,svg}` (rolling) and
/// `training-<scenario>-cumulative.{png,svg}` for the scenarios with training episodes, `test-rates.{png,svg}` and `min-ttc.{png,svg}` when there are test rows. Returns the files.
pub fn draw_all(
    dir: &Path,
    records: &[EpisodeRecord],
    rows: &[SummaryRow],
) -> Result<Vec<PathBuf>, PlotError> {
    load_font()?;
    let mut files = Vec::new();
    let train: Vec<&EpisodeRecord> = records.iter().filter(|r| r.phase == super::TRAIN).collect();
    let scenarios: std::collections::BTreeSet<&str> =
        train.iter().map(|r| r.scenario.as_str()).collect();
    for scenario in scenarios {
        let here: Vec<&EpisodeRecord> =
            train.iter().copied().filter(|r| r.scenario == scenario).collect();
        for (window, suffix) in [(Window::Rolling, ""), (Window::Cumulative, "-cumulative")] {
            let (png, svg) = (
                dir.join(format!("training-{scenario}{suffix}.png")),
                dir.join(format!("training-{scenario}{suffix}.svg")),
            );
            save_png(&png, (1400, 1000), |area| {
                training_panels(area, scenario, &here, (window, Stroke::BySegment))
            })?;
            save_svg(&svg, (1400, 1000), |area| {
                training_panels(area, scenario, &here, (window, Stroke::Whole))
            })?;
            files.extend([png, svg]);
        }
    }
    if !rows.is_empty() {
        let (png, svg) = (dir.join("test-rates.png"), dir.join("test-rates.svg"));
        save_png(&png, (1400, 600), |area| test_bars(area, rows))?;
        save_svg(&svg, (1400, 600), |area| test_bars(area, rows))?;
        files.extend([png, svg]);
        let test: Vec<&EpisodeRecord> = records.iter().filter(|r| r.phase == super::TEST).collect();
        let (png, svg) = (dir.join("min-ttc.png"), dir.join("min-ttc.svg"));
        save_png(&png, (1400, 600), |area| min_ttc_ecdf(area, &test))?;
        save_svg(&svg, (1400, 600), |area| min_ttc_ecdf(area, &test))?;
        files.extend([png, svg]);
    }
    Ok(files)
}

/// Draws a `size` picture with `draw` and writes it to `path` as PNG, through the one writer.
pub fn save_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(DrawingArea<BitMapBackend, Shift>) -> Result<(), String>,
) -> Result<(), PlotError> {
    crate::atomic_file::write_via_scratch(path, "png", |scratch| {
        let area = BitMapBackend::new(scratch, size).into_drawing_area();
        draw(area.clone())
            .and_then(|()| area.present().map_err(|e| e.to_string()))
            .map_err(draw_err(path))
    })
}

/// Draws a `size` picture with `draw` and writes it to `path` as SVG, through the one writer.
pub fn save_svg(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(DrawingArea<SVGBackend, Shift>) -> Result<(), String>,
) -> Result<(), PlotError> {
    let mut text = String::new();
    {
        let area = SVGBackend::with_string(&mut text, size).into_drawing_area();
        draw(area.clone())
            .and_then(|()| area.present().map_err(|e| e.to_string()))
            .map_err(draw_err(path))?;
    }
    Ok(crate::atomic_file::write_atomically(path, |w| w.write_all(text.as_bytes()))?)
}

/// The legend of a chart's labelled series at `position`, in the plots' one style.
fn draw_legend<'a, DB: DrawingBackend + 'a, X: Ranged, Y: Ranged>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    position: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .draw()
        .map_err(|e| e.to_string())
}
