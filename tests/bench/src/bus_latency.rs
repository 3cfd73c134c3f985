//! Scenario 2: publish-to-receive latency of a `VehicleState` to monitor processes over
//! iceoryx2 (`DaemonBus::publish_state`, the daemon's own publisher), against UDP loopback
//! datagrams of the same size, with one and with eight monitors attached. The publisher stamps
//! each message with `CLOCK_MONOTONIC` just before the send (one stamp per publish, also for
//! eight UDP receivers, as one iceoryx2 publish reaches them all); the monitors (child processes
//! of this executable, see [`super::monitor_child`]) subtract it from their receive time.

use std::io::{BufRead, BufReader};
use std::net::UdpSocket;
use std::path::Path;
use std::process::{ChildStdout, Command, Stdio};
use std::time::{Duration, Instant};

use scomber_daemon::bus::{DaemonBus, Ipc, VehicleState, monotonic_ns};
use scomber_daemon::time::sleep_until_ns;

use super::monitor_child::Transport;
use super::stats::summarize;
use super::table::{Row, Value};
use scomber_rig::procs::{ChildGuard, unique};

/// Interval between publishes, ns (500 Hz: ten times the daemon's state rate).
pub const PUBLISH_PERIOD_NS: u64 = 2_000_000;

struct Monitor {
    guard: ChildGuard,
    stdout: BufReader<ChildStdout>,
    port: u16,
}

fn spawn_monitor(transport: Transport, prefix: &str, k: usize) -> Result<Monitor, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let t = match transport {
        Transport::Iox => "iox",
        Transport::Udp => "udp",
    };
    let mut child = Command::new(exe)
        .args(["--monitor-child", t, "--prefix", prefix])
        .arg("--monitor-name")
        .arg(format!("bench-monitor-{}-{k}", std::process::id()))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .map_err(|e| format!("cannot start a monitor child: {e}"))?;
    let stdout = child
        .stdout
        .take()
        .ok_or_else(|| "monitor child has no stdout".to_string())?;
    let guard = ChildGuard::new(child, format!("monitor {k}"));
    let mut stdout = BufReader::new(stdout);
    let mut line = String::new();
    stdout
        .read_line(&mut line)
        .map_err(|e| format!("monitor child: {e}"))?;
    let port = line
        .trim()
        .strip_prefix("ready ")
        .and_then(|p| p.parse().ok())
        .ok_or_else(|| format!("monitor child said {line:?}, expected `ready <port>`"))?;
    Ok(Monitor {
        guard,
        stdout,
        port,
    })
}

fn collect(monitors: Vec<Monitor>) -> Result<(Vec<f64>, usize), String> {
    let mut all = Vec::new();
    let mut per_monitor_min = usize::MAX;
    for mut m in monitors {
        let mut n = 0;
        let mut line = String::new();
        loop {
            line.clear();
            let got = m
                .stdout
                .read_line(&mut line)
                .map_err(|e| format!("{}: {e}", m.guard.name()))?;
            let t = line.trim();
            if got == 0 || t == "end" {
                break;
            }
            if let Ok(ns) = t.parse::<u64>() {
                all.push(ns as f64 * 1e-3);
                n += 1;
            }
        }
        per_monitor_min = per_monitor_min.min(n);
        if let Some(mut c) = m.guard.into_child() {
            let _ = c.wait();
        }
    }
    Ok((all, per_monitor_min))
}

fn run_iox(n_monitors: usize, messages: usize) -> Result<(Vec<f64>, usize), String> {
    let prefix = format!("scomber-bench-{}-bus-{}", std::process::id(), unique());
    let mut bus = DaemonBus::<Ipc>::open(&prefix, "bench-publisher").map_err(|e| e.to_string())?;
    let monitors: Vec<Monitor> = (0..n_monitors)
        .map(|k| spawn_monitor(Transport::Iox, &prefix, k))
        .collect::<Result<_, _>>()?;
    let end = Instant::now() + Duration::from_secs(10);
    while bus.state_subscribers() < n_monitors {
        if Instant::now() > end {
            return Err("monitors did not attach to the state service".into());
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let mut deadline = monotonic_ns();
    for _ in 0..messages {
        deadline += PUBLISH_PERIOD_NS;
        sleep_until_ns(deadline);
        let state = VehicleState {
            stamp_ns: monotonic_ns(),
            ..VehicleState::default()
        };
        bus.publish_state(&state).map_err(|e| e.to_string())?;
    }
    for _ in 0..5 {
        std::thread::sleep(Duration::from_millis(20));
        bus.publish_state(&VehicleState::default())
            .map_err(|e| e.to_string())?;
    }
    collect(monitors)
}

fn run_udp(n_monitors: usize, messages: usize) -> Result<(Vec<f64>, usize), String> {
    let monitors: Vec<Monitor> = (0..n_monitors)
        .map(|k| spawn_monitor(Transport::Udp, "unused", k))
        .collect::<Result<_, _>>()?;
    let sock = UdpSocket::bind("127.0.0.1:0").map_err(|e| e.to_string())?;
    let ports: Vec<u16> = monitors.iter().map(|m| m.port).collect();
    let mut payload = vec![0u8; std::mem::size_of::<VehicleState>()];
    let mut deadline = monotonic_ns();
    for _ in 0..messages {
        deadline += PUBLISH_PERIOD_NS;
        sleep_until_ns(deadline);
        payload[..8].copy_from_slice(&monotonic_ns().to_le_bytes());
        for &p in &ports {
            sock.send_to(&payload, ("127.0.0.1", p))
                .map_err(|e| e.to_string())?;
        }
    }
    payload[..8].copy_from_slice(&0u64.to_le_bytes());
    for _ in 0..5 {
        std::thread::sleep(Duration::from_millis(20));
        for &p in &ports {
            let _ = sock.send_to(&payload, ("127.0.0.1", p));
        }
    }
    collect(monitors)
}

/// Rows: one monitor, eight monitors; iceoryx2 vs UDP.
pub fn run(_scomberd: &Path, messages: usize) -> Result<Vec<Row>, String> {
    let mut rows = Vec::new();
    for n in [1usize, 8] {
        let (iox, iox_min) = run_iox(n, messages)?;
        let (udp, udp_min) = run_udp(n, messages)?;
        rows.push(Row {
            figure: format!(
                "VehicleState publish → receive, iceoryx2, {n} monitor process{}",
                if n > 1 { "es" } else { "" }
            ),
            value: summarize(&iox).map_or(Value::Missing, Value::Dist),
            baseline_name: format!(
                "UDP loopback, {} B datagram, {n} receiver{}",
                std::mem::size_of::<VehicleState>(),
                if n > 1 { "s" } else { "" }
            ),
            baseline: summarize(&udp).map_or(Value::Missing, Value::Dist),
            unit: "µs",
            note: format!(
                "{messages} msgs at 500 Hz; received per monitor ≥ {iox_min} (iox), ≥ {udp_min} (udp); receivers spin with sched_yield"
            ),
        });
    }
    Ok(rows)
}
