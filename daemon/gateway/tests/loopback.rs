//! The gateway as a process on loopback: a vehicle bus (the test plays scomberd, publishing
//! states at 50 Hz and events), `scomber-gateway` in peer mode listening on 127.0.0.1, and a
//! shore Zenoh session in this process that connects to it. Shore receives the vehicle's states
//! at the gateway's rate and every event, each the JSON a recording holds.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use std::process::{Child, Command};
use std::time::{Duration, Instant};

use scomber_daemon::bus::{DaemonBus, Event, EventKind, Ipc, VehicleState, monotonic_ns};
use scomber_daemon::ctl::schema;
use scomber_gateway::keys;
use serde_json::Value;
use zenoh::Wait;

/// A port free on 127.0.0.1 (bound and released; nothing else on the box races for it within
/// the test's first second).
fn free_port() -> u16 {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    listener.local_addr().unwrap().port()
}

struct Gateway(Child);

impl Gateway {
    fn start(prefix: &str, vehicle: &str, port: u16) -> Gateway {
        Gateway(
            Command::new(env!("CARGO_BIN_EXE_scomber-gateway"))
                .args(["--prefix", prefix, "--vehicle-id", vehicle])
                .args(["--state-rate-hz", "10"])
                .args(["--listen", &format!("tcp/127.0.0.1:{port}")])
                .spawn()
                .unwrap(),
        )
    }

