//! What operators and third-party tools meet, against a live `scomber-plant hil` + `scomberd`:
//! the Python client (`daemon/python/scomber_bus.py`, official iceoryx2 0.10 bindings) as a
//! third-party tool would use it; every tool's output free of iceoryx2's config-file notice; a
//! `scomberctl record` file whose every message satisfies the JSON Schema it carries.
//!
//! The interpreter is the one `SCOMBER_PYTHON` names (`.ci/run` makes a virtual environment with
//! `iceoryx2==0.10.0` and exports it); unset, the test makes that environment itself in
//! `target/python-venv`. Without the bindings the test FAILS: a skipped client test would let the
//! documented Python path rot unnoticed.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use core::mem::{align_of, offset_of, size_of};
use iceoryx2::prelude::ZeroCopySend;
use serde_json::Value;

use scomber_daemon::bus::{CommandReply, CommandRequest, Event, ImuSample, VehicleState};
use scomber_daemon::time::monotonic_ns;
use scomber_plant::hil::PlantTruth;
use scomber_rig::{Rig, bin_dir};

/// iceoryx2's notice when it looks for a config file and finds none.
const CONFIG_NOTICE: &str = "No config file was loaded";
/// Longest the Python client may take for all its steps (interpreter start included).
const CLIENT_TIMEOUT: Duration = Duration::from_secs(60);

/// A payload's layout as Rust has it: type name, size, alignment, `(field, offset, size)`.
#[derive(Debug, PartialEq)]
struct Layout {
    type_name: String,
    size: usize,
    align: usize,
    fields: Vec<(String, usize, usize)>,
}

fn field_size<T, F>(_: fn(&T) -> &F) -> usize {
    size_of::<F>()
}

macro_rules! layout {
    ($t:ty; $($f:ident),+ $(,)?) => {
        Layout {
            // SAFETY: `type_name` only returns the `#[type_name]` string of the derive.
            type_name: unsafe { <$t as ZeroCopySend>::type_name() }.to_string(),
            size: size_of::<$t>(),
            align: align_of::<$t>(),
            fields: vec![$((
                stringify!($f).to_string(),
                offset_of!($t, $f),
                field_size(|s: &$t| &s.$f),
            )),+],
        }
    };
}

/// Every payload in the order of the documented tables.
fn rust_layouts() -> Vec<(&'static str, Layout)> {
    vec![
        (
            "ImuSample",
            layout!(ImuSample; stamp_ns, sequence, heading_rad, yaw_rate_rad_s, valid, reserved),
        ),
        (
            "VehicleState",
            layout!(VehicleState; stamp_ns, sequence, heading_rad, yaw_rate_rad_s, speed_bl_s,
                x_m, y_m, heading_setpoint_rad, speed_setpoint_bl_s, fin_motor_hz_commanded,
                fin_motor_hz_measured, fin_crank_angle_rad, tail_hz_commanded, tail_hz_measured,
                fin_duty, tail_duty, battery_v, fin_current_a, tail_current_a,
                fin_driver_temperature_c, tail_driver_temperature_c, loop_lateness_p50_ns,
                loop_lateness_p99_ns, loop_lateness_max_ns, loop_overruns, loop_count, mode,
                link_state, fault_flags, fin_direction, fin_engaged, mission_waypoint_index,
                mission_waypoint_count, mission_complete, imu_sequence_used, imu_stamp_used_ns,
                position_sigma_x_m, position_sigma_y_m, speed_scale, position_fixes_accepted,
                position_fixes_rejected),
        ),
        (
            "Event",
            layout!(Event; stamp_ns, sequence, old_value, new_value, kind, fault_bit),
        ),
        (
            "CommandRequest",
            layout!(CommandRequest; stamp_ns, sequence, heading_rad, speed_bl_s, fin_hz_signed,
                tail_hz, waypoints, kind, mode, waypoint_count, reserved),
        ),
        (
            "CommandReply",
            layout!(CommandReply; stamp_ns, sequence, accepted, reason, message_len, reserved,
                message),
        ),
        (
            "PlantTruth",
            layout!(PlantTruth; stamp_ns, sequence, driver_frames_accepted,
                driver_serial_timeouts, sim_time_s, x_m, y_m, heading_rad,
                heading_unwrapped_rad, yaw_rate_rad_s, surge_m_s, fin_duty, tail_duty,
                fin_crank_rate_rad_s, tail_crank_rate_rad_s, since_last_frame_s,
                driver_timed_out, reserved),
        ),
    ]
}

