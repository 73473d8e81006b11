//! sumo-gui under the TraCI backend, for a person at a display: its options and command line,
//! the pace of the steps, the zoom that frames the watched vehicle, and the screenshots.
//!
//! TraCI cannot change sumo-gui's delay (SUMO 1.28 has no such command), so sumo-gui runs
//! with none and cosim keeps the pace: the warm-up runs at full speed, and once a vehicle is
//! watched every simulation step waits until the delay has passed since the one before.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use crate::traci::domain::Set;
use crate::traci::domain::gui::{self, DEFAULT_VIEW};

/// What sumo-gui does when the simulation is closed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AtEnd {
    /// Keeps the final state on screen; closing waits until a person closes the window.
    Hold,
    /// Quits at once.
    Exit,
}

#[derive(Debug, Clone, PartialEq)]
pub struct GuiOptions {
    /// Wall-clock time between simulation steps once a vehicle is watched.
    pub delay: Duration,
    /// Half the view's shorter side around the watched vehicle, metres.
    pub view_m: f64,
    pub at_end: AtEnd,
    /// A folder for a PNG of the view after each advance once a vehicle is watched
    /// ([`screenshot_name`]).
    pub screenshots: Option<PathBuf>,
    /// sumo-gui's window, (width, height) pixels; `None`: sumo-gui's own.
    pub window: Option<(u32, u32)>,
}

impl GuiOptions {
    /// sumo-gui's arguments: running at once, without a delay of its own.
    pub fn args(&self) -> Vec<String> {
        let quit = if self.at_end == AtEnd::Exit { "true" } else { "false" };
        let mut args: Vec<String> =
            ["--start", "true", "--delay", "0", "--quit-on-end", quit].map(String::from).into();
        if let Some((width, height)) = self.window {
            args.extend(["--window-size".to_owned(), format!("{width},{height}")]);
        }
        args
    }
}

/// The name of the `n`th screenshot: 0 for the first advance with a watched vehicle (the
/// episode's first observation), then one per decision.
pub fn screenshot_name(n: u32) -> String {
    format!("{n:04}.png")
}

/// A sumo-gui run: its options, the time of the last paced step, the screenshots taken.
#[derive(Debug)]
pub struct Gui {
    pub options: GuiOptions,
    last_step: Option<Instant>,
    shots: u32,
}

impl Gui {
    pub fn new(options: GuiOptions) -> Gui {
        Gui { options, last_step: None, shots: 0 }
    }

    /// Starts pacing afresh (a new watch): its first step does not wait.
    pub fn restart_pace(&mut self) {
        self.last_step = None;
    }

    /// Waits until the delay has passed since the previous paced step.
    pub fn pace(&mut self) {
        if let Some(last) = self.last_step {
            std::thread::sleep(self.options.delay.saturating_sub(last.elapsed()));
        }
        self.last_step = Some(Instant::now());
    }

    /// The next screenshot, when asked for: sumo-gui takes it as the next step ends.
    pub fn next_screenshot(&mut self) -> Option<Set> {
        let dir = self.options.screenshots.as_ref()?;
        let file = dir.join(screenshot_name(self.shots));
        self.shots += 1;
        Some(gui::screenshot(DEFAULT_VIEW, &file.to_string_lossy(), -1, -1))
    }

    /// The zoom at which the view's shorter side spans twice `view_m`, from its zoom and
    /// visible boundary now (sumo-gui's zoom is inversely proportional to the span shown);
    /// `None` for a view that shows nothing yet.
    pub fn zoom_to_frame(&self, zoom: f64, boundary: &[(f64, f64)]) -> Option<f64> {
        let [(x0, y0), (x1, y1)] = boundary else { return None };
        let shorter = (x1 - x0).abs().min((y1 - y0).abs());
        (shorter > 0.0 && zoom > 0.0).then(|| zoom * shorter / (2.0 * self.options.view_m))
    }
}
