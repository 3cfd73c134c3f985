//! `scomberd --check` as a process: it must refuse what the start would refuse.

use std::path::PathBuf;
use std::process::Command;

fn configs_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs")
}

/// A copy of the shipped `sim.toml` with `from` replaced by `to`, beside a copy of what it
/// includes; returns the file's path.
fn variant(name: &str, from: &str, to: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("scomberd-check-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    let read = |f: &str| {
        std::fs::read_to_string(configs_dir().join(f)).unwrap_or_else(|e| panic!("{f}: {e}"))
    };
    let text = read("sim.toml");
    assert!(text.contains(from), "sim.toml lacks {from:?}");
    std::fs::write(dir.join("ngc.toml"), read("ngc.toml")).unwrap_or_else(|e| panic!("{e}"));
    let path = dir.join("sim.toml");
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap_or_else(|e| panic!("{e}"));
    path
}

fn check(path: &PathBuf) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_scomberd"))
        .arg("--config")
        .arg(path)
        .arg("--check")
        .output()
        .unwrap_or_else(|e| panic!("cannot run scomberd: {e}"));
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn check_refuses_a_baud_rate_that_cannot_carry_the_default_rates() {
    let ok = variant("115200", "baud = 115200", "baud = 115200");
    let (passed, err) = check(&ok);
    assert!(passed, "{err}");
    let slow = variant("9600", "baud = 115200", "baud = 9600");
    let (passed, err) = check(&slow);
    assert!(!passed, "9600 baud at 100 Hz accepted");
    assert!(err.contains("baud = 9600"), "{err}");
    assert!(err.contains("use 38400 or more"), "{err}");
    for p in [ok, slow] {
        if let Some(dir) = p.parent() {
            let _ = std::fs::remove_dir_all(dir);
        }
    }
}

#[test]
fn check_says_what_the_control_thread_would_be_granted() {
    // sim.toml with onboard.toml's real-time requests (no pinning: CI may have one CPU).
    let rt = variant("rt", "fifo_priority = 0", "fifo_priority = 40\ncpu = 0");
    let out = Command::new(env!("CARGO_BIN_EXE_scomberd"))
        .arg("--config")
        .arg(&rt)
        .arg("--check")
        .output()
        .unwrap_or_else(|e| panic!("cannot run scomberd: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("scomberd: real-time: "))
        .unwrap_or_else(|| panic!("no real-time line: {stdout}"));
    assert!(line.contains("timer slack 1 ns"), "{line}");
    // Granted as root (CI, this machine), refused with its reason otherwise: either is said.
    assert!(
        line.contains("SCHED_FIFO priority 40 granted")
            || line.contains("SCHED_FIFO priority 40 REFUSED ("),
        "{line}"
    );
    assert!(line.contains("pinning CPU 0"), "{line}");
    if let Some(dir) = rt.parent() {
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[test]
fn check_says_what_starts_the_control_tick() {
    for (name, to, want) in [
        (
            "wake-event",
            "wake = \"imu_event\"",
            "loop.wake = imu_event; loop lateness measured against the IMU sample's publication",
        ),
        (
            "wake-grid",
            "wake = \"grid\"",
            "loop.wake = grid; loop lateness measured against the fixed grid's absolute deadlines",
        ),
    ] {
        let path = variant(name, "wake = \"imu_event\"", to);
        let out = Command::new(env!("CARGO_BIN_EXE_scomberd"))
            .arg("--config")
            .arg(&path)
            .arg("--check")
            .output()
            .unwrap_or_else(|e| panic!("cannot run scomberd: {e}"));
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{stdout}");
        assert!(
            stdout
                .lines()
                .any(|l| l.starts_with("scomberd: control tick: ") && l.contains(want)),
            "{name}: {stdout}"
        );
        if let Some(dir) = path.parent() {
            let _ = std::fs::remove_dir_all(dir);
        }
    }
    let bad = variant("wake-bad", "wake = \"imu_event\"", "wake = \"timer\"");
    let (ok, err) = check(&bad);
    assert!(!ok && err.contains("wake"), "{err}");
    if let Some(dir) = bad.parent() {
        let _ = std::fs::remove_dir_all(dir);
    }
}
