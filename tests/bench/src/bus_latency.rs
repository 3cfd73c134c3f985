//! Scenario 2: publish-to-receive latency of a `VehicleState` to monitor processes, with one
//! and with eight monitors attached, three ways in the same run:
//!
//! - the daemon's state path: `DaemonOutputs::publish_state`, as scomberd's control thread
//!   calls it (event-history update, then the loan of iceoryx2's `send_copy`, served from the
//!   thread's allocation pool: [`rt_alloc`]);
//! - raw iceoryx2: the same service (`STATE_QOS`) and payload, one `Publisher::send_copy` (no
//!   event-history update);
//! - UDP loopback datagrams of the same size.
//!
//! The three are measured under the same conditions: each publishes from a thread of its own
//! with onboard.toml's control-thread scheduling ([`PUBLISHER_RT`]: `SCHED_FIFO` 40, 1 ns
//! timer slack, as scomberd's control thread on the vehicle), at the same rate, to freshly
//! started monitor processes running the same loop (see [`super::monitor_child`]), with nothing
//! else of the bench running; and they take turns in [`ROUNDS`] rounds (the order rotated each
//! round), so a change of the machine's load during the scenario falls on all three alike.
//!
//! The publisher stamps each message with `CLOCK_MONOTONIC` just before the hand-over (one
//! stamp per publish, also for eight UDP receivers, as one iceoryx2 publish reaches them all)
//! and the publish's sequence number; the monitors subtract the stamp from their receive time.
//! Besides the distribution over every (publish, monitor) pair, the note gives the first
//! receiver of each publish (the transport and the publisher: with eight receivers, the others'
//! extra wait is their turn on a CPU) and how long the publishing call itself took.
//! Eight monitors are measured twice: spinning, and asleep until a message is there (iceoryx2:
//! the state's wake-up, `MonitorBus::wait_for_state`, which the daemon's path notifies and the
//! raw path then notifies too; UDP: a blocking `recv`).
//! `SCOMBER_BENCH_BUS_TRACE=<dir>` writes every sample to `<dir>/bus-<monitors>[-wait].csv`.

use std::collections::HashMap;
use std::io::{BufRead, BufReader};
use std::net::UdpSocket;
use std::path::Path;
use std::process::{ChildStdout, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use iceoryx2::service::port_factory::PortFactory as _;
use scomber_daemon::bus::daemon_side::DaemonOutputs;
use scomber_daemon::bus::services::STATE_QOS;
use scomber_daemon::bus::{Ipc, ServiceNames, VehicleState, monotonic_ns, node};
use scomber_daemon::service::realtime::RealtimeConfig;
use scomber_daemon::service::rt_alloc;
use scomber_daemon::time::sleep_until_ns;

use super::monitor_child::Transport;
use super::stats::summarize;
use super::table::{Row, Value};
use scomber_rig::procs::{ChildGuard, unique};

/// Interval between publishes, ns (500 Hz: ten times the daemon's state rate).
pub const PUBLISH_PERIOD_NS: u64 = 2_000_000;

/// Rounds of the three paths per monitor count (the messages are split between them).
pub const ROUNDS: usize = 3;

/// The publishing threads' scheduling: onboard.toml's control thread (`SCHED_FIFO` 40; the
/// 1 ns timer slack is always set) without its memory lock, which is process-wide.
pub const PUBLISHER_RT: RealtimeConfig = RealtimeConfig {
    fifo_priority: 40,
    cpu: None,
    lock_memory: false,
};

/// How a state reaches the monitors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Path3 {
    /// scomberd's outputs, published as its control thread does.
    Daemon,
    /// One `send_copy` on a plain publisher of the state service.
    Raw,
    /// UDP loopback datagrams.
    Udp,
}

const PATHS: [Path3; 3] = [Path3::Daemon, Path3::Raw, Path3::Udp];

/// What one monitor received, in arrival order.
type Received = Vec<Sample>;

/// One message at one monitor.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sample {
    /// The publish's sequence number (with the round in the upper 32 bits once added to
    /// [`Samples`]).
    seq: u64,
    /// Publisher's stamp → the monitor's receive, µs.
    latency_us: f64,
    /// Start of the monitor's last poll that found nothing → this receive, µs.
    since_empty_poll_us: f64,
}

