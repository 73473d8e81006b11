//! Episode pictures: each decision drawn from above — the network from its lane shapes, every
//! vehicle as an oriented rectangle at its true size (the ego in its own colour), the ego's
//! route, and for attention agents one line per head from the ego to each vehicle it attends
//! to (width ∝ weight) — with a caption. Frames go to a GIF, to numbered PNG/SVG files, or to
//! an RGB buffer (the Python package's `render_mode="rgb_array"`).

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::backend::VehicleState;
use crate::env::observation::Kinematics;
use crate::metrics::plots::{PlotError, save_png, save_svg};
use crate::sumo::net::Net;

/// Frame size, pixels.
pub const FRAME: (u32, u32) = (900, 900);
const FONT: &str = "sans-serif";
/// The ego's colour in a frame.
pub const EGO: RGBColor = RGBColor(220, 30, 30);
const HEADS: [RGBColor; 4] =
    [RGBColor(230, 25, 75), RGBColor(0, 130, 200), RGBColor(60, 180, 75), RGBColor(245, 130, 48)];

/// A frame's chart: metres both ways.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;
/// What drawing on a chart returns.
type Drawn<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// The caption under a frame's title: time, action, speed, reward so far and the outcome.
fn caption(frame: &Frame) -> String {
    format!(
        "t = {:.1} s   action {}   speed {:.1} m/s   reward so far {:.2}{}",
        frame.time_s,
        frame.action,
        frame.ego_speed_mps,
        frame.reward_so_far,
        frame.outcome.as_ref().map(|o| format!("   outcome: {o}")).unwrap_or_default()
    )
}

/// What one frame shows.
pub struct Frame {
    pub time_s: f64,
    pub action: String,
    pub ego_speed_mps: f64,
    pub reward_so_far: f64,
    pub outcome: Option<String>,
    pub vehicles: Vec<VehicleState>,
    /// Per head, the weight of each attended vehicle (by id); empty without attention.
    pub attention: Vec<Vec<(String, f64)>>,
    /// The observation the action was chosen from (none in the final frame).
    pub observation: Option<crate::env::observation::Observation>,
}

/// Where frames go.
pub enum Output {
    Gif(PathBuf),
    /// Numbered `frame-NNN.png` and `.svg` files.
    Frames(PathBuf),
}

impl Output {
    pub fn for_path(path: &Path) -> Output {
        if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("gif")) {
            Output::Gif(path.to_owned())
        } else {
            Output::Frames(path.to_owned())
        }
    }
}

/// The lanes drawn and the view's extent (metres): the whole network.
pub struct Scene<'a> {
    pub net: &'a Net,
    pub route: &'a [String],
    pub ego: &'a str,
    x: (f64, f64),
    y: (f64, f64),
}