    /// SIGTERM, then the exit status.
    fn stop(mut self) -> std::process::ExitStatus {
        // SAFETY: kill(2) on our own, not yet reaped, child.
        unsafe { libc::kill(self.0.id() as i32, libc::SIGTERM) };
        let end = Instant::now() + Duration::from_secs(5);
        loop {
            if let Some(status) = self.0.try_wait().unwrap() {
                return status;
            }
            assert!(Instant::now() < end, "gateway did not exit on SIGTERM");
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Gateway {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn shore(port: u16) -> zenoh::Session {
    let mut config = zenoh::Config::default();
    config.insert_json5("mode", r#""peer""#).unwrap();
    config
        .insert_json5("connect/endpoints", &format!(r#"["tcp/127.0.0.1:{port}"]"#))
        .unwrap();
    config.insert_json5("listen/endpoints", "[]").unwrap();
    config
        .insert_json5("scouting/multicast/enabled", "false")
        .unwrap();
    zenoh::open(config).wait().unwrap()
}

#[test]
fn shore_gets_the_vehicles_states_at_the_gateways_rate_and_every_event() {
    let prefix = format!("scomber-gw-test-{}", std::process::id());
    let vehicle = "fish-1";
    let mut bus = DaemonBus::<Ipc>::open(&prefix, "daemon").unwrap();
    let port = free_port();
    let gateway = Gateway::start(&prefix, vehicle, port);
    let session = shore(port);
    let states = session.declare_subscriber(keys::ALL_STATES).wait().unwrap();
    let events = session.declare_subscriber(keys::ALL_EVENTS).wait().unwrap();

    // scomberd's side: 50 Hz states; three events once shore has seen a state (Zenoh delivers
    // to the subscribers present, so earlier ones are not shore's to miss).
    let mut received: Vec<(String, Value)> = Vec::new();
    let mut first_state_at = None;
    let mut published = 0u64;
    let end = Instant::now() + Duration::from_secs(20);
    while first_state_at.is_none_or(|t: Instant| t.elapsed() < Duration::from_secs(3)) {
        assert!(
            Instant::now() < end,
            "no state reached shore; got {received:?}"
        );
        published += 1;
        bus.publish_state(&VehicleState {
            stamp_ns: monotonic_ns(),
            mode: 1,
            ..VehicleState::unknown()
        })
        .unwrap();
        while let Some(sample) = states.try_recv().unwrap() {
            let text = sample.payload().try_to_string().unwrap().into_owned();
            received.push((
                sample.key_expr().as_str().to_string(),
                serde_json::from_str(&text).unwrap(),
            ));
            if first_state_at.is_none() {
                first_state_at = Some(Instant::now());
                for (old, new) in [(0, 1), (1, 2), (2, 0)] {
                    let event = Event::new(monotonic_ns(), EventKind::ModeChanged, old, new);
                    bus.publish_event(&event).unwrap();
                }
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    // 3 s after the first state at 10 Hz: about 30 states, each the newest of its period.
    let n = received.len();
    assert!(
        (20..=40).contains(&n),
        "{n} states in 3 s at 10 Hz ({published} published)"
    );
    for (key, state) in &received {
        assert_eq!(keys::vehicle_of(key), Some(vehicle), "{key}");
        let problems = schema::validate(&schema::state_schema(), state);
        assert!(problems.is_empty(), "{problems:?} in {state}");
        assert_eq!(state["mode"], "heading-hold", "{state}");
    }
    let sequences: Vec<u64> = received
        .iter()
        .map(|(_, s)| s["sequence"].as_u64().unwrap())
        .collect();
    assert!(sequences.windows(2).all(|w| w[0] < w[1]), "{sequences:?}");

    let mut got_events = Vec::new();
    let end = Instant::now() + Duration::from_secs(5);
    while got_events.len() < 3 && Instant::now() < end {
        if let Some(sample) = events.recv_timeout(Duration::from_millis(100)).unwrap() {
            let text = sample.payload().try_to_string().unwrap().into_owned();
            got_events.push(serde_json::from_str::<Value>(&text).unwrap());
        }
    }
    assert_eq!(got_events.len(), 3, "{got_events:?}");
    for (k, e) in got_events.iter().enumerate() {
        let problems = schema::validate(&schema::event_schema(), e);
        assert!(problems.is_empty(), "{problems:?} in {e}");
        assert_eq!(e["sequence"].as_u64(), Some(k as u64 + 1), "{got_events:?}");
    }
    assert_eq!(got_events[2]["new"], "idle", "{got_events:?}");

    let status = gateway.stop();
    assert!(status.success(), "gateway exit {status}");
}

/// A vehicle bus publishing states at 50 Hz on its own thread (iceoryx2 ports stay on the
/// thread that made them) until dropped.
struct FakeVehicle {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl FakeVehicle {
    fn start(prefix: &str, mode: u32, battery_v: f64) -> FakeVehicle {
        use std::sync::atomic::{AtomicBool, Ordering};
        let stop = std::sync::Arc::new(AtomicBool::new(false));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let thread = {
            let stop = stop.clone();
            let prefix = prefix.to_string();
            std::thread::spawn(move || {
                let mut bus = DaemonBus::<Ipc>::open(&prefix, "daemon").unwrap();
                ready_tx.send(()).unwrap();
                while !stop.load(Ordering::Relaxed) {
                    bus.publish_state(&VehicleState {
                        stamp_ns: monotonic_ns(),
                        mode,
                        battery_v,
                        ..VehicleState::unknown()
                    })
                    .unwrap();
                    std::thread::sleep(Duration::from_millis(20));
                }
            })
        };
        ready_rx.recv().unwrap();
        FakeVehicle {
            stop,
            thread: Some(thread),
        }
    }
}

impl Drop for FakeVehicle {
    fn drop(&mut self) {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn shore_tool(ports: &[u16], args: &[&str]) -> std::process::Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_scomber-shore"));
    for port in ports {
        cmd.args(["--connect", &format!("tcp/127.0.0.1:{port}")]);
    }
    cmd.args(args).output().unwrap()
}

/// Two vehicles, a gateway each; `scomber-shore` connected to both lists both in `fleet`, shows
/// one in `status`, and says after its timeout that a vehicle no gateway serves is not heard.
#[test]
fn the_shore_tool_sees_two_vehicles_through_their_gateways() {
    let base = format!("scomber-gw-fleet-{}", std::process::id());
    let _a = FakeVehicle::start(&format!("{base}-a"), 1, 15.5);
    let _b = FakeVehicle::start(&format!("{base}-b"), 2, f64::NAN);
    let (pa, pb) = (free_port(), free_port());
    let ga = Gateway::start(&format!("{base}-a"), "fish-a", pa);
    let gb = Gateway::start(&format!("{base}-b"), "fish-b", pb);

    let out = shore_tool(&[pa, pb], &["fleet", "--listen-ms", "3000", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 2, "{rows:?}");
    assert_eq!(rows[0]["vehicle_id"], "fish-a");
    assert_eq!(rows[0]["mode"], "heading-hold");
    assert_eq!(rows[0]["battery_v"], 15.5);
    assert_eq!(rows[1]["vehicle_id"], "fish-b");
    assert_eq!(rows[1]["mode"], "mission");
    assert!(rows[1]["battery_v"].is_null(), "unknown battery: {rows:?}");
    for r in rows {
        assert!(r["age_s"].as_f64().unwrap() < 1.0, "{r}");
    }

    let out = shore_tool(&[pa, pb], &["status", "--vehicle", "fish-b", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let state: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(state["mode"], "mission");
    assert!(
        schema::validate(&schema::state_schema(), &state).is_empty(),
        "{state}"
    );

    // Commands are off without an allow-list: the gateway says so, nothing reaches the bus.
    let out = shore_tool(&[pa, pb], &["stop", "--vehicle", "fish-a"]);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    assert!(
        String::from_utf8_lossy(&out.stdout)
            .contains("rejected by the gateway (commands-disabled)"),
        "{out:?}"
    );

    let out = shore_tool(
        &[pa, pb],
        &["--timeout-ms", "1500", "status", "--vehicle", "fish-c"],
    );
    assert_eq!(out.status.code(), Some(2), "no gateway serves fish-c");
    assert!(String::from_utf8_lossy(&out.stderr).contains("no state from vehicle \"fish-c\""));

    assert!(ga.stop().success());
    assert!(gb.stop().success());
}

/// An allow-list over plain TCP: the gateway refuses to start (exit 2) and says what is missing.
#[test]
fn commands_without_tls_are_refused_at_start() {
    let out = Command::new(env!("CARGO_BIN_EXE_scomber-gateway"))
        .args(["--prefix", "scomber-gw-notls", "--vehicle-id", "fish-1"])
        .args(["--listen", "tcp/127.0.0.1:0", "--allow-command", "stop"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--allow-command: commands need TLS-only links"),
        "{err}"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_scomber-gateway"))
        .args(["--vehicle-id", "fish-1", "--allow-command", "self-destruct"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("is not a command kind"),
        "{out:?}"
    );
}