/// One path's samples over all rounds.
#[derive(Debug, Default)]
struct Samples {
    /// Per monitor of each round.
    received: Vec<Received>,
    /// Stamp → the publishing call's return, µs, per publish.
    publish_us: Vec<f64>,
    /// The fewest messages one monitor of a round received, over the rounds.
    min_per_monitor: Option<usize>,
    /// Rounds added, so sequences of different rounds stay apart in [`Self::first_receiver`].
    rounds: u64,
}

impl Samples {
    fn add(&mut self, received: Vec<Received>, publish_us: Vec<f64>) {
        let fewest = received.iter().map(Vec::len).min().unwrap_or(0);
        self.min_per_monitor = Some(self.min_per_monitor.map_or(fewest, |m| m.min(fewest)));
        let round = self.rounds << 32;
        self.received.extend(received.into_iter().map(|r| {
            r.into_iter()
                .map(|s| Sample {
                    seq: round | s.seq,
                    ..s
                })
                .collect()
        }));
        self.publish_us.extend(publish_us);
        self.rounds += 1;
    }

    fn all(&self) -> Vec<f64> {
        self.received
            .iter()
            .flatten()
            .map(|s| s.latency_us)
            .collect()
    }

    /// Of the samples at or above the p99 latency, the share (%) that waited for their monitor
    /// rather than for the transport: no poll started after the publication came back empty
    /// (the monitor was off its CPU, or still receiving earlier messages).
    fn tail_waiting_for_monitor(&self) -> Option<f64> {
        let p99 = summarize(&self.all())?.p99;
        let tail: Vec<&Sample> = self
            .received
            .iter()
            .flatten()
            .filter(|s| s.latency_us >= p99)
            .collect();
        let off = tail
            .iter()
            .filter(|s| s.latency_us <= s.since_empty_poll_us)
            .count();
        Some(100.0 * off as f64 / tail.len().max(1) as f64)
    }

    /// Per publish, the latency of the monitor that received it first.
    fn first_receiver(&self) -> Vec<f64> {
        let mut first: HashMap<u64, f64> = HashMap::new();
        for s in self.received.iter().flatten() {
            let f = first.entry(s.seq).or_insert(s.latency_us);
            *f = f.min(s.latency_us);
        }
        first.into_values().collect()
    }
}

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
        Transport::IoxWait => "iox-wait",
        Transport::UdpWait => "udp-wait",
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

fn spawn_monitors(transport: Transport, prefix: &str, n: usize) -> Result<Vec<Monitor>, String> {
    (0..n)
        .map(|k| spawn_monitor(transport, prefix, k))
        .collect()
}

fn collect(monitors: Vec<Monitor>) -> Result<Vec<Received>, String> {
    let mut all = Vec::new();
    for mut m in monitors {
        let mut received = Vec::new();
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
            let mut words = t.split(' ').map(str::parse::<u64>);
            if let (Some(Ok(seq)), Some(Ok(ns)), Some(Ok(empty_ns))) =
                (words.next(), words.next(), words.next())
            {
                received.push(Sample {
                    seq,
                    latency_us: ns as f64 * 1e-3,
                    since_empty_poll_us: empty_ns as f64 * 1e-3,
                });
            }
        }
        all.push(received);
        if let Some(mut c) = m.guard.into_child() {
            let _ = c.wait();
        }
    }
    Ok(all)
}

/// Publishes `messages` stamped messages at [`PUBLISH_PERIOD_NS`] with `publish(stamp_ns,
/// sequence)`, then five end markers (`publish(0, 0)`); returns each publish's stamp → return
/// time, µs.
fn publish_stamped(
    messages: usize,
    mut publish: impl FnMut(u64, u64) -> Result<(), String>,
) -> Result<Vec<f64>, String> {
    let mut took = Vec::with_capacity(messages);
    let mut deadline = monotonic_ns();
    for k in 1..=messages {
        deadline += PUBLISH_PERIOD_NS;
        sleep_until_ns(deadline);
        let stamp = monotonic_ns();
        publish(stamp, k as u64)?;
        took.push(monotonic_ns().saturating_sub(stamp) as f64 * 1e-3);
    }
    for _ in 0..5 {
        std::thread::sleep(Duration::from_millis(20));
        publish(0, 0)?;
    }
    Ok(took)
}

