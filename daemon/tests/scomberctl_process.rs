//! scomberctl run as a process against a fake daemon in this test process (shared memory,
//! a unique bus prefix per test).

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use std::io::{BufRead, BufReader};
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, mpsc};
use std::thread::JoinHandle;
use std::time::Duration;

use scomber_daemon::bus::{
    Command as BusCommand, CommandReply, DaemonBus, DaemonBusStats, Event, Ipc, VehicleState,
};
use scomber_daemon::vocabulary::{Fault, FaultSet, Mode, RejectReason};

fn unique_prefix(test: &str) -> String {
    static N: AtomicUsize = AtomicUsize::new(0);
    format!(
        "scomberctl-test-{}-{test}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    )
}

fn scomberctl(prefix: &str, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_scomberctl"))
        .arg("--prefix")
        .arg(prefix)
        .args(args)
        .output()
        .expect("scomberctl runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The fake daemon's command policy: headings within ±π accepted, everything structurally
/// valid otherwise accepted, with the decoded command in the message.
fn answer(req: &scomber_daemon::bus::CommandRequest) -> CommandReply {
    match req.decode() {
        Ok(BusCommand::SetHeading { heading_rad }) if heading_rad.abs() > std::f64::consts::PI => {
            CommandReply::rejected(RejectReason::OutOfRange, "heading must be within ±180°")
        }
        Ok(BusCommand::UploadMission { waypoints }) => {
            CommandReply::accepted(&format!("mission of {} waypoints", waypoints.len()))
        }
        Ok(cmd) => CommandReply::accepted(&format!("{cmd:?}")),
        Err(reason) => CommandReply::rejected(reason, "invalid command"),
    }
}

fn fake_state(i: u64) -> VehicleState {
    VehicleState {
        stamp_ns: 1_000_000 * i,
        mode: Mode::HeadingHold as u32,
        heading_rad: 0.5,
        heading_setpoint_rad: 0.6,
        speed_bl_s: 0.4,
        fault_flags: Fault::BatteryLow as u32,
        loop_count: i,
        ..VehicleState::unknown()
    }
}

/// A daemon on its own thread (its ports stay there): publishes a state every 2 ms and
/// serves commands until stopped; returns its counters.
struct FakeDaemon {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<DaemonBusStats>>,
}

impl FakeDaemon {
    fn start(prefix: &str) -> FakeDaemon {
        let stop = Arc::new(AtomicBool::new(false));
        let (ready_tx, ready_rx) = mpsc::channel();
        let prefix = prefix.to_string();
        let thread_stop = stop.clone();
        let thread = std::thread::spawn(move || {
            let mut bus = DaemonBus::<Ipc>::open(&prefix, "fake-scomberd").expect("daemon opens");
            bus.publish_event(&Event::fault(
                1,
                true,
                Fault::BatteryLow,
                FaultSet::EMPTY,
                FaultSet(Fault::BatteryLow as u32),
            ))
            .expect("event");
            let mut i = 0;
            bus.publish_state(&fake_state(i)).expect("state");
            ready_tx.send(()).expect("test waits");
            while !thread_stop.load(Ordering::Relaxed) {
                i += 1;
                bus.publish_state(&fake_state(i)).expect("state");
                bus.serve_commands(answer).expect("serve");
                std::thread::sleep(Duration::from_millis(2));
            }
            bus.stats()
        });
        ready_rx.recv().expect("daemon started");
        FakeDaemon {
            stop,
            thread: Some(thread),
        }
    }

    fn finish(mut self) -> DaemonBusStats {
        self.stop.store(true, Ordering::Relaxed);
        self.thread
            .take()
            .expect("joined once")
            .join()
            .expect("daemon thread")
    }
}

impl Drop for FakeDaemon {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

#[test]
fn without_a_daemon_every_command_says_so_with_exit_code_2() {
    let prefix = unique_prefix("none");
    for args in [
        &["stop"][..],
        &["heading", "90"],
        &["status"],
        &["monitor", "--once", "--json"],
        &["faults"],
    ] {
        let out = scomberctl(&prefix, args);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            text(&out.stderr)
        );
        assert!(
            text(&out.stderr).contains(&format!("no scomberd on bus prefix \"{prefix}\"")),
            "{args:?}: {}",
            text(&out.stderr)
        );
    }
}

#[test]
fn accepted_and_rejected_commands_print_the_reply_and_set_the_exit_code() {
    let prefix = unique_prefix("cmd");
    let daemon = FakeDaemon::start(&prefix);

    let out = scomberctl(&prefix, &["heading", "-90"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(stdout.starts_with("accepted: SetHeading"), "{stdout}");
    // -90° reached the daemon as -π/2 rad.
    assert!(stdout.contains("-1.5707963"), "{stdout}");

    let out = scomberctl(&prefix, &["heading", "270"]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        text(&out.stdout).trim(),
        "rejected (out-of-range): heading must be within ±180°"
    );

    // Non-finite numbers are refused before the bus (usage error, exit 2), with or without `--`.
    for args in [&["speed", "nan"][..], &["heading", "--", "-inf"]] {
        let out = scomberctl(&prefix, args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(
            text(&out.stderr).contains("is not finite"),
            "{args:?}: {}",
            text(&out.stderr)
        );
    }
    let out = scomberctl(&prefix, &["heading", "--", "-45"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));

    for args in [
        &["mode", "heading-hold"][..],
        &["manual", "--fin-hz", "-2.5", "--tail-hz", "1.0"],
        &["stop"],
    ] {
        let out = scomberctl(&prefix, args);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{args:?}: {}",
            text(&out.stdout)
        );
    }
    let out = scomberctl(&prefix, &["manual", "--fin-hz", "-2.5", "--tail-hz", "1.0"]);
    assert!(text(&out.stdout).contains("fin_hz_signed: -2.5"));

    let stats = daemon.finish();
    assert_eq!(stats.commands_served, 7);
    assert_eq!(stats.replies_failed, 0);
}

#[test]
fn mission_files_are_uploaded_or_rejected_before_reaching_the_daemon() {
    let prefix = unique_prefix("mission");
    let daemon = FakeDaemon::start(&prefix);
    let dir = std::env::temp_dir().join(format!("scomberctl-mission-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let good = dir.join("good.toml");
    std::fs::write(
        &good,
        "name = 'good'\nspeed_bl_s = 0.25\ntime_limit_s = 100\n[[waypoint]]\nx_m = 5.0\ny_m = 0.0\n\n[[waypoint]]\nx_m = 5.0\ny_m = 5.0\n\n[[waypoint]]\nx_m = 0.0\ny_m = 5.0\n",
    )
    .expect("write");
    let out = scomberctl(&prefix, &["mission", good.to_str().expect("utf-8 path")]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert_eq!(text(&out.stdout).trim(), "accepted: mission of 3 waypoints");

    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        "name = 'bad'\nspeed_bl_s = 0.25\ntime_limit_s = 100\n[[waypoint]]\nx_m = 5.0\n",
    )
    .expect("write");
    let out = scomberctl(&prefix, &["mission", bad.to_str().expect("utf-8 path")]);
    assert_eq!(out.status.code(), Some(3));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("bad.toml") && stderr.contains("y_m"),
        "{stderr}"
    );

    // The shipped missions: a waypoint mission uploads; a heading-leg script is refused locally.
    let missions = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/missions");
    let square = missions.join("square.toml");
    let out = scomberctl(&prefix, &["mission", square.to_str().expect("utf-8 path")]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert_eq!(text(&out.stdout).trim(), "accepted: mission of 4 waypoints");
    let zigzag = missions.join("zigzag.toml");
    let out = scomberctl(&prefix, &["mission", zigzag.to_str().expect("utf-8 path")]);
    assert_eq!(out.status.code(), Some(3));
    assert!(
        text(&out.stderr).contains("heading-leg"),
        "{}",
        text(&out.stderr)
    );

    let stats = daemon.finish();
    assert_eq!(
        stats.commands_served, 2,
        "the bad file and the heading-leg script never reached the daemon"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn monitor_once_json_status_and_faults_show_the_published_state() {
    let prefix = unique_prefix("monitor");
    let daemon = FakeDaemon::start(&prefix);

    let out = scomberctl(&prefix, &["monitor", "--once", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 1, "{stdout}");
    let state: serde_json::Value = serde_json::from_str(lines[0]).expect("one JSON object");
    assert_eq!(state["type"], "state");
    assert_eq!(state["mode"], "heading-hold");
    assert_eq!(state["speed_bl_s"], 0.4);
    assert_eq!(state["faults"], serde_json::json!(["battery-low"]));
    assert!(state["battery_v"].is_null());
    assert!(state["sequence"].as_u64().expect("sequence") >= 1);

    let out = scomberctl(&prefix, &["status"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(
        text(&out.stdout).contains("mode heading-hold"),
        "{}",
        text(&out.stdout)
    );

    let out = scomberctl(&prefix, &["faults"]);
    assert_eq!(out.status.code(), Some(0));
    let stdout = text(&out.stdout);
    assert!(stdout.contains("active faults: battery-low"), "{stdout}");
    assert!(stdout.contains("fault-raised battery-low"), "{stdout}");
    let stats = daemon.finish();
    assert!(stats.states_published > 1);
    assert_eq!(stats.commands_served, 0);
}

#[test]
fn a_monitor_killed_mid_read_leaves_nothing_stale_after_cleanup() {
    let prefix = unique_prefix("kill");
    // The daemon lives on this thread so the test can count its peers between publishes.
    let mut daemon = DaemonBus::<Ipc>::open(&prefix, "fake-scomberd").expect("daemon opens");
    let baseline = (
        daemon.state_subscribers(),
        daemon.event_subscribers(),
        daemon.command_clients(),
    );
    assert_eq!(baseline, (0, 0, 0));
    daemon.publish_state(&fake_state(0)).expect("state");

    let mut child = Command::new(env!("CARGO_BIN_EXE_scomberctl"))
        .args(["--prefix", &prefix, "monitor", "--json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("monitor starts");
    let stdout = child.stdout.take().expect("piped stdout");
    let (line_tx, line_rx) = mpsc::channel::<String>();
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { break };
            if line_tx.send(line).is_err() {
                break;
            }
        }
    });

    // Publish until the monitor has shown five states: it is attached and reading.
    let mut seen = Vec::new();
    let mut published = 1u64;
    for _ in 0..20_000 {
        let p = daemon.publish_state(&fake_state(published)).expect("state");
        published += 1;
        assert_eq!(p.sequence, published);
        while let Ok(line) = line_rx.try_recv() {
            let v: serde_json::Value = serde_json::from_str(&line).expect("json line");
            if v["type"] == "state" {
                seen.push(v["sequence"].as_u64().expect("sequence"));
            }
        }
        if seen.len() >= 5 {
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    assert!(seen.len() >= 5, "monitor showed {seen:?}");
    assert!(seen.windows(2).all(|w| w[0] < w[1]), "{seen:?}");
    assert_eq!(daemon.state_subscribers(), 1);
    assert_eq!(daemon.event_subscribers(), 1);
    assert_eq!(
        daemon.command_clients(),
        0,
        "a pure monitor opens no command client"
    );

    child.kill().expect("SIGKILL");
    child.wait().expect("reaped");
    reader.join().expect("reader ends at EOF");

    // Dead but not yet cleaned: its queue still takes samples; the publisher is unaffected.
    let p = daemon.publish_state(&fake_state(published)).expect("state");
    published += 1;
    assert_eq!((p.sequence, p.receivers), (published, 1));

    let cleanup = daemon.cleanup_dead_nodes();
    eprintln!(
        "cleanup after SIGKILL: {cleanup:?}, counts {:?}",
        (
            daemon.state_subscribers(),
            daemon.event_subscribers(),
            daemon.command_clients()
        )
    );
    // (Other scomberctl processes of this suite clean up at their start too, so a parallel
    // cleaner may have done it: the claim is the counts below, not who cleaned.)
    assert_eq!(
        (
            daemon.state_subscribers(),
            daemon.event_subscribers(),
            daemon.command_clients()
        ),
        baseline,
        "the killed monitor's ports are gone"
    );
    let p = daemon.publish_state(&fake_state(published)).expect("state");
    published += 1;
    assert_eq!((p.sequence, p.receivers), (published, 0));
    assert_eq!(daemon.stats().states_published, published);

    // And a new monitor attaches normally into the freed slot (the daemon keeps publishing
    // meanwhile, as the real one does at 50 Hz).
    let child = Command::new(env!("CARGO_BIN_EXE_scomberctl"))
        .args(["--prefix", &prefix, "monitor", "--once", "--json"])
        .stdout(Stdio::piped())
        .spawn()
        .expect("monitor starts");
    let out = publish_until_exit(&mut daemon, child, &mut published);
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_str(text(&out.stdout).trim()).expect("json");
    let shown = v["sequence"].as_u64().expect("sequence");
    assert!(
        shown > seen[seen.len() - 1] && shown <= published,
        "{shown}"
    );
}

/// Publishes states until `child` exits; returns its output.
fn publish_until_exit(
    daemon: &mut DaemonBus<Ipc>,
    mut child: std::process::Child,
    published: &mut u64,
) -> Output {
    loop {
        if child.try_wait().expect("child status").is_some() {
            return child.wait_with_output().expect("output");
        }
        daemon
            .publish_state(&fake_state(*published))
            .expect("state");
        *published += 1;
        std::thread::sleep(Duration::from_millis(1));
    }
}

fn temp_path(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("scomberctl-{}-{name}", std::process::id()))
}

fn sequences_from_csv(csv: &str) -> Vec<u64> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "sequence")
        .expect("sequence column");
    lines
        .map(|l| {
            l.split(',')
                .nth(col)
                .expect("field")
                .parse()
                .expect("number")
        })
        .collect()
}

#[test]
fn record_writes_a_valid_mcap_that_exports_to_csv() {
    let prefix = unique_prefix("record");
    let daemon = FakeDaemon::start(&prefix);
    let file = temp_path("rec.mcap");
    let out = scomberctl(
        &prefix,
        &[
            "record",
            file.to_str().expect("utf-8"),
            "--max-states",
            "20",
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).contains("recorded 20 states and 1 events"),
        "{}",
        text(&out.stdout)
    );
    let bytes = std::fs::read(&file).expect("recording");
    let summary = mcap::Summary::read(&bytes)
        .expect("readable")
        .expect("finished file has a summary");
    assert_eq!(summary.channels.len(), 2);

    let out = scomberctl(&prefix, &["export", file.to_str().expect("utf-8"), "--csv"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let seqs = sequences_from_csv(&text(&out.stdout));
    assert_eq!(seqs.len(), 20);
    assert!(seqs.windows(2).all(|w| w[0] < w[1]), "{seqs:?}");

    let out = scomberctl(
        &prefix,
        &["export", file.to_str().expect("utf-8"), "--csv", "--events"],
    );
    let csv = text(&out.stdout);
    assert!(csv.lines().next().expect("header").contains("kind"));
    assert!(csv.contains("fault-raised"), "{csv}");

    let png = temp_path("rec.png");
    let out = scomberctl(
        &prefix,
        &[
            "plot",
            file.to_str().expect("utf-8"),
            "--out",
            png.to_str().expect("utf-8"),
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let image = std::fs::read(&png).expect("png written");
    assert_eq!(&image[..8], b"\x89PNG\r\n\x1a\n");
    let _ = std::fs::remove_file(&png);

    let out = scomberctl(&prefix, &["export", "/nonexistent.mcap", "--csv"]);
    assert_eq!(out.status.code(), Some(3));
    assert_eq!(daemon.finish().commands_served, 0);
    let _ = std::fs::remove_file(&file);
}

#[test]
fn record_stops_cleanly_on_sigint_with_a_valid_file() {
    let prefix = unique_prefix("sigint");
    let daemon = FakeDaemon::start(&prefix);
    let file = temp_path("sigint.mcap");
    let _ = std::fs::remove_file(&file);
    let child = Command::new(env!("CARGO_BIN_EXE_scomberctl"))
        .args(["--prefix", &prefix, "record", file.to_str().expect("utf-8")])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("recorder starts");
    // The file appears once the recorder got its first state (its signal handler is
    // installed before it opens the bus).
    for _ in 0..10_000 {
        if file.exists() {
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    assert!(file.exists(), "recorder never started writing");
    // SAFETY: plain kill(2) on our own child.
    assert_eq!(
        unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) },
        0
    );
    let out = child.wait_with_output().expect("recorder exits");
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let bytes = std::fs::read(&file).expect("recording");
    assert!(mcap::Summary::read(&bytes).expect("readable").is_some());
    let states = scomber_daemon::ctl::record::read_topic(&file, "/scomber/state").expect("states");
    assert!(!states.is_empty());
    let stats = daemon.finish();
    assert!(stats.states_published >= states.len() as u64);
    let _ = std::fs::remove_file(&file);
}

#[test]
fn stop_gets_through_thirty_monitors_and_the_twenty_fifth_is_told_why_not() {
    use scomber_daemon::bus::services::MAX_MONITORS;
    use scomber_daemon::bus::{BusError, MonitorBus};
    let prefix = unique_prefix("many-monitors");
    let daemon = FakeDaemon::start(&prefix);
    let mut monitors = Vec::new();
    let mut refused = Vec::new();
    for i in 0..30 {
        match MonitorBus::<Ipc>::open(&prefix, &format!("monitor-{i}")) {
            Ok(m) => monitors.push(m),
            Err(e) => refused.push(e),
        }
    }
    assert_eq!(monitors.len(), MAX_MONITORS);
    assert_eq!(refused.len(), 30 - MAX_MONITORS);
    match &refused[0] {
        e @ BusError::Full { max, .. } => {
            assert_eq!(*max, MAX_MONITORS);
            assert!(e.to_string().contains("admits at most 24"), "{e}");
        }
        other => panic!("unclear refusal: {other:?}"),
    }
    // Every slot taken: an operator command still gets through.
    let out = scomberctl(&prefix, &["stop"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).contains("accepted"),
        "{}",
        text(&out.stdout)
    );
    // Another monitor is refused with the reason, not a raw iceoryx2 error.
    let out = scomberctl(&prefix, &["status"]);
    assert_eq!(out.status.code(), Some(4));
    assert!(
        text(&out.stderr).contains("admits at most 24"),
        "{}",
        text(&out.stderr)
    );
    drop(monitors);
    daemon.finish();
}

#[test]
fn a_sigkilled_recorder_leaves_a_file_that_exports_all_but_its_last_chunk() {
    use scomber_daemon::ctl::record::{CHUNK_MAX_MESSAGES, read_topic_recovering};
    let prefix = unique_prefix("sigkill");
    let daemon = FakeDaemon::start(&prefix);
    let file = temp_path("sigkill.mcap");
    let _ = std::fs::remove_file(&file);
    let mut child = Command::new(env!("CARGO_BIN_EXE_scomberctl"))
        .args(["--prefix", &prefix, "record", file.to_str().expect("utf-8")])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("recorder starts");
    // Wait (bounded) until two chunks of states are on the disk, as a reader sees them.
    let want = 2 * CHUNK_MAX_MESSAGES as usize;
    let mut on_disk = 0;
    for _ in 0..2_000 {
        if let Ok((states, _)) = read_topic_recovering(&file, "/scomber/state") {
            on_disk = states.len();
            if on_disk >= want {
                break;
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(on_disk >= want, "only {on_disk} states reached the file");
    // SAFETY: plain kill(2) on our own child.
    assert_eq!(
        unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGKILL) },
        0
    );
    let _ = child.wait();
    let out = scomberctl(&prefix, &["export", file.to_str().expect("utf-8"), "--csv"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let seqs = sequences_from_csv(&text(&out.stdout));
    // Everything that was on the disk before the kill is exported, in order.
    assert!(seqs.len() >= on_disk, "{} < {on_disk}", seqs.len());
    assert!(seqs.windows(2).all(|w| w[0] < w[1]));
    assert!(
        text(&out.stderr).contains("last complete chunk"),
        "{}",
        text(&out.stderr)
    );
    daemon.finish();
    let _ = std::fs::remove_file(&file);
}
