//! The one rule for output files (`atomic_file`): through a FIFO or a device, through a link
//! to its target, and over a regular file only by an atomic rename.

use std::fs;
use std::io::Read;
use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::Command;

use cosim::atomic_file::write_atomically;

use crate::support::{assert_mentions, root};

fn mkfifo(path: &Path) {
    let c = std::ffi::CString::new(path.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0, "mkfifo {}", path.display());
}

/// Reads `fifo` to its end on another thread (opening it blocks until a writer opens it).
fn drain(fifo: PathBuf) -> std::thread::JoinHandle<Vec<u8>> {
    std::thread::spawn(move || {
        let mut bytes = Vec::new();
        fs::File::open(&fifo).unwrap().read_to_end(&mut bytes).unwrap();
        bytes
    })
}

fn is_fifo(path: &Path) -> bool {
    fs::symlink_metadata(path).unwrap().file_type().is_fifo()
}

/// The names in `dir`, sorted: no temporary file may be left behind.
fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<_> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn a_fifo_target_stays_a_fifo_and_its_reader_receives_the_whole_output() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("out");
    mkfifo(&fifo);
    let reader = drain(fifo.clone());
    // Far more than a pipe's buffer, so the writer must wait for the reader.
    let content: Vec<u8> = (0..3_000_000u32).map(|i| (i % 251) as u8).collect();
    write_atomically(&fifo, |w| w.write_all(&content)).unwrap();
    assert!(reader.join().unwrap() == content, "the reader got other bytes than were written");
    assert!(is_fifo(&fifo), "the FIFO was replaced");
    assert_eq!(names(dir.path()), ["out"]);
}

/// `cosim trace` of 30 steps into `out`.
fn trace_into(out: &Path) -> std::process::Output {
    Command::new(assert_cmd::cargo::cargo_bin("cosim"))
        .args(["-q", "trace", "--seed", "3", "--steps", "30", "--out"])
        .arg(out)
        .arg("--sumocfg")
        .arg(root().join("sumo_nets/intersection.sumocfg"))
        .output()
        .unwrap()
}

#[test]
fn cosim_trace_into_a_fifo_streams_through_it() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("trace.csv");
    mkfifo(&fifo);
    let reader = drain(fifo.clone());
    let out = trace_into(&fifo);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let streamed = reader.join().unwrap();
    assert!(is_fifo(&fifo), "cosim trace replaced its FIFO with a file");
    // The same trace as into a regular file, whole.
    let file = dir.path().join("file.csv");
    assert!(trace_into(&file).status.success());
    assert_eq!(String::from_utf8(streamed).unwrap(), fs::read_to_string(&file).unwrap());
}

#[test]
fn a_symlink_stays_a_link_and_its_target_gets_the_content() {
    let dir = tempfile::tempdir().unwrap();
    let real = dir.path().join("real.txt");
    fs::write(&real, "old").unwrap();
    // A chain: absolute link → relative link → file.
    let near = dir.path().join("near.txt");
    std::os::unix::fs::symlink("real.txt", &near).unwrap();
    let far = dir.path().join("far.txt");
    std::os::unix::fs::symlink(&near, &far).unwrap();
    write_atomically(&far, |w| w.write_all(b"new")).unwrap();
    assert_eq!(fs::read_to_string(&real).unwrap(), "new");
    for link in [&near, &far] {
        assert!(
            fs::symlink_metadata(link).unwrap().file_type().is_symlink(),
            "{} is no longer a link",
            link.display()
        );
    }
    // A dangling link: its target is made, in its own folder.
    let dangling = dir.path().join("dangling.txt");
    std::os::unix::fs::symlink("sub/made.txt", &dangling).unwrap();
    write_atomically(&dangling, |w| w.write_all(b"made")).unwrap();
    assert_eq!(fs::read_to_string(dir.path().join("sub/made.txt")).unwrap(), "made");
    assert!(fs::symlink_metadata(&dangling).unwrap().file_type().is_symlink());
    assert_eq!(names(dir.path()), ["dangling.txt", "far.txt", "near.txt", "real.txt", "sub"]);
}