fn python_layout(json: &Value) -> Layout {
    let n = |v: &Value| v.as_u64().expect("a number") as usize;
    Layout {
        type_name: json["type_name"].as_str().expect("type name").to_string(),
        size: n(&json["size"]),
        align: n(&json["align"]),
        fields: json["fields"]
            .as_array()
            .expect("fields")
            .iter()
            .map(|f| {
                (
                    f[0].as_str().expect("field name").to_string(),
                    n(&f[1]),
                    n(&f[2]),
                )
            })
            .collect(),
    }
}

/// The interpreter named by `SCOMBER_PYTHON`, or, when it is unset, the repository's own
/// virtual environment `target/python-venv`, made here once with `iceoryx2==0.10.0` from PyPI
/// if it is missing (what `.ci/run` makes too), so `cargo test --workspace` needs nothing set up
/// by hand. Checked to import the bindings; panics otherwise (never a skip).
fn python() -> PathBuf {
    static PROVISIONED: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    let python = match std::env::var_os("SCOMBER_PYTHON") {
        Some(p) => PathBuf::from(p),
        None => PROVISIONED.get_or_init(provision_venv).clone(),
    };

    let out = Command::new(&python)
        .args([
            "-c",
            "import iceoryx2, importlib.metadata as m; print(m.version('iceoryx2'))",
        ])
        .output()
        .unwrap_or_else(|e| panic!("SCOMBER_PYTHON={}: cannot run: {e}", python.display()));
    let version = String::from_utf8_lossy(&out.stdout).trim().to_string();
    assert!(
        out.status.success(),
        "SCOMBER_PYTHON={} has no iceoryx2 bindings (pip install iceoryx2==0.10.0):\n{}",
        python.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        version.starts_with("0.10."),
        "the bindings must match the iceoryx2 crate (0.10.x), found {version}"
    );
    python
}

