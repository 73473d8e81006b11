//! `cosim view` on a virtual display (Xvfb, which this test needs: Debian's package xvfb, which
//! CI installs): sumo-gui's own screenshots show the ego zoomed in at the centre of the view
//! from the episode's start on, and the steps go at the pace asked once the ego drives.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::support::{children_of_named, scenario_path};

/// An X server of this test's own on a display Xvfb picks free; killed on drop.
struct VirtualDisplay {
    xvfb: Child,
    display: String,
}

impl VirtualDisplay {
    fn start() -> VirtualDisplay {
        let mut xvfb = Command::new("Xvfb")
            .args(["-displayfd", "1", "-screen", "0", "1280x1024x24", "-nolisten", "tcp"])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| {
                panic!("this test needs Xvfb (Debian's package xvfb; CI installs it): {e}")
            });
        let mut line = String::new();
        BufReader::new(xvfb.stdout.take().unwrap()).read_line(&mut line).unwrap();
        let number: u32 =
            line.trim().parse().unwrap_or_else(|_| panic!("Xvfb named no display: {line:?}"));
        VirtualDisplay { xvfb, display: format!(":{number}") }
    }
}

impl Drop for VirtualDisplay {
    fn drop(&mut self) {
        let _ = self.xvfb.kill();
        let _ = self.xvfb.wait();
    }
}

/// The ego's colour (sumo_nets/ego.add.xml), as sumo-gui draws it.
const EGO_RGB: [i32; 3] = [220, 30, 30];

/// How many pixels of a PNG have the ego's colour, and their centroid as a fraction of the
/// image's width and height from its centre.
fn ego_pixels(path: &Path) -> (usize, f64, f64) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.bit_depth, png::BitDepth::Eight, "{}", path.display());
    let channels = info.color_type.samples();
    let (width, height) = (info.width as usize, info.height as usize);
    let (mut n, mut sx, mut sy) = (0, 0.0, 0.0);
    for (i, px) in buf[..info.buffer_size()].chunks(channels).enumerate() {
        let off: i32 = px.iter().zip(EGO_RGB).map(|(&c, e)| (i32::from(c) - e).abs()).sum();
        if channels >= 3 && off <= 24 {
            n += 1;
            sx += (i % width) as f64;
            sy += (i / width) as f64;
        }
    }
    let centre =
        |s: f64, side: usize| if n == 0 { f64::NAN } else { s / n as f64 / side as f64 - 0.5 };
    (n, centre(sx, width), centre(sy, height))
}

/// `cosim view` of the roundabout's episode of seed 1 (which the idle policy drives to its time
/// limit) under `policy`, on `display`.
fn view_on(display: &VirtualDisplay, policy: &str) -> Command {
    let mut command = Command::new(assert_cmd::cargo::cargo_bin("cosim"));
    command
        .args(["view", "--seed", "1", "--policy", policy])
        .arg("--scenario")
        .arg(scenario_path("roundabout"))
        .env("DISPLAY", &display.display);
    command
}

#[test]
fn cosim_view_follows_the_ego_zoomed_in_at_the_pace_asked_and_screenshots_each_decision() {
    let display = VirtualDisplay::start();
    let dir = tempfile::tempdir().unwrap();
    let shots = dir.path().join("shots");
    let delay = Duration::from_millis(100);
    let started = Instant::now();
    let out = view_on(&display, "idle")
        .args(["--exit", "--window-size", "1000,800"])
        .arg("--delay-ms")
        .arg(delay.as_millis().to_string())
        .arg("--screenshots")
        .arg(&shots)
        .output()
        .unwrap();
    let elapsed = started.elapsed();
    let (stdout, stderr) =
        (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "cosim view failed:\n{stdout}\n{stderr}");
    let decisions: u32 = stdout
        .split_once(" decisions")
        .and_then(|(n, _)| n.trim().parse().ok())
        .unwrap_or_else(|| panic!("no decision count in {stdout:?}"));
    assert_eq!(decisions, 13, "the roundabout's 13 s at a decision a second");

    // Paced once the ego drives: 10 steps a decision, each 100 ms after the one before; the
    // start at full speed (building the pool's state where it is new is a 30 s warm-up, 300
    // steps, which paced would have taken 30 s longer).
    let paced = delay * 10 * decisions;
    assert!(elapsed >= paced, "{elapsed:?}: the steps did not wait {delay:?} each");
    assert!(elapsed < paced + delay * 300, "{elapsed:?}: the warm-up was paced too");

    // A screenshot at the start and after each decision, each with the ego zoomed in (a few
    // hundred pixels: a 5 m car in a view 60 m high) at the centre.
    let mut names: Vec<_> = std::fs::read_dir(&shots)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    let expected: Vec<_> = (0..=decisions).map(|n| format!("{n:04}.png")).collect();
    assert_eq!(names, expected);
    for n in [0, decisions / 2, decisions] {
        let path = shots.join(&expected[n as usize]);
        let (pixels, dx, dy) = ego_pixels(&path);
        assert!(pixels >= 150, "{}: {pixels} pixels of the ego's colour", path.display());
        assert!(
            dx.abs() < 0.1 && dy.abs() < 0.1,
            "{}: the ego at ({dx:.3}, {dy:.3}) from the centre",
            path.display()
        );
    }
}

#[test]
fn cosim_view_keeps_the_final_state_on_screen_until_the_window_is_closed() {
    let display = VirtualDisplay::start();
    let mut view = view_on(&display, "faster")
        .args(["--delay-ms", "0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = BufReader::new(view.stdout.take().unwrap());
    let mut said = String::new();
    while !said.contains("close its window to finish") {
        let read = stdout.read_line(&mut said).unwrap();
        assert!(read > 0, "cosim view ended without holding the final state: {said:?}");
    }
    // Still open a second later: the episode is over, sumo-gui holds its final state.
    std::thread::sleep(Duration::from_secs(1));
    assert!(view.try_wait().unwrap().is_none(), "cosim view exited while the window was open");
    let guis = children_of_named(view.id(), "sumo-gui");
    assert_eq!(guis.len(), 1, "cosim view's sumo-gui processes: {guis:?}");
    // The person closes the window (sumo-gui exits): cosim view finishes, successfully.
    unsafe { libc::kill(guis[0] as i32, libc::SIGKILL) };
    let deadline = Instant::now() + Duration::from_secs(20);
    let status = loop {
        if let Some(status) = view.try_wait().unwrap() {
            break status;
        }
        assert!(Instant::now() < deadline, "cosim view outlived its closed window");
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success(), "cosim view failed after the window closed: {status}");
}