impl<'a> Scene<'a> {
    /// A square view of `half_extent_m` metres around the junction centre `centre`, so that
    /// metres are the same both ways; `None` shows the whole network.
    pub fn new(
        net: &'a Net,
        route: &'a [String],
        ego: &'a str,
        centre: [f64; 2],
        half_extent_m: Option<f64>,
    ) -> Scene<'a> {
        let [cx, cy] = centre;
        let half = half_extent_m.unwrap_or_else(|| {
            let points =
                net.edges.values().flat_map(|e| e.lanes.iter()).flat_map(|l| l.shape.iter());
            points.fold(0.0f64, |m, (x, y)| m.max((x - cx).abs()).max((y - cy).abs())) * 1.05 + 5.0
        });
        Scene { net, route, ego, x: (cx - half, cx + half), y: (cy - half, cy + half) }
    }

    /// How many lanes a frame draws (every lane of the network, internal ones included).
    pub fn lane_count(&self) -> usize {
        self.net.edges.values().map(|e| e.lanes.len()).sum()
    }

    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        frame: &Frame,
    ) -> Result<(), String> {
        area.fill(&RGBColor(245, 245, 240)).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(area)
            .caption(caption(frame), (FONT, 20))
            .margin(8)
            .build_cartesian_2d(self.x.0..self.x.1, self.y.0..self.y.1)
            .map_err(|e| e.to_string())?;
        self.draw_roads(&mut chart).map_err(|e| e.to_string())?;
        self.draw_attention(&mut chart, frame).map_err(|e| e.to_string())?;
        self.draw_vehicles(&mut chart, frame).map_err(|e| e.to_string())?;
        if !frame.attention.is_empty() {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .label_font((FONT, 16))
                .draw()
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    /// The road: every lane as a grey band of its width; the ego's route on top.
    fn draw_roads<DB: DrawingBackend>(&self, chart: &mut Chart<'_, DB>) -> Drawn<DB> {
        let (w, _) = chart.plotting_area().dim_in_pixel();
        let px_per_m = f64::from(w) / (self.x.1 - self.x.0);
        for lane in self.net.edges.values().flat_map(|e| e.lanes.iter()) {
            let width = ((lane.width * px_per_m).round() as u32).max(1);
            let grey = RGBColor(170, 170, 170).stroke_width(width);
            chart.draw_series(std::iter::once(PathElement::new(lane.shape.clone(), grey)))?;
        }
        for edge in self.route.iter().filter_map(|id| self.net.edges.get(id)) {
            for lane in &edge.lanes {
                let blue = RGBColor(120, 170, 230).stroke_width(2);
                chart.draw_series(std::iter::once(PathElement::new(lane.shape.clone(), blue)))?;
            }
        }
        Ok(())
    }

    /// Attention lines under the vehicles: from the ego's centre to each attended vehicle's,
    /// one colour per head, with a legend entry per head.
    fn draw_attention<DB: DrawingBackend>(
        &self,
        chart: &mut Chart<'_, DB>,
        frame: &Frame,
    ) -> Drawn<DB> {
        let centre = |v: &VehicleState| {
            let k = Kinematics::of(v);
            (k.x, k.y)
        };
        let Some(ego) = frame.vehicles.iter().find(|v| v.id == self.ego) else { return Ok(()) };
        for (h, weights) in frame.attention.iter().enumerate() {
            let colour = HEADS[h % HEADS.len()];
            for (id, w) in weights {
                let Some(other) = frame.vehicles.iter().find(|v| v.id == *id) else { continue };
                if *w <= 1e-3 || other.id == ego.id {
                    continue;
                }
                let style = colour.mix(0.7).stroke_width((1.0 + 14.0 * w).round() as u32);
                let line = PathElement::new(vec![centre(ego), centre(other)], style);
                chart.draw_series(std::iter::once(line))?;
            }
            chart
                .draw_series(std::iter::once(PathElement::new(Vec::<(f64, f64)>::new(), colour)))?
                .label(format!("attention head {}", h + 1))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(4))
                });
        }
        Ok(())
    }

    /// Vehicles as oriented rectangles at their true size, the ego in red.
    fn draw_vehicles<DB: DrawingBackend>(
        &self,
        chart: &mut Chart<'_, DB>,
        frame: &Frame,
    ) -> Drawn<DB> {
        for v in &frame.vehicles {
            let k = Kinematics::of(v);
            let (hl, hw) = (v.length / 2.0, v.width.max(0.5) / 2.0);
            let corner =
                |a: f64, b: f64| (k.x + a * k.cos_h - b * k.sin_h, k.y + a * k.sin_h + b * k.cos_h);
            let body = vec![corner(hl, hw), corner(hl, -hw), corner(-hl, -hw), corner(-hl, hw)];
            let colour = if v.id == self.ego { EGO } else { RGBColor(40, 60, 90) };
            chart.draw_series(std::iter::once(Polygon::new(body, colour.filled())))?;
        }
        Ok(())
    }

    /// One frame as RGB pixels, row-major, [`FRAME`] in size.
    pub fn rgb(&self, frame: &Frame) -> Result<Vec<u8>, PlotError> {
        crate::metrics::plots::load_font()?;
        let mut pixels = vec![0; (FRAME.0 * FRAME.1 * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut pixels, FRAME).into_drawing_area();
            self.draw(&root, frame)
                .and_then(|()| root.present().map_err(|e| e.to_string()))
                .map_err(PlotError::InMemory)?;
        }
        Ok(pixels)
    }

    /// Draws `frames` to `output`; returns the files written.
    pub fn render(
        &self,
        frames: &[Frame],
        output: &Output,
        frame_delay_ms: u32,
    ) -> Result<Vec<PathBuf>, PlotError> {
        crate::metrics::plots::load_font()?;
        match output {
            Output::Gif(path) => {
                crate::atomic_file::write_via_scratch(path, "gif", |scratch| {
                    let failed = |message| PlotError::Draw { path: path.clone(), message };
                    let root = BitMapBackend::gif(scratch, FRAME, frame_delay_ms)
                        .map_err(|e| failed(e.to_string()))?
                        .into_drawing_area();
                    for frame in frames {
                        self.draw(&root, frame).map_err(failed)?;
                        root.present().map_err(|e| failed(e.to_string()))?;
                    }
                    Ok::<(), PlotError>(())
                })?;
                Ok(vec![path.clone()])
            }
            Output::Frames(dir) => {
                let mut files = Vec::new();
                for (i, frame) in frames.iter().enumerate() {
                    let (png, svg) = (
                        dir.join(format!("frame-{i:03}.png")),
                        dir.join(format!("frame-{i:03}.svg")),
                    );
                    save_png(&png, FRAME, |area| self.draw(&area, frame))?;
                    save_svg(&svg, FRAME, |area| self.draw(&area, frame))?;
                    files.extend([png, svg]);
                }
                Ok(files)
            }
        }
    }
}