/// `target/python-venv` with the iceoryx2 0.10 bindings, made if missing; panics if it cannot be.
fn provision_venv() -> PathBuf {
    let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/python-venv");
    let python = venv.join("bin/python");
    let has_bindings = |python: &Path| {
        Command::new(python)
            .args(["-c", "import iceoryx2"])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if has_bindings(&python) {
        return python;
    }
    let run = |cmd: &mut Command, what: &str| {
        let out = cmd
            .output()
            .unwrap_or_else(|e| panic!("SCOMBER_PYTHON is unset and {what} could not run: {e}"));
        assert!(
            out.status.success(),
            "SCOMBER_PYTHON is unset and {what} failed (set SCOMBER_PYTHON to a python3 with \
             iceoryx2==0.10.0 instead):\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    run(
        Command::new("python3").arg("-m").arg("venv").arg(&venv),
        "`python3 -m venv target/python-venv`",
    );
    run(
        Command::new(venv.join("bin/pip")).args([
            "install",
            "--quiet",
            "--disable-pip-version-check",
            "iceoryx2==0.10.0",
        ]),
        "`pip install iceoryx2==0.10.0` into target/python-venv",
    );
    python
}

/// Runs `cmd` to its end within `timeout` (killed after), collecting stdout and stderr.
fn run_bounded(mut cmd: Command, timeout: Duration) -> Output {
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("spawn {cmd:?}: {e}"));
    // Drain both pipes on threads so a chatty child never blocks on a full pipe.
    let mut out_pipe = child.stdout.take().expect("piped stdout");
    let mut err_pipe = child.stderr.take().expect("piped stderr");
    let out_reader = std::thread::spawn(move || {
        let mut buf = Vec::new();
        let _ = out_pipe.read_to_end(&mut buf);
        buf
    });
    let err_reader = std::thread::spawn(move || {
        let mut buf = Vec::new();
        let _ = err_pipe.read_to_end(&mut buf);
        buf
    });
    let end = Instant::now() + timeout;
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for the child") {
            break status;
        }
        if Instant::now() >= end {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "{cmd:?} did not finish within {timeout:?}; stderr:\n{}",
                String::from_utf8_lossy(&err_reader.join().unwrap_or_default())
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Output {
        status,
        stdout: out_reader.join().unwrap_or_default(),
        stderr: err_reader.join().unwrap_or_default(),
    }
}

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn assert_quiet(what: &str, text: &str) {
    assert!(
        !text.contains(CONFIG_NOTICE),
        "{what} printed iceoryx2's config notice:\n{text}"
    );
}

#[test]
fn the_python_client_reads_state_and_events_and_gets_command_replies() {
    let python = python();
    let mut rig = Rig::new("python");
    rig.start_plant();
    rig.start_daemon();
    let started_ns = monotonic_ns();

    let mut cmd = Command::new(&python);
    cmd.arg(repo().join("tests/python/check_client.py"))
        .arg(&rig.prefix)
        // As strict as iceoryx2 gets: a notice at any level would show.
        .env("IOX2_LOG_LEVEL", "trace");
    let out = run_bounded(cmd, CLIENT_TIMEOUT);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "the Python client failed:\n{stderr}");
    let report: Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("client output is not JSON ({e}):\n{stderr}"));

    // Layouts: Python's ctypes classes are the Rust structs, field by field.
    for (name, rust) in rust_layouts() {
        let py = &report["layouts"][name];
        assert_eq!(
            python_layout(py),
            rust,
            "{name}: Python (left) vs Rust (right)"
        );
        assert_eq!(
            py["struct_size"].as_u64(),
            Some(rust.size as u64),
            "{name}: the Python struct format's size"
        );
    }

    // A state with sane fields: the daemon's, live, link up, idle, the plant's battery.
    let state = &report["state"];
    let battery_v = scomber_plant::hil::SimConfig::load(&rig.config)
        .expect("config")
        .plant
        .battery_v;
    assert!(state["sequence"].as_u64().unwrap_or(0) > 0, "{state}");
    let stamp = state["stamp_ns"].as_u64().expect("stamp");
    assert!(stamp > 0 && stamp <= monotonic_ns(), "{state}");
    assert_eq!(state["link_state"], 1, "link up: {state}");
    assert_eq!(state["mode"], 0, "idle at start: {state}");
    assert!(
        (state["battery_v"].as_f64().expect("battery read back") - battery_v).abs() < 0.11,
        "{state}"
    );
    assert!(state["heading_rad"].as_f64().expect("heading").abs() < 0.2);
    assert!(
        state["heading_setpoint_rad"].is_null(),
        "no setpoint in idle"
    );

    // Replies: accepted, rejected with the reason and a message naming the value.
    let replies = &report["replies"];
    for ok in ["speed_ok", "heading_ok", "stop"] {
        assert_eq!(replies[ok]["accepted"], 1, "{ok}: {}", replies[ok]);
        assert_eq!(replies[ok]["reason"], 0, "{ok}");
    }
    let bad = &replies["speed_out_of_range"];
    assert_eq!(bad["accepted"], 0, "{bad}");
    assert_eq!(bad["reason"], 2, "out-of-range: {bad}");
    assert!(
        bad["message"].as_str().unwrap_or("").contains("speed_bl_s"),
        "{bad}"
    );
    assert_eq!(replies["heading_nan"]["reason"], 1, "not-finite");
    let sequences: Vec<u64> = [
        "speed_ok",
        "speed_out_of_range",
        "heading_nan",
        "heading_ok",
    ]
    .iter()
    .map(|k| replies[*k]["sequence"].as_u64().expect("sequence"))
    .collect();
    assert_eq!(sequences, [1, 2, 3, 4], "each reply answers its request");
    assert_eq!(
        report["state_after"]["mode"], 1,
        "heading-hold after the heading command"
    );
    assert_eq!(report["state_after"]["heading_setpoint_rad"], 0.5);

    // Events: the link coming up (history) and the mode change, in sequence without gaps.
    let events = report["events"].as_array().expect("events");
    let kinds: Vec<&str> = events
        .iter()
        .map(|e| e["kind_name"].as_str().unwrap_or("?"))
        .collect();
    assert!(kinds.contains(&"link-state-changed"), "{kinds:?}");
    let mode_change = events
        .iter()
        .find(|e| e["kind_name"] == "mode-changed" && e["new_value"] == 1)
        .unwrap_or_else(|| panic!("a mode change to heading-hold in {events:?}"));
    assert!(mode_change["stamp_ns"].as_u64().unwrap_or(0) > started_ns);
    let seqs: Vec<u64> = events
        .iter()
        .map(|e| e["sequence"].as_u64().expect("sequence"))
        .collect();
    assert!(
        seqs.windows(2).all(|w| w[1] == w[0] + 1),
        "gap-free: {seqs:?}"
    );

    assert_quiet("the Python client", &stderr);
}

