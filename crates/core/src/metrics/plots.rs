//! The report's pictures, as PNG and SVG: the study's 4-panel training figure per scenario
//! (collision, success and freezing rate and total reward against training episode, each a
//! rolling 100-episode window, mean over runs with a 95% Student-t band, one colour per
//! algorithm), the same with cumulative rates since the start of training (as the study's
//! experiment-1 figures plot them), and a bar chart of the test rates (mean with the std over
//! trials).
//!
//! Text is drawn with the Roboto font that SUMO ships in its data folder.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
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
type OfRates = fn(&Rates) -> f64;
/// A rate (mean, std) of a summary row, for a bar.
type RateOf = fn(&SummaryRow) -> (f64, f64);
const WINDOW: usize = 100;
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

/// A curve over episodes: mean and the 95% band over runs.
struct Curve {
    algo: String,
    runs: usize,
    mean: Vec<f64>,
    low: Vec<f64>,
    high: Vec<f64>,
}

/// Which episodes each point of a training curve is the rates of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Window {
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

/// Per run, `f` of the rates of `window` at every episode; across runs, mean and band up to
/// the shortest run.
fn curves(records: &[&EpisodeRecord], f: OfRates, window: Window) -> Vec<Curve> {
    let mut by_algo: BTreeMap<&str, BTreeMap<&str, Vec<&EpisodeRecord>>> = BTreeMap::new();
    for r in records {
        by_algo.entry(r.algo.as_str()).or_default().entry(r.run_id.as_str()).or_default().push(r);
    }
    by_algo
        .into_iter()
        .map(|(algo, runs)| {
            let rolled: Vec<Vec<f64>> = runs
                .into_values()
                .map(|mut episodes| {
                    episodes.sort_by_key(|r| r.at.episode);
                    window.over(&episodes, f)
                })
                .collect();
            let len = rolled.iter().map(Vec::len).min().unwrap_or(0);
            let n = rolled.len();
            let (mut m, mut lo, mut hi) =
                (Vec::with_capacity(len), Vec::with_capacity(len), Vec::with_capacity(len));
            for i in 0..len {
                let at: Vec<f64> = rolled.iter().map(|r| r[i]).collect();
                let (mu, half) = mean_ci95(&at);
                let half = if n > 1 { half } else { 0.0 };
                m.push(mu);
                lo.push(mu - half);
                hi.push(mu + half);
            }
            Curve { algo: algo.to_owned(), runs: n, mean: m, low: lo, high: hi }
        })
        .collect()
}

fn draw_err(path: &Path) -> impl Fn(String) -> PlotError + '_ {
    move |message| PlotError::Draw { path: path.to_owned(), message }
}

fn training_panels<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    scenario: &str,
    records: &[&EpisodeRecord],
    window: Window,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let root = root
        .titled(
            &format!("{scenario}: training ({}, mean over runs, 95% band)", window.title()),
            (FONT, 22),
        )
        .map_err(|e| e.to_string())?;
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
        let cs = curves(&valid, f, window);
        let episodes = cs.iter().map(|c| c.mean.len()).max().unwrap_or(1).max(2);
        // The axis follows the means (bands over few runs are wide: they are cut at its ends).
        let (lo, hi) = cs
            .iter()
            .flat_map(|c| c.mean.iter())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
        let margin = 0.15 * (hi - lo).max(1e-3);
        let (lo, hi) = if label.ends_with("(%)") {
            (0.0, 100.0)
        } else if lo.is_finite() {
            (lo - margin, hi + margin)
        } else {
            (-1.0, 1.0)
        };
        let mut chart = ChartBuilder::on(&area)
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(52)
            .build_cartesian_2d(0..episodes, lo..hi)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("training episode")
            .y_desc(label)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, c) in cs.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let clamp = |v: f64| v.clamp(lo, hi);
            let band: Vec<(usize, f64)> = c
                .high
                .iter()
                .map(|v| clamp(*v))
                .enumerate()
                .chain(c.low.iter().map(|v| clamp(*v)).enumerate().rev())
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(band, colour.mix(0.12))))
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(LineSeries::new(
                    c.mean.iter().copied().enumerate(),
                    colour.stroke_width(2),
                ))
                .map_err(|e| e.to_string())?
                .label(format!("{} (n = {})", c.algo, c.runs))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(3))
                });
        }
        draw_legend(&mut chart)?;
    }
    root.present().map_err(|e| e.to_string())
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
        draw_legend(&mut chart)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Draws every picture into `dir`: `training-<scenario>.{png,svg}` (rolling) and
/// `training-<scenario>-cumulative.{png,svg}` for the scenarios with training episodes, `test-rates.{png,svg}` when there are test rows. Returns the files.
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
            save_png(&png, (1400, 1000), |area| training_panels(area, scenario, &here, window))?;
            save_svg(&svg, (1400, 1000), |area| training_panels(area, scenario, &here, window))?;
            files.extend([png, svg]);
        }
    }
    if !rows.is_empty() {
        let (png, svg) = (dir.join("test-rates.png"), dir.join("test-rates.svg"));
        save_png(&png, (1400, 600), |area| test_bars(area, rows))?;
        save_svg(&svg, (1400, 600), |area| test_bars(area, rows))?;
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

/// The legend of a chart's labelled series, in the plots' one style.
fn draw_legend<'a, DB: DrawingBackend + 'a, X: Ranged, Y: Ranged>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .draw()
        .map_err(|e| e.to_string())
}
