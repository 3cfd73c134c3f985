//! Scenario 2: publish-to-receive latency of a `VehicleState` to monitor processes, with one
//! and with eight monitors attached, three ways in the same run:
//!
//! - the daemon's state path: `DaemonOutputs::publish_state` on the calling thread, as
//!   scomberd's control thread does (event-history update, then the loan of iceoryx2's
//!   `send_copy`, served from the thread's allocation pool: [`rt_alloc`]);
//! - raw iceoryx2: the same service (`STATE_QOS`) and payload, one `Publisher::send_copy` on the
//!   calling thread (no event-history update);
//! - UDP loopback datagrams of the same size.
//!
//! The publisher stamps each message with `CLOCK_MONOTONIC` just before the hand-over (one
//! stamp per publish, also for eight UDP receivers, as one iceoryx2 publish reaches them all);
//! the monitors (child processes of this executable, see [`super::monitor_child`], the same
//! receiver loop for both iceoryx2 paths) subtract it from their receive time.

use std::io::{BufRead, BufReader};
use std::net::UdpSocket;
use std::path::Path;
use std::process::{ChildStdout, Command, Stdio};
use std::time::{Duration, Instant};

use iceoryx2::service::port_factory::PortFactory as _;
use scomber_daemon::bus::daemon_side::DaemonOutputs;
use scomber_daemon::bus::services::STATE_QOS;
use scomber_daemon::bus::{Ipc, ServiceNames, VehicleState, monotonic_ns, node};
use scomber_daemon::service::rt_alloc;
use scomber_daemon::time::sleep_until_ns;

use super::monitor_child::Transport;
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

/// How a state reaches iceoryx2.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum IoxPath {
    /// scomberd's outputs, published on this thread as its control thread does.
    Daemon,
    /// One `send_copy` on a plain publisher of the state service.
    Raw,
}

fn run_iox(path: IoxPath, n_monitors: usize, messages: usize) -> Result<(Vec<f64>, usize), String> {
    let prefix = format!("scomber-bench-{}-bus-{}", std::process::id(), unique());
    let names = ServiceNames::new(&prefix).map_err(|e| e.to_string())?;
    // The service handle is opened in both cases (it counts the attached monitors); the state
    // service takes one publisher: the raw one or the daemon's.
    let raw_node = node::create_node::<Ipc>("bench-raw-publisher").map_err(|e| e.to_string())?;
    let service = node::open_pubsub::<Ipc, VehicleState>(&raw_node, &names.state, &STATE_QOS)
        .map_err(|e| e.to_string())?;
    let (raw, mut daemon) = match path {
        IoxPath::Raw => (
            Some(node::publisher(&service, &names.state).map_err(|e| e.to_string())?),
            None,
        ),
        IoxPath::Daemon => (
            None,
            Some(
                DaemonOutputs::<Ipc>::open(&prefix, "bench-publisher")
                    .map_err(|e| e.to_string())?,
            ),
        ),
    };
    let monitors: Vec<Monitor> = (0..n_monitors)
        .map(|k| spawn_monitor(Transport::Iox, &prefix, k))
        .collect::<Result<_, _>>()?;
    let end = Instant::now() + Duration::from_secs(10);
    while service.dynamic_config().number_of_subscribers() < n_monitors {
        if Instant::now() > end {
            return Err("monitors did not attach to the state service".into());
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let mut publish = |state: VehicleState| -> Result<(), String> {
        if let Some(d) = daemon.as_mut() {
            d.publish_state(&state).map_err(|e| e.to_string())?;
        }
        if let Some(r) = &raw {
            r.send_copy(state).map_err(|e| format!("{e:?}"))?;
        }
        Ok(())
    };
    // Both paths publish with this thread's pool serving its small allocations, as
    // scomberd's control thread does.
    rt_alloc::serve_this_thread();
    let sent = (|| {
        let mut deadline = monotonic_ns();
        for _ in 0..messages {
            deadline += PUBLISH_PERIOD_NS;
            sleep_until_ns(deadline);
            publish(VehicleState {
                stamp_ns: monotonic_ns(),
                ..VehicleState::default()
            })?;
        }
        for _ in 0..5 {
            std::thread::sleep(Duration::from_millis(20));
            publish(VehicleState::default())?;
        }
        Ok::<(), String>(())
    })();
    rt_alloc::stop_serving_this_thread();
    sent?;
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

/// Rows: one monitor, eight monitors; the daemon's state path against UDP, and against raw
/// iceoryx2.
pub fn run(_scomberd: &Path, messages: usize) -> Result<Vec<Row>, String> {
    let mut rows = Vec::new();
    for n in [1usize, 8] {
        let (daemon, daemon_min) = run_iox(IoxPath::Daemon, n, messages)?;
        let (raw, raw_min) = run_iox(IoxPath::Raw, n, messages)?;
        let (udp, udp_min) = run_udp(n, messages)?;
        let plural = |one: &str, many: &str| {
            if n > 1 {
                many.to_string()
            } else {
                one.to_string()
            }
        };
        let figure = format!(
            "VehicleState publish → receive, daemon's state path (DaemonOutputs::publish_state on the publishing thread), {n} monitor {}",
            plural("process", "processes")
        );
        let value = Value::dist(&daemon);
        let received = format!(
            "{messages} msgs at 500 Hz; received per monitor ≥ {daemon_min} (daemon), ≥ {raw_min} (raw), ≥ {udp_min} (udp); receivers spin with sched_yield"
        );
        rows.push(Row {
            figure: figure.clone(),
            value,
            baseline_name: format!(
                "UDP loopback, {} B datagram, {n} {}",
                std::mem::size_of::<VehicleState>(),
                plural("receiver", "receivers")
            ),
            baseline: Value::dist(&udp),
            unit: "µs",
            note: received.clone(),
        });
        rows.push(Row {
            figure,
            value,
            baseline_name:
                "raw iceoryx2 send_copy, same service and payload, no event-history update".into(),
            baseline: Value::dist(&raw),
            unit: "µs",
            note: received,
        });
    }
    Ok(rows)
}
