//! The monitor process of the bus-latency scenario (`scomber-bench --monitor-child ...`): it
//! attaches (iceoryx2 `MonitorBus` or a UDP socket on 127.0.0.1), prints `ready <udp port>`,
//! receives until an end marker (stamp 0) or a deadline, spinning with `sched_yield` between
//! empty polls (both transports alike), then prints one latency per line (ns,
//! `CLOCK_MONOTONIC` receive time minus the publisher's stamp) and `end`.

use std::io::Write;
use std::net::UdpSocket;
use std::time::{Duration, Instant};

use scomber_daemon::bus::{Ipc, MonitorBus, monotonic_ns};

/// Transport of one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Transport {
    Iox,
    Udp,
}

/// Longest a monitor child lives (it exits on its own if the bench died).
pub const CHILD_DEADLINE: Duration = Duration::from_secs(60);

/// Runs the child; returns an error text for stderr.
pub fn run(transport: Transport, prefix: &str, name: &str) -> Result<(), String> {
    let mut latencies: Vec<u64> = Vec::with_capacity(8192);
    let end = Instant::now() + CHILD_DEADLINE;
    let out = std::io::stdout();
    match transport {
        Transport::Iox => {
            let mut bus = MonitorBus::<Ipc>::open(prefix, name).map_err(|e| e.to_string())?;
            writeln!(out.lock(), "ready 0").map_err(|e| e.to_string())?;
            'outer: while Instant::now() < end {
                let states = bus.states().map_err(|e| e.to_string())?;
                let now = monotonic_ns();
                if states.is_empty() {
                    std::thread::yield_now();
                    continue;
                }
                for s in states {
                    if s.stamp_ns == 0 {
                        break 'outer;
                    }
                    latencies.push(now.saturating_sub(s.stamp_ns));
                }
            }
        }
        Transport::Udp => {
            let sock = UdpSocket::bind("127.0.0.1:0").map_err(|e| e.to_string())?;
            sock.set_nonblocking(true).map_err(|e| e.to_string())?;
            let port = sock.local_addr().map_err(|e| e.to_string())?.port();
            writeln!(out.lock(), "ready {port}").map_err(|e| e.to_string())?;
            let mut buf = [0u8; 2048];
            while Instant::now() < end {
                match sock.recv(&mut buf) {
                    Ok(n) if n >= 8 => {
                        let now = monotonic_ns();
                        let mut stamp = [0u8; 8];
                        stamp.copy_from_slice(&buf[..8]);
                        let stamp = u64::from_le_bytes(stamp);
                        if stamp == 0 {
                            break;
                        }
                        latencies.push(now.saturating_sub(stamp));
                    }
                    Ok(_) => {}
                    Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                        std::thread::yield_now()
                    }
                    Err(e) => return Err(e.to_string()),
                }
            }
        }
    }
    let mut lock = out.lock();
    for l in latencies {
        writeln!(lock, "{l}").map_err(|e| e.to_string())?;
    }
    writeln!(lock, "end").map_err(|e| e.to_string())?;
    Ok(())
}