#[test]
fn no_tool_prints_the_iceoryx2_config_notice() {
    let mut rig = Rig::new("quiet");
    rig.start_plant();
    rig.start_daemon();
    for args in [
        &["status"][..],
        &["faults"],
        &["speed", "0.1"],
        &["speed", "5"],
    ] {
        let mut cmd = Command::new(bin_dir().join("scomberctl"));
        cmd.arg("--prefix")
            .arg(&rig.prefix)
            .args(args)
            .env("IOX2_LOG_LEVEL", "warn");
        let out = run_bounded(cmd, Duration::from_secs(20));
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            !text.trim().is_empty(),
            "scomberctl {args:?} printed something"
        );
        assert_quiet(&format!("scomberctl {args:?}"), &text);
    }
    for p in [rig.plant.as_ref(), rig.daemon.as_ref()]
        .into_iter()
        .flatten()
    {
        let log = p.log_tail(100_000);
        assert!(log.contains("running"), "{}: {log}", p.name);
        assert_quiet(&p.name, &log);
    }
}

#[test]
fn a_scomberctl_recording_satisfies_its_schemas_message_by_message() {
    let mut rig = Rig::new("record");
    rig.start_plant();
    rig.start_daemon();
    let file = rig.dir.join("run.mcap");
    let mut cmd = Command::new(bin_dir().join("scomberctl"));
    cmd.arg("--prefix")
        .arg(&rig.prefix)
        .arg("record")
        .arg(&file)
        .args(["--max-states", "150"]);
    let recorder = std::thread::spawn(move || run_bounded(cmd, Duration::from_secs(30)));
    // Events while recording: a mode change (heading hold) and back (stop).
    std::thread::sleep(Duration::from_millis(500));
    rig.command(CommandRequest::set_speed(0.25), Duration::from_secs(5));
    rig.command(CommandRequest::set_heading(0.3), Duration::from_secs(5));
    rig.command(CommandRequest::stop(), Duration::from_secs(5));
    let out = recorder.join().expect("recorder thread");
    assert!(
        out.status.success(),
        "scomberctl record: {}",
        String::from_utf8_lossy(&out.stderr)
    );

    let checked = scomber_daemon::ctl::schema::check_recording(&file)
        .unwrap_or_else(|problems| panic!("{problems}"));
    assert!(checked >= 150, "{checked} messages");
    let events =
        scomber_daemon::ctl::record::read_topic(&file, scomber_daemon::ctl::record::EVENTS_TOPIC)
            .expect("events");
    let to_hold = events
        .iter()
        .find(|e| e["kind"] == "mode-changed" && e["new"] == "heading-hold")
        .unwrap_or_else(|| panic!("a mode change recorded: {events:?}"));
    assert_eq!(to_hold["new_value"], 1, "{to_hold}");
    assert!(
        to_hold.get("fault").is_none(),
        "no fault on a mode change: {to_hold}"
    );
    let states =
        scomber_daemon::ctl::record::read_topic(&file, scomber_daemon::ctl::record::STATE_TOPIC)
            .expect("states");
    assert!(
        states.iter().all(|s| s
            .as_object()
            .is_some_and(|m| m.values().all(|v| !v.is_null()))),
        "no nulls in recorded states"
    );
}

