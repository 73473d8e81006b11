//! The progress of long work (training, evaluation, sweeps). On a terminal it is an indicatif
//! bar. Elsewhere (a Slurm or Kubernetes log, `make run > log 2>&1`), where a bar draws
//! nothing, it is a plain log line at a steady interval, every [`EVERY_VAR`] seconds (30 by
//! default; 0: after every update): the label, done/total, the rate, the time elapsed and left,
//! the current message; and a last line when the work finishes. The lines are `info` logs, so
//! `-q` silences them like any other.

use std::io::IsTerminal;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

/// The environment variable that sets the interval of the plain lines, seconds.
pub const EVERY_VAR: &str = "COSIM_PROGRESS_EVERY_S";

/// The interval of the plain lines when [`EVERY_VAR`] is not set.
pub const DEFAULT_EVERY: Duration = Duration::from_secs(30);

pub struct Progress(Kind);

enum Kind {
    Bar(ProgressBar),
    Lines { state: Arc<Mutex<State>>, every: Duration, ticker: Mutex<Option<Ticker>> },
}

/// The thread that writes a line every interval; it stops when its sender is dropped.
struct Ticker {
    stop: mpsc::Sender<()>,
    thread: JoinHandle<()>,
}

struct State {
    label: String,
    unit: String,
    position: u64,
    length: u64,
    message: String,
    started: Instant,
    /// Where the work started (a resumed run starts part-way): the rate counts from there.
    /// Set by the first `set_position` or `inc`.
    first: Option<u64>,
}

impl Progress {
    /// Progress towards `total` `unit`s (e.g. "episodes"). On a terminal: a bar drawn with the
    /// indicatif `template`; elsewhere: plain lines that start with `label`.
    pub fn new(total: u64, label: &str, unit: &str, template: &str) -> Progress {
        if std::io::stderr().is_terminal() {
            let style = ProgressStyle::with_template(template)
                .expect("a valid template")
                .progress_chars("=> ");
            return Progress(Kind::Bar(ProgressBar::new(total).with_style(style)));
        }
        let state = Arc::new(Mutex::new(State {
            label: label.to_owned(),
            unit: unit.to_owned(),
            position: 0,
            length: total,
            message: String::new(),
            started: Instant::now(),
            first: None,
        }));
        let every = every();
        let ticker = (!every.is_zero()).then(|| ticker(&state, every)).flatten();
        Progress(Kind::Lines { state, every, ticker: Mutex::new(ticker) })
    }

    pub fn set_message(&self, message: impl Into<String>) {
        match &self.0 {
            Kind::Bar(bar) => bar.set_message(message.into()),
            Kind::Lines { state, .. } => lock(state).message = message.into(),
        }
    }

    pub fn inc(&self, delta: u64) {
        match &self.0 {
            Kind::Bar(bar) => bar.inc(delta),
            Kind::Lines { state, .. } => {
                let mut state = lock(state);
                let position = state.position;
                state.first.get_or_insert(position);
                state.position += delta;
                self.updated(&state);
            }
        }
    }

    pub fn set_position(&self, position: u64) {
        match &self.0 {
            Kind::Bar(bar) => bar.set_position(position),
            Kind::Lines { state, .. } => {
                let mut state = lock(state);
                state.first.get_or_insert(position);
                state.position = position;
                self.updated(&state);
            }
        }
    }

    pub fn set_length(&self, length: u64) {
        match &self.0 {
            Kind::Bar(bar) => bar.set_length(length),
            Kind::Lines { state, .. } => lock(state).length = length,
        }
    }

    /// Ends the display: the bar disappears; the plain lines end with a last one.
    pub fn finish_and_clear(&self) {
        match &self.0 {
            Kind::Bar(bar) => bar.finish_and_clear(),
            Kind::Lines { state, ticker, .. } => {
                stop(ticker);
                tracing::info!("{}", lock(state).last_line());
            }
        }
    }