/// The iceoryx2 publisher's thread: opens the state service and the publishing side, says so
/// on `opened`, waits for `n_monitors` subscribers, publishes. The daemon's path notifies the
/// state's wake-up itself; the raw path notifies it after its `send_copy` when the monitors
/// `sleep`.
fn iox_publisher(
    path: Path3,
    prefix: &str,
    n_monitors: usize,
    sleep: bool,
    messages: usize,
    opened: &mpsc::Sender<()>,
) -> Result<Vec<f64>, String> {
    PUBLISHER_RT.apply_to_current_thread();
    let names = ServiceNames::new(prefix).map_err(|e| e.to_string())?;
    // The service handle is opened in both cases (it counts the attached monitors); the state
    // service takes one publisher: the raw one or the daemon's.
    let raw_node = node::create_node::<Ipc>("bench-raw-publisher").map_err(|e| e.to_string())?;
    let service = node::open_pubsub::<Ipc, VehicleState>(&raw_node, &names.state, &STATE_QOS)
        .map_err(|e| e.to_string())?;
    let (raw, mut daemon) = if path == Path3::Raw {
        let raw = node::publisher(&service, &names.state).map_err(|e| e.to_string())?;
        let wakeup = if sleep {
            let events =
                node::open_event::<Ipc>(&raw_node, &names.state).map_err(|e| e.to_string())?;
            let notifier = node::notifier(&events, &names.state).map_err(|e| e.to_string())?;
            Some((notifier, events))
        } else {
            None
        };
        (Some((raw, wakeup)), None)
    } else {
        let daemon =
            DaemonOutputs::<Ipc>::open(prefix, "bench-publisher").map_err(|e| e.to_string())?;
        (None, Some(daemon))
    };
    let _ = opened.send(());
    let end = Instant::now() + Duration::from_secs(10);
    while service.dynamic_config().number_of_subscribers() < n_monitors {
        if Instant::now() > end {
            return Err("monitors did not attach to the state service".into());
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    // Both paths publish with this thread's pool serving its small allocations, as
    // scomberd's control thread does.
    rt_alloc::serve_this_thread();
    let took = publish_stamped(messages, |stamp_ns, sequence| {
        // The daemon's path numbers states itself, from 1 as here.
        let state = VehicleState {
            stamp_ns,
            sequence,
            ..VehicleState::default()
        };
        if let Some(d) = daemon.as_mut() {
            d.publish_state(&state).map_err(|e| e.to_string())?;
        }
        if let Some((r, wakeup)) = &raw {
            r.send_copy(state).map_err(|e| format!("{e:?}"))?;
            if let Some((notifier, _)) = wakeup {
                notifier.notify().map_err(|e| format!("{e:?}"))?;
            }
        }
        Ok(())
    });
    rt_alloc::stop_serving_this_thread();
    took
}

fn run_iox(
    path: Path3,
    n_monitors: usize,
    sleep: bool,
    messages: usize,
) -> Result<(Vec<Received>, Vec<f64>), String> {
    let prefix = format!("scomber-bench-{}-bus-{}", std::process::id(), unique());
    let (opened_tx, opened) = mpsc::channel();
    let publisher = {
        let prefix = prefix.clone();
        std::thread::Builder::new()
            .name("bench-bus-publisher".into())
            .spawn(move || iox_publisher(path, &prefix, n_monitors, sleep, messages, &opened_tx))
            .map_err(|e| e.to_string())?
    };
    let monitors = opened
        .recv()
        .map_err(|_| "the publisher thread ended before opening the service".to_string())
        .and_then(|()| {
            let t = if sleep {
                Transport::IoxWait
            } else {
                Transport::Iox
            };
            spawn_monitors(t, &prefix, n_monitors)
        });
    let took = publisher
        .join()
        .map_err(|_| "the publisher thread panicked".to_string())?;
    match (took, monitors) {
        (Ok(took), Ok(monitors)) => Ok((collect(monitors)?, took)),
        (Err(e), Ok(_)) | (Ok(_), Err(e)) => Err(e),
        (Err(publisher), Err(monitors)) => Err(format!("{monitors}; publisher: {publisher}")),
    }
}

fn run_udp(
    n_monitors: usize,
    sleep: bool,
    messages: usize,
) -> Result<(Vec<Received>, Vec<f64>), String> {
    let t = if sleep {
        Transport::UdpWait
    } else {
        Transport::Udp
    };
    let monitors = spawn_monitors(t, "unused", n_monitors)?;
    let ports: Vec<u16> = monitors.iter().map(|m| m.port).collect();
    let took = std::thread::Builder::new()
        .name("bench-udp-sender".into())
        .spawn(move || {
            PUBLISHER_RT.apply_to_current_thread();
            let sock = UdpSocket::bind("127.0.0.1:0").map_err(|e| e.to_string())?;
            let mut payload = vec![0u8; std::mem::size_of::<VehicleState>()];
            publish_stamped(messages, |stamp_ns, sequence| {
                payload[..8].copy_from_slice(&stamp_ns.to_le_bytes());
                payload[8..16].copy_from_slice(&sequence.to_le_bytes());
                for &p in &ports {
                    let sent = sock.send_to(&payload, ("127.0.0.1", p));
                    // The end markers are best-effort (a monitor may be gone already).
                    if stamp_ns != 0 {
                        sent.map_err(|e| e.to_string())?;
                    }
                }
                Ok(())
            })
        })
        .map_err(|e| e.to_string())?
        .join()
        .map_err(|_| "the UDP sender thread panicked".to_string())??;
    Ok((collect(monitors)?, took))
}

/// "p50 / p99 µs" of `v`.
fn p50_p99(v: &[f64]) -> String {
    summarize(v).map_or_else(
        || "n/a".to_string(),
        |s| format!("{:.1} / {:.0}", s.p50, s.p99),
    )
}

/// Rows: one monitor and eight spinning, eight asleep until a message is there; the daemon's
/// state path against UDP, and against raw iceoryx2.
pub fn run(_scomberd: &Path, messages: usize) -> Result<Vec<Row>, String> {
    let mut rows = Vec::new();
    let per_round = messages.div_ceil(ROUNDS).max(1);
    for (n, sleep) in [(1usize, false), (8, false), (8, true)] {
        let mut samples: [Samples; 3] = Default::default();
        for round in 0..ROUNDS {
            for k in 0..PATHS.len() {
                let i = (k + round) % PATHS.len();
                let (received, took) = match PATHS[i] {
                    Path3::Udp => run_udp(n, sleep, per_round)?,
                    path => run_iox(path, n, sleep, per_round)?,
                };
                samples[i].add(received, took);
            }
        }
        let [daemon, raw, udp] = &samples;
        let tag = format!("{n}{}", if sleep { "-wait" } else { "" });
        trace(&tag, &[("daemon", daemon), ("raw", raw), ("udp", udp)]);
        let plural = |one: &str, many: &str| {
            if n > 1 {
                many.to_string()
            } else {
                one.to_string()
            }
        };
        let figure = format!(
            "VehicleState publish → receive, daemon's state path (DaemonOutputs::publish_state on the publishing thread), {n} monitor {}{}",
            plural("process", "processes"),
            if sleep {
                " asleep until the state's iceoryx2 wake-up"
            } else {
                ""
            }
        );
        let value = Value::dist(&daemon.all());
        let each = |f: &dyn Fn(&Samples) -> String| {
            format!("{} (daemon), {} (raw), {} (udp)", f(daemon), f(raw), f(udp))
        };
        let fewest = |s: &Samples| format!("≥ {}", s.min_per_monitor.unwrap_or(0));
        let mut note = format!(
            "{} msgs at 500 Hz in {ROUNDS} rounds of the three; received per monitor {}; publisher thread SCHED_FIFO 40 (onboard.toml's control thread), receivers normal scheduler, {}; publish call p50 / p99 {} µs",
            per_round * ROUNDS,
            each(&fewest),
            if sleep {
                "asleep (iceoryx2: MonitorBus::wait_for_state, then drain; UDP: blocking recv)"
            } else {
                "spinning with sched_yield"
            },
            each(&|s| p50_p99(&s.publish_us)),
        );
        if n > 1 {
            note.push_str(&format!(
                "; first receiver of each publish p50 / p99 {} µs",
                each(&|s| p50_p99(&s.first_receiver()))
            ));
        }
        if !sleep {
            note.push_str(&format!(
                "; samples at or above p99 that no empty poll after their publication missed (they waited for their monitor's CPU, not the transport) {}",
                each(&|s| s
                    .tail_waiting_for_monitor()
                    .map_or_else(|| "n/a".into(), |p| format!("{p:.0} %")))
            ));
        }
        rows.push(Row {
            figure: figure.clone(),
            value,
            baseline_name: format!(
                "UDP loopback, {} B datagram, {n} {}",
                std::mem::size_of::<VehicleState>(),
                plural("receiver", "receivers")
            ),
            baseline: Value::dist(&udp.all()),
            unit: "µs",
            note: note.clone(),
        });
        rows.push(Row {
            figure,
            value,
            baseline_name: format!(
                "raw iceoryx2 send_copy{}, same service and payload, no event-history update",
                if sleep { " + Notifier::notify" } else { "" }
            ),
            baseline: Value::dist(&raw.all()),
            unit: "µs",
            note,
        });
    }
    Ok(rows)
}

/// Writes every sample to `$SCOMBER_BENCH_BUS_TRACE/bus-<tag>.csv` (path, monitor, round,
/// sequence, latency µs, µs since the start of the monitor's last empty poll) when that
/// variable names a directory.
fn trace(tag: &str, paths: &[(&str, &Samples)]) {
    let Some(dir) = std::env::var_os("SCOMBER_BENCH_BUS_TRACE") else {
        return;
    };
    let mut text = String::from("path,monitor,round,sequence,latency_us,since_empty_poll_us\n");
    for (path, s) in paths {
        for (m, received) in s.received.iter().enumerate() {
            for x in received {
                let (round, seq) = (x.seq >> 32, x.seq & 0xffff_ffff);
                let (l, e) = (x.latency_us, x.since_empty_poll_us);
                text.push_str(&format!("{path},{m},{round},{seq},{l:.3},{e:.3}\n"));
            }
        }
    }
    let file = Path::new(&dir).join(format!("bus-{tag}.csv"));
    if let Err(e) = std::fs::write(&file, text) {
        eprintln!("scomber-bench: cannot write {}: {e}", file.display());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(seq: u64, latency_us: f64, since_empty_poll_us: f64) -> Sample {
        Sample {
            seq,
            latency_us,
            since_empty_poll_us,
        }
    }

    #[test]
    fn the_first_receiver_is_taken_per_publish_and_round() {
        let mut s = Samples::default();
        // Round 0: publish 1 reaches monitor a after 5 µs, b after 3 µs; publish 2 only a.
        s.add(
            vec![
                vec![sample(1, 5.0, 1.0), sample(2, 9.0, 1.0)],
                vec![sample(1, 3.0, 1.0)],
            ],
            vec![1.0, 2.0],
        );
        // Round 1 numbers its publishes from 1 again: they are other publishes.
        s.add(vec![vec![sample(1, 7.0, 1.0)], vec![]], vec![4.0]);
        let mut first = s.first_receiver();
        first.sort_by(f64::total_cmp);
        assert_eq!(first, vec![3.0, 7.0, 9.0]);
        assert_eq!(s.all().len(), 4);
        assert_eq!(s.publish_us, vec![1.0, 2.0, 4.0]);
        assert_eq!(s.min_per_monitor, Some(0));
    }

    #[test]
    fn a_tail_sample_waited_for_its_monitor_only_when_no_empty_poll_came_after_it() {
        let mut s = Samples::default();
        // 99 fast samples and two slow ones: one arrived during a 500 µs gap without an empty
        // poll, the other was late although the monitor found nothing 2 µs before.
        let mut r: Vec<Sample> = (1..=99).map(|k| sample(k, 10.0, 1.0)).collect();
        r.push(sample(100, 400.0, 500.0));
        r.push(sample(101, 300.0, 2.0));
        s.add(vec![r], vec![]);
        // p99 of 101 samples (nearest rank 99 of 0..=100) is 300: both slow samples are tail.
        assert_eq!(s.tail_waiting_for_monitor(), Some(50.0));
        assert_eq!(Samples::default().tail_waiting_for_monitor(), None);
    }
}