#[test]
fn the_sweep_shows_progress_on_a_terminal_and_nothing_in_a_pipe() {
    let plant = bin_dir().join("scomber-plant");
    let args = ["sweep", "--motor-hz", "1,2", "--speed-bl-s", "0.25"];
    let mut cmd = Command::new(&plant);
    cmd.args(args);
    let out = run_bounded(cmd, Duration::from_secs(300));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        // The bar's own marks (its prefix and position), not the sweep's summary line.
        !stderr.contains("sweep [") && !stderr.contains("/2 cells") && !stderr.contains('\r'),
        "no bar when stderr is a pipe: {stderr:?}"
    );
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).lines().count(),
        3,
        "the CSV"
    );

    // script(1) (util-linux, on every Debian) runs the sweep on a pseudo-terminal.
    let line = format!("{} {}", plant.display(), args.join(" "));
    let mut cmd = Command::new("script");
    cmd.args(["-qec", &line, "/dev/null"]);
    let out = run_bounded(cmd, Duration::from_secs(300));
    let screen = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{screen}");
    assert!(
        screen.contains("sweep [") && screen.contains("/2 cells"),
        "a bar on a terminal: {screen:?}"
    );
}

/// `text` without ANSI escape sequences (CSI: ESC [ ... final byte).
fn strip_ansi(text: &str) -> String {
    let mut out = String::new();
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '\x1b' && chars.peek() == Some(&'[') {
            chars.next();
            for c in chars.by_ref() {
                if ('@'..='~').contains(&c) {
                    break;
                }
            }
        } else {
            out.push(c);
        }
    }
    out
}

#[test]
fn the_monitor_redraws_in_place_within_80_columns_on_a_terminal() {
    let mut rig = Rig::new("monitor");
    rig.start_plant();
    rig.start_daemon();
    // script(1) gives the monitor a pseudo-terminal; timeout(1) ends it with SIGINT, as Ctrl-C.
    let line = format!(
        "timeout -s INT 2 {} --prefix {} monitor",
        bin_dir().join("scomberctl").display(),
        rig.prefix
    );
    let mut cmd = Command::new("script");
    cmd.args(["-qec", &line, "/dev/null"]);
    let out = run_bounded(cmd, Duration::from_secs(30));
    let raw = String::from_utf8_lossy(&out.stdout);
    let frames = raw.matches("\x1b[H").count();
    assert!(frames >= 2, "several frames in 2 s: {raw:?}");
    assert_eq!(
        raw.matches("\x1b[2J").count(),
        1,
        "the screen is cleared once, then overwritten in place"
    );
    let screen = strip_ansi(&raw);
    for l in screen.lines() {
        let l = l.trim_end_matches('\r');
        assert!(
            l.chars().count() <= 80,
            "{} columns: {l:?}",
            l.chars().count()
        );
    }
    assert!(screen.contains("faults none"), "{screen}");
    assert!(screen.contains("mode idle"), "{screen}");
    assert!(
        !screen.lines().any(|l| l.starts_with("mission")),
        "no mission line outside mission mode: {screen}"
    );
}