#[test]
fn a_regular_file_is_replaced_whole_and_keeps_its_permissions() {
    const SIZE: usize = 4 << 20;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("table.bin");
    fs::write(&path, vec![b'a'; SIZE]).unwrap();
    fs::set_permissions(&path, fs::Permissions::from_mode(0o640)).unwrap();
    let done = std::sync::atomic::AtomicBool::new(false);
    std::thread::scope(|s| {
        let reader = s.spawn(|| {
            let mut reads = 0;
            while !done.load(std::sync::atomic::Ordering::Relaxed) {
                let bytes = fs::read(&path).unwrap();
                assert_eq!(bytes.len(), SIZE, "a reader saw a file of another length");
                assert!(bytes.iter().all(|&b| b == bytes[0]), "a reader saw two versions mixed");
                reads += 1;
            }
            reads
        });
        for version in b'b'..=b'k' {
            write_atomically(&path, |w| {
                // In pieces, so that a writer in place would be seen half-done.
                for _ in 0..64 {
                    w.write_all(&vec![version; SIZE / 64])?;
                }
                Ok(())
            })
            .unwrap();
        }
        done.store(true, std::sync::atomic::Ordering::Relaxed);
        assert!(reader.join().unwrap() > 0);
    });
    assert_eq!(fs::read(&path).unwrap(), vec![b'k'; SIZE]);
    assert_eq!(fs::metadata(&path).unwrap().permissions().mode() & 0o777, 0o640);
    assert_eq!(names(dir.path()), ["table.bin"]);
}

#[test]
fn a_folder_that_cannot_be_written_to_is_named_in_the_error() {
    let dir = tempfile::tempdir().unwrap();
    let locked = dir.path().join("locked");
    fs::create_dir(&locked).unwrap();
    fs::set_permissions(&locked, fs::Permissions::from_mode(0o555)).unwrap();
    let out = locked.join("trace.csv");
    // Root writes anywhere: run cosim without the capabilities that let it (CAP_DAC_OVERRIDE).
    let mut cmd = if unsafe { libc::geteuid() } == 0 {
        let mut c = Command::new("setpriv");
        c.args(["--inh-caps=-all", "--bounding-set=-all"])
            .arg(assert_cmd::cargo::cargo_bin("cosim"));
        c
    } else {
        Command::new(assert_cmd::cargo::cargo_bin("cosim"))
    };
    let out_put = cmd
        .args(["-q", "trace", "--steps", "5", "--out"])
        .arg(&out)
        .arg("--sumocfg")
        .arg(root().join("sumo_nets/intersection.sumocfg"))
        .output()
        .expect("setpriv (util-linux) runs cosim without root's capabilities");
    let stderr = String::from_utf8_lossy(&out_put.stderr);
    assert!(!out_put.status.success(), "writing into a read-only folder succeeded: {stderr}");
    assert_mentions(
        &stderr,
        &[
            "cannot write",
            "cannot create a temporary file in its folder",
            &locked.display().to_string(),
            "Permission denied",
        ],
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(names(&locked).is_empty());
}

#[test]
fn a_folder_as_target_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let err = write_atomically(dir.path(), |w| w.write_all(b"x")).unwrap_err().to_string();
    assert_mentions(&err, &[&dir.path().display().to_string(), "is a folder"]);
}

#[test]
fn the_usual_commands_leave_dev_null_a_character_device() {
    let dir = tempfile::tempdir().unwrap();
    let cosim = |args: &[&str]| {
        let out = Command::new(assert_cmd::cargo::cargo_bin("cosim"))
            .args(args)
            .current_dir(root())
            .output()
            .unwrap();
        assert!(out.status.success(), "cosim {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    };
    let path = |name: &str| dir.path().join(name).display().to_string();
    let sumocfg = root().join("sumo_nets/intersection.sumocfg").display().to_string();
    cosim(&["-q", "trace", "--steps", "20", "--sumocfg", &sumocfg, "--out", &path("trace.csv")]);
    cosim(&[
        "-q",
        "eval",
        "--scenario",
        "scenarios/intersection.toml",
        "--policy",
        "idle",
        "--episodes",
        "2",
        "--out",
        &path("eval"),
    ]);
    cosim(&["-q", "report", &path("eval"), "--out", &path("report")]);
    cosim(&["-q", "check", "scenarios/roundabout.toml"]);
    let meta = fs::symlink_metadata("/dev/null").expect("/dev/null exists");
    assert!(
        meta.file_type().is_char_device(),
        "/dev/null is no longer a character device ({:?}): something renamed a file over it; restore it with `rm /dev/null && mknod -m 666 /dev/null c 1 3`",
        meta.file_type()
    );
}
