//! The monitor process of the bus-latency scenario (`scomber-bench --monitor-child ...`): it
//! attaches (iceoryx2 `MonitorBus` or a UDP socket on 127.0.0.1), prints `ready <udp port>`,
//! receives until an end marker (stamp 0) or a deadline, then prints one line per message
//! received and `end`. It either spins, with `sched_yield` between empty polls (`iox`, `udp`),
//! or sleeps until a message is there (`iox-wait`: on the state's iceoryx2 wake-up, then
//! drains the subscriber; `udp-wait`: in a blocking `recv`), both transports alike.
//! A line is `<sequence> <latency ns> <since empty poll ns>`: the publish's sequence number,
//! the `CLOCK_MONOTONIC` receive time minus the publisher's stamp, and the receive time minus
//! the start of this loop's last poll that found nothing. A latency no longer than the latter
//! means no poll started after the publication came back empty: the message waited for the
//! monitor (off its CPU, or still receiving earlier messages), not for the transport.

use std::io::Write;
use std::net::UdpSocket;
use std::time::{Duration, Instant};

use scomber_daemon::bus::{Ipc, MonitorBus, monotonic_ns};

/// Transport of one run, and how the monitor waits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Transport {
    /// iceoryx2, spinning on the subscriber.
    Iox,
    /// UDP, spinning on a non-blocking socket.
    Udp,
    /// iceoryx2, asleep until the state's wake-up (`MonitorBus::wait_for_state`).
    IoxWait,
    /// UDP, asleep in a blocking `recv`.
    UdpWait,
}

/// Longest one wait of a sleeping monitor (it then looks at its deadline and waits again).
const WAIT: Duration = Duration::from_millis(100);

/// Longest a monitor child lives (it exits on its own if the bench died).
pub const CHILD_DEADLINE: Duration = Duration::from_secs(60);

/// Runs the child; returns an error text for stderr.
pub fn run(transport: Transport, prefix: &str, name: &str) -> Result<(), String> {
    let mut latencies: Vec<(u64, u64, u64)> = Vec::with_capacity(8192);
    let end = Instant::now() + CHILD_DEADLINE;
    // Start of the last poll that found nothing, ns.
    let mut last_empty = monotonic_ns();
    let out = std::io::stdout();
    let sleeps = matches!(transport, Transport::IoxWait | Transport::UdpWait);
    match transport {
        Transport::Iox | Transport::IoxWait => {
            let mut bus = MonitorBus::<Ipc>::open(prefix, name).map_err(|e| e.to_string())?;
            if sleeps {
                // Attaches the listener before the publisher starts.
                bus.wait_for_state(Duration::ZERO)
                    .map_err(|e| e.to_string())?;
            }
            writeln!(out.lock(), "ready 0").map_err(|e| e.to_string())?;
            'outer: while Instant::now() < end {
                if sleeps {
                    bus.wait_for_state(WAIT).map_err(|e| e.to_string())?;
                }
                let start = monotonic_ns();
                let states = bus.states().map_err(|e| e.to_string())?;
                let now = monotonic_ns();
                if states.is_empty() {
                    last_empty = start;
                    if !sleeps {
                        std::thread::yield_now();
                    }
                    continue;
                }
                for s in states {
                    if s.stamp_ns == 0 {
                        break 'outer;
                    }
                    let since_empty = now.saturating_sub(last_empty);
                    latencies.push((s.sequence, now.saturating_sub(s.stamp_ns), since_empty));
                }
            }
        }
        Transport::Udp | Transport::UdpWait => {
            let sock = UdpSocket::bind("127.0.0.1:0").map_err(|e| e.to_string())?;
            if sleeps {
                sock.set_read_timeout(Some(WAIT))
                    .map_err(|e| e.to_string())?;
            } else {
                sock.set_nonblocking(true).map_err(|e| e.to_string())?;
            }
            let port = sock.local_addr().map_err(|e| e.to_string())?.port();
            writeln!(out.lock(), "ready {port}").map_err(|e| e.to_string())?;
            let mut buf = [0u8; 2048];
            while Instant::now() < end {
                let start = monotonic_ns();
                let received = sock.recv(&mut buf);
                let now = monotonic_ns();
                match received {
                    Ok(n) if n >= 16 => {
                        let word = |k: usize| {
                            let mut w = [0u8; 8];
                            w.copy_from_slice(&buf[8 * k..8 * k + 8]);
                            u64::from_le_bytes(w)
                        };
                        let stamp = word(0);
                        if stamp == 0 {
                            break;
                        }
                        let since_empty = now.saturating_sub(last_empty);
                        latencies.push((word(1), now.saturating_sub(stamp), since_empty));
                    }
                    Ok(_) => {}
                    Err(e)
                        if matches!(
                            e.kind(),
                            std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                        ) =>
                    {
                        last_empty = start;
                        if !sleeps {
                            std::thread::yield_now()
                        }
                    }
                    Err(e) => return Err(e.to_string()),
                }
            }
        }
    }
    let mut lock = out.lock();
    for (seq, l, since_empty) in latencies {
        writeln!(lock, "{seq} {l} {since_empty}").map_err(|e| e.to_string())?;
    }
    writeln!(lock, "end").map_err(|e| e.to_string())?;
    Ok(())
}