    /// With an interval of 0, every update writes a line.
    fn updated(&self, state: &State) {
        if let Kind::Lines { every, .. } = &self.0
            && every.is_zero()
        {
            tracing::info!("{}", state.line());
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Kind::Lines { ticker, .. } = &self.0 {
            stop(ticker);
        }
    }
}

fn lock(state: &Mutex<State>) -> MutexGuard<'_, State> {
    state.lock().unwrap_or_else(PoisonError::into_inner)
}

fn ticker(state: &Arc<Mutex<State>>, every: Duration) -> Option<Ticker> {
    let (stop, stopped) = mpsc::channel::<()>();
    let state = Arc::clone(state);
    let thread = std::thread::Builder::new()
        .name("progress".into())
        .spawn(move || {
            while let Err(RecvTimeoutError::Timeout) = stopped.recv_timeout(every) {
                tracing::info!("{}", lock(&state).line());
            }
        })
        .ok()?;
    Some(Ticker { stop, thread })
}

fn stop(ticker: &Mutex<Option<Ticker>>) {
    let taken = ticker.lock().unwrap_or_else(PoisonError::into_inner).take();
    if let Some(Ticker { stop, thread }) = taken {
        drop(stop);
        let _ = thread.join();
    }
}

/// The interval from [`EVERY_VAR`], else [`DEFAULT_EVERY`].
fn every() -> Duration {
    let Ok(text) = std::env::var(EVERY_VAR) else { return DEFAULT_EVERY };
    match text.trim().parse::<f64>() {
        Ok(s) if s.is_finite() && s >= 0.0 => Duration::from_secs_f64(s),
        _ => {
            tracing::warn!(
                "{EVERY_VAR}={text:?} is not a number of seconds: progress every {}",
                hms(DEFAULT_EVERY)
            );
            DEFAULT_EVERY
        }
    }
}

impl State {
    /// Units per second since the work started, if any were done.
    fn rate(&self) -> Option<f64> {
        let done = self.position.saturating_sub(self.first.unwrap_or(self.position));
        let elapsed = self.started.elapsed().as_secs_f64();
        (done > 0 && elapsed > 0.0).then(|| done as f64 / elapsed)
    }

    fn rate_text(&self) -> String {
        match self.rate() {
            None => format!("no {} yet", self.unit),
            Some(r) if r >= 1.0 => format!("{r:.1} {}/s", self.unit),
            Some(r) if r * 60.0 >= 1.0 => format!("{:.1} {}/min", r * 60.0, self.unit),
            Some(r) => format!("{:.1} {}/h", r * 3600.0, self.unit),
        }
    }

    fn message_text(&self) -> String {
        if self.message.is_empty() { String::new() } else { format!(" | {}", self.message) }
    }

    fn line(&self) -> String {
        let left = match self.rate() {
            Some(r) => {
                hms(Duration::from_secs_f64(self.length.saturating_sub(self.position) as f64 / r))
            }
            None => "?".into(),
        };
        format!(
            "{}: {}/{} {}, {}, elapsed {}, left {left}{}",
            self.label,
            self.position,
            self.length,
            self.unit,
            self.rate_text(),
            hms(self.started.elapsed()),
            self.message_text()
        )
    }

    fn last_line(&self) -> String {
        let what = if self.position >= self.length { "finished" } else { "stopped at" };
        format!(
            "{}: {what} {}/{} {} in {} ({}){}",
            self.label,
            self.position,
            self.length,
            self.unit,
            hms(self.started.elapsed()),
            self.rate_text(),
            self.message_text()
        )
    }
}

/// "42s", "12m05s", "3h04m".
fn hms(d: Duration) -> String {
    let s = d.as_secs();
    match s {
        0..60 => format!("{s}s"),
        60..3600 => format!("{}m{:02}s", s / 60, s % 60),
        _ => format!("{}h{:02}m", s / 3600, s % 3600 / 60),
    }
}
