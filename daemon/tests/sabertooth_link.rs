//! The link over a real pseudo-terminal, with the emulated driver on the other end.
//!
//! The link opens a symlink path (as a `/dev/serial/by-id/..` path would be), which the tests
//! re-point to a new pty to make the line vanish and come back. Waits are bounded polls with
//! generous limits; nothing here asserts on how long something took.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use scomber_daemon::sabertooth::link::LinkError;
use scomber_daemon::sabertooth::{
    Channel, Decoder, DriverConfig, EmulatedDriver, Frame, LegacyCommand, LinkConfig, LinkHandle,
    LinkStatus, MotorDuties, Protocol, SetKind, Target,
};
use scomber_daemon::vocabulary::LinkState;
use serialport::{SerialPort, TTYPort};

/// The driver's end of a pty: a thread feeding the emulated driver.
struct PtyDriver {
    driver: Arc<Mutex<EmulatedDriver>>,
    received: Arc<Mutex<Vec<u8>>>,
    cut: Arc<AtomicBool>,
    /// Read like a slow line (12 bytes per 10 ms: a 9600-baud line with some margin).
    slow: Arc<AtomicBool>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    slave_name: String,
    t0: Instant,
    _slave: TTYPort,
}

impl PtyDriver {
    fn start() -> PtyDriver {
        Self::start_with(DriverConfig {
            ramp: 10,
            ..DriverConfig::default()
        })
    }

    fn start_with(driver_cfg: DriverConfig) -> PtyDriver {
        let (mut master, slave) = match TTYPort::pair() {
            Ok(p) => p,
            Err(e) => panic!("no pty pair: {e}"),
        };
        let slave_name = slave.name().unwrap_or_default();
        assert!(!slave_name.is_empty());
        master.set_timeout(Duration::from_millis(2)).ok();
        let mut emulated = EmulatedDriver::new(driver_cfg);
        emulated.set_telemetry(24.5, [3.0, 1.0], [33.0, 34.0]);
        let driver = Arc::new(Mutex::new(emulated));
        let received = Arc::new(Mutex::new(Vec::new()));
        let cut = Arc::new(AtomicBool::new(false));
        let stop = Arc::new(AtomicBool::new(false));
        let slow = Arc::new(AtomicBool::new(false));
        let (d, r, c, s) = (driver.clone(), received.clone(), cut.clone(), stop.clone());
        let sl = slow.clone();
        let t0 = Instant::now();
        let thread = std::thread::spawn(move || {
            let mut buf = [0u8; 512];
            while !s.load(Ordering::Relaxed) {
                let len = if sl.load(Ordering::Relaxed) {
                    std::thread::sleep(Duration::from_millis(10));
                    12
                } else {
                    buf.len()
                };
                let n = match master.read(&mut buf[..len]) {
                    Ok(n) => n,
                    Err(e) if e.kind() == std::io::ErrorKind::TimedOut => 0,
                    Err(_) => {
                        std::thread::sleep(Duration::from_millis(2));
                        0
                    }
                };
                let now_s = t0.elapsed().as_secs_f64();
                let mut drv = d.lock().unwrap_or_else(|p| p.into_inner());
                if n > 0 && !c.load(Ordering::Relaxed) {
                    r.lock()
                        .unwrap_or_else(|p| p.into_inner())
                        .extend_from_slice(&buf[..n]);
                    let reply = drv.receive(&buf[..n], now_s);
                    if !reply.is_empty() {
                        let _ = master.write_all(&reply);
                    }
                }
                drv.tick(now_s);
            }
        });
        PtyDriver {
            driver,
            received,
            cut,
            slow,
            stop,
            thread: Some(thread),
            slave_name,
            t0,
            _slave: slave,
        }
    }

    fn with<T>(&self, f: impl FnOnce(&EmulatedDriver) -> T) -> T {
        f(&self.driver.lock().unwrap_or_else(|p| p.into_inner()))
    }

    /// Output duty of a channel now (driver time).
    fn duty(&self, channel: Channel) -> f64 {
        let now_s = self.t0.elapsed().as_secs_f64();
        self.with(|d| d.duty(channel, now_s))
    }

    /// Frames the driver received so far.
    fn frames(&self) -> Vec<Frame> {
        let mut d = Decoder::new();
        d.push(&self.received.lock().unwrap_or_else(|p| p.into_inner()));
        std::iter::from_fn(|| d.next()).flatten().collect()
    }
}

impl Drop for PtyDriver {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

fn link_path() -> PathBuf {
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    std::env::temp_dir().join(format!("scomber-sabertooth-{}-{n}", std::process::id()))
}

/// Point `link` at `target` atomically.
fn point(link: &Path, target: &str) {
    let tmp = link.with_extension("new");
    let _ = std::fs::remove_file(&tmp);
    if let Err(e) = std::os::unix::fs::symlink(target, &tmp) {
        panic!("symlink: {e}");
    }
    if let Err(e) = std::fs::rename(&tmp, link) {
        panic!("rename: {e}");
    }
}

fn config(path: &Path, protocol: Protocol) -> LinkConfig {
    LinkConfig {
        device_path: path.to_path_buf(),
        baud: 115_200,
        protocol,
        serial_timeout_ms: 300,
        keepalive_interval_ms: 50,
        telemetry_interval_ms: 50,
        reply_timeout_ms: 150,
        command_staleness_ms: 250,
        reconnect_backoff_min_ms: 20,
        reconnect_backoff_max_ms: 200,
        ..LinkConfig::default()
    }
}

fn wait_until(what: &str, mut cond: impl FnMut() -> bool) {
    let until = Instant::now() + Duration::from_secs(10);
    while Instant::now() < until {
        if cond() {
            return;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    panic!("gave up waiting for: {what}");
}

/// Hands duties to the link from a plain std thread every 20 ms, as the control loop does.
struct Commander {
    stop: Arc<AtomicBool>,
    duties: Arc<Mutex<MotorDuties>>,
    thread: Option<JoinHandle<()>>,
}

impl Commander {
    fn start(link: &LinkHandle, duties: MotorDuties) -> Commander {
        let sender = link.duty_sender();
        let stop = Arc::new(AtomicBool::new(false));
        let shared = Arc::new(Mutex::new(duties));
        let (s, d) = (stop.clone(), shared.clone());
        let thread = std::thread::spawn(move || {
            while !s.load(Ordering::Relaxed) {
                sender.set_duties(*d.lock().unwrap_or_else(|p| p.into_inner()));
                std::thread::sleep(Duration::from_millis(20));
            }
        });
        Commander {
            stop,
            duties: shared,
            thread: Some(thread),
        }
    }

    fn set(&self, duties: MotorDuties) {
        *self.duties.lock().unwrap_or_else(|p| p.into_inner()) = duties;
    }

    fn stop(mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn status(link: &LinkHandle) -> LinkStatus {
    link.status().borrow().clone()
}

fn close(a: f64, b: f64) -> bool {
    // Legacy speeds have 1/127 resolution.
    (a - b).abs() < 0.006
}

fn last_motor_values(frames: &[Frame]) -> [Option<f64>; 2] {
    let mut last = [None, None];
    for f in frames {
        match f {
            Frame::Set { command, .. }
                if command.kind == SetKind::Value && command.target == Target::Motor =>
            {
                if let Some(i) = command.channel.index() {
                    last[i] = Some(f64::from(command.value));
                }
            }
            Frame::Legacy {
                command: LegacyCommand::MotorForward { motor, speed },
                ..
            }
            | Frame::Legacy {
                command: LegacyCommand::MotorBackward { motor, speed },
                ..
            } => {
                if let Some(i) = motor.index() {
                    last[i] = Some(f64::from(*speed));
                }
            }
            _ => {}
        }
    }
    last
}

#[tokio::test]
async fn normal_traffic_then_shutdown_writes_stop() {
    for protocol in [Protocol::Packet, Protocol::PacketCrc, Protocol::Legacy] {
        let pty = PtyDriver::start();
        let path = link_path();
        point(&path, &pty.slave_name);
        let link = match LinkHandle::spawn(config(&path, protocol)) {
            Ok(l) => l,
            Err(e) => panic!("{e}"),
        };
        let cmd = Commander::start(
            &link,
            MotorDuties {
                channel_1: 0.5,
                channel_2: -0.25,
            },
        );
        wait_until("driver follows the duties", || {
            close(pty.duty(Channel::One), 0.5) && close(pty.duty(Channel::Two), -0.25)
        });
        assert_eq!(
            pty.with(|d| d.serial_timeout_s()),
            Some(0.3),
            "{protocol:?}: timeout set on connect"
        );
        let st = status(&link);
        assert!(st.frames_sent > 0);
        if protocol == Protocol::Legacy {
            assert_eq!(st.state, LinkState::UpUnverified, "legacy cannot verify");
            assert_eq!(st.battery_v, None, "legacy has no read-back");
        } else {
            wait_until("telemetry read back", || {
                let s = status(&link);
                s.battery_v == Some(24.5) && s.temperature_c == [Some(33.0), Some(34.0)]
            });
            assert_eq!(status(&link).state, LinkState::Up);
        }
        cmd.stop();
        let result = link.shutdown().await;
        assert!(result.is_ok(), "{protocol:?}: {result:?}");
        // Stop was written and flushed before shutdown returned: it is on the pty already.
        wait_until("driver saw stop", || {
            last_motor_values(&pty.frames()) == [Some(0.0), Some(0.0)]
        });
        wait_until("driver stopped", || {
            pty.duty(Channel::One) == 0.0 && pty.duty(Channel::Two) == 0.0
        });
        let _ = std::fs::remove_file(&path);
    }
}

#[tokio::test]
async fn a_cut_line_times_the_driver_out_and_the_link_recovers() {
    let pty = PtyDriver::start();
    let path = link_path();
    point(&path, &pty.slave_name);
    let link = match LinkHandle::spawn(config(&path, Protocol::Packet)) {
        Ok(l) => l,
        Err(e) => panic!("{e}"),
    };
    let cmd = Commander::start(
        &link,
        MotorDuties {
            channel_1: 0.8,
            channel_2: 0.0,
        },
    );
    wait_until("running", || close(pty.duty(Channel::One), 0.8));
    // The wire is cut: the driver hears nothing, its serial timeout stops the motors; the
    // link sees its Gets unanswered.
    pty.cut.store(true, Ordering::Relaxed);
    wait_until("serial timeout on the driver", || {
        pty.with(|d| d.is_timed_out())
    });
    assert_eq!(pty.with(|d| d.stats().serial_timeouts), 1);
    wait_until("reply timeout seen by the link", || {
        status(&link).reply_timeouts >= 1
    });
    // Reconnected: the next valid command restarts the motors.
    pty.cut.store(false, Ordering::Relaxed);
    wait_until("motors restarted", || {
        !pty.with(|d| d.is_timed_out()) && close(pty.duty(Channel::One), 0.8)
    });
    wait_until("link up again", || {
        let s = status(&link);
        s.state == LinkState::Up && s.reconnects >= 1
    });
    cmd.stop();
    assert!(link.shutdown().await.is_ok());
    let _ = std::fs::remove_file(&path);
}

#[tokio::test]
async fn the_line_vanishes_and_comes_back() {
    let first = PtyDriver::start();
    let path = link_path();
    point(&path, &first.slave_name);
    let link = match LinkHandle::spawn(config(&path, Protocol::PacketCrc)) {
        Ok(l) => l,
        Err(e) => panic!("{e}"),
    };
    let cmd = Commander::start(
        &link,
        MotorDuties {
            channel_1: -0.4,
            channel_2: 0.3,
        },
    );
    wait_until("running on the first pty", || {
        close(first.duty(Channel::Two), 0.3)
    });
    // The device disappears (both pty ends closed, path dangling).
    let _ = std::fs::remove_file(&path);
    drop(first);
    wait_until("link down", || status(&link).state == LinkState::Down);
    assert!(status(&link).last_error.is_some());
    // A new device appears under the same path.
    let second = PtyDriver::start();
    point(&path, &second.slave_name);
    cmd.set(MotorDuties {
        channel_1: 0.6,
        channel_2: -0.6,
    });
    wait_until("running on the second pty", || {
        close(second.duty(Channel::One), 0.6) && close(second.duty(Channel::Two), -0.6)
    });
    assert_eq!(
        second.with(|d| d.serial_timeout_s()),
        Some(0.3),
        "timeout set again on reconnect"
    );
    let st = status(&link);
    assert_eq!(st.state, LinkState::Up);
    assert!(st.reconnects >= 1);
    cmd.stop();
    assert!(link.shutdown().await.is_ok());
    wait_until("stop on the second pty", || {
        last_motor_values(&second.frames()) == [Some(0.0), Some(0.0)]
    });
    let _ = std::fs::remove_file(&path);
}

#[tokio::test]
async fn stale_commands_are_not_sent() {
    let pty = PtyDriver::start();
    let path = link_path();
    point(&path, &pty.slave_name);
    let link = match LinkHandle::spawn(config(&path, Protocol::Packet)) {
        Ok(l) => l,
        Err(e) => panic!("{e}"),
    };
    // One command, then silence: after the staleness the link sends stop itself and keeps
    // the driver alive (no serial timeout), so the stop comes from the link, not the driver.
    link.set_duties(MotorDuties {
        channel_1: 1.0,
        channel_2: 1.0,
    });
    wait_until("stop after staleness", || {
        last_motor_values(&pty.frames()) == [Some(0.0), Some(0.0)]
            && pty
                .frames()
                .iter()
                .any(|f| matches!(f, Frame::Set { command, .. } if command.value == 2047))
    });
    wait_until("driver stopped", || pty.duty(Channel::One) == 0.0);
    assert!(!pty.with(|d| d.is_timed_out()));
    // NaN: stop and an error in the status.
    link.set_duties(MotorDuties {
        channel_1: f64::NAN,
        channel_2: 0.2,
    });
    wait_until("duty error reported", || status(&link).duty_errors == 1);
    assert!(
        status(&link)
            .last_error
            .is_some_and(|e| e.contains("not finite"))
    );
    assert!(link.shutdown().await.is_ok());
    let _ = std::fs::remove_file(&path);
}

#[tokio::test]
async fn steady_duties_handed_over_without_wake_ups_never_go_stale() {
    for protocol in [Protocol::Packet, Protocol::Legacy] {
        let pty = PtyDriver::start();
        let path = link_path();
        point(&path, &pty.slave_name);
        let mut cfg = config(&path, protocol);
        // The link thread's own timers longer than the staleness: only the staleness deadline
        // itself wakes it to take the refreshed timestamp (the sender does not: unchanged).
        cfg.keepalive_interval_ms = 200;
        cfg.telemetry_interval_ms = 1000;
        cfg.command_staleness_ms = 100;
        let link = match LinkHandle::spawn(cfg) {
            Ok(l) => l,
            Err(e) => panic!("{protocol:?}: {e}"),
        };
        let cmd = Commander::start(
            &link,
            MotorDuties {
                channel_1: 0.5,
                channel_2: 0.5,
            },
        );
        wait_until("driver follows the duties", || {
            close(pty.duty(Channel::One), 0.5)
        });
        let running = pty.frames().len();
        // Ten staleness periods of the same duties: never a stop.
        std::thread::sleep(Duration::from_millis(1000));
        let frames = pty.frames();
        assert!(
            last_motor_values(&frames[running..])
                .iter()
                .all(|v| v.is_none_or(|v| v != 0.0)),
            "{protocol:?}: a stop went out while the duties were handed over"
        );
        assert!(close(pty.duty(Channel::One), 0.5), "{protocol:?}");
        // The sender falls silent: the command goes stale and the link sends stop.
        cmd.stop();
        wait_until("stop after the sender fell silent", || {
            last_motor_values(&pty.frames()) == [Some(0.0), Some(0.0)]
        });
        assert!(link.shutdown().await.is_ok());
        let _ = std::fs::remove_file(&path);
    }
}

#[tokio::test]
async fn shutdown_with_no_device_reports_that_stop_was_not_written() {
    let path = link_path();
    let link = match LinkHandle::spawn(config(&path, Protocol::Packet)) {
        Ok(l) => l,
        Err(e) => panic!("{e}"),
    };
    wait_until("connecting", || status(&link).last_error.is_some());
    assert_eq!(status(&link).state, LinkState::Connecting);
    let r = link.shutdown().await;
    assert!(matches!(r, Err(LinkError::StopNotWritten(_))), "{r:?}");
}

#[test]
fn invalid_config_is_refused_before_anything_starts() {
    let cfg = LinkConfig {
        address: 140,
        ..config(Path::new("/dev/null"), Protocol::Packet)
    };
    match LinkHandle::spawn(cfg) {
        Err(LinkError::Config(e)) => assert_eq!(e.key, "address"),
        Err(e) => panic!("wrong error {e}"),
        Ok(_) => panic!("accepted"),
    }
}

#[test]
fn handles_can_be_shared_with_the_control_thread() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<LinkHandle>();
    send_sync::<scomber_daemon::sabertooth::link::DutySender>();
}

#[test]
fn dropping_the_handle_still_stops_the_motors() {
    let pty = PtyDriver::start();
    let path = link_path();
    point(&path, &pty.slave_name);
    let link = match LinkHandle::spawn(config(&path, Protocol::Legacy)) {
        Ok(l) => l,
        Err(e) => panic!("{e}"),
    };
    let cmd = Commander::start(
        &link,
        MotorDuties {
            channel_1: 0.9,
            channel_2: 0.9,
        },
    );
    wait_until("running", || close(pty.duty(Channel::One), 0.9));
    cmd.stop();
    let mut status = link.status();
    drop(link);
    wait_until("link shut down", || {
        status.borrow_and_update().state == LinkState::ShutDown
    });
    wait_until("driver saw stop", || {
        last_motor_values(&pty.frames()) == [Some(0.0), Some(0.0)]
    });
    let _ = std::fs::remove_file(&path);
}

#[tokio::test]
async fn a_driver_at_another_address_never_shows_up_and_is_diagnosed() {
    let pty = PtyDriver::start_with(DriverConfig {
        address: match scomber_daemon::sabertooth::Address::new(129) {
            Some(a) => a,
            None => panic!("129 is a valid address"),
        },
        ..DriverConfig::default()
    });
    let path = link_path();
    point(&path, &pty.slave_name);
    let link = match LinkHandle::spawn(config(&path, Protocol::Packet)) {
        Ok(l) => l,
        Err(e) => panic!("{e}"),
    };
    let mut seen = Vec::new();
    wait_until("no-reply diagnosed", || {
        let s = status(&link);
        if seen.last() != Some(&s.state) {
            seen.push(s.state);
        }
        s.state == LinkState::NoReply
    });
    assert!(!seen.contains(&LinkState::Up), "states seen: {seen:?}");
    assert_eq!(seen, vec![LinkState::Connecting, LinkState::NoReply]);
    let error = status(&link).last_error.unwrap_or_default();
    assert!(
        error.contains("no reply from address 128") && error.contains("DIP switches"),
        "{error}"
    );
    // The driver heard frames (they were written), just not for its address.
    assert!(pty.with(|d| d.stats().other_address) > 0);
    let _ = link.shutdown().await;
    let _ = std::fs::remove_file(&path);
}

#[tokio::test]
async fn stop_at_shutdown_does_not_wait_behind_a_backlog() {
    let pty = PtyDriver::start();
    let path = link_path();
    point(&path, &pty.slave_name);
    let cfg = LinkConfig {
        // The line the driver reads at (the pty itself would take anything).
        baud: 9600,
        // Replies stuck in a backlog must not end the session during the test.
        reply_timeout_ms: 10_000,
        telemetry_interval_ms: 60_000,
        ..config(&path, Protocol::Packet)
    };
    let link = match LinkHandle::spawn(cfg) {
        Ok(l) => l,
        Err(e) => panic!("{e}"),
    };
    wait_until("link up", || status(&link).state == LinkState::Up);
    pty.slow.store(true, Ordering::Relaxed);
    // Duties that change every millisecond: far more than the slow line carries.
    let sender = link.duty_sender();
    let flood = Arc::new(AtomicBool::new(true));
    let f = flood.clone();
    let commander = std::thread::spawn(move || {
        let mut i = 0u32;
        while f.load(Ordering::Relaxed) {
            let d = if i.is_multiple_of(2) { 0.5 } else { 0.6 };
            sender.set_duties(MotorDuties {
                channel_1: d,
                channel_2: -d,
            });
            i += 1;
            std::thread::sleep(Duration::from_millis(1));
        }
    });
    let received_len = || pty.received.lock().unwrap_or_else(|p| p.into_inner()).len();
    // Offered: 2 frames per ms, 18 kB/s, against a line of 960 bytes/s, for a second.
    std::thread::sleep(Duration::from_secs(1));
    assert!(received_len() > 500, "the driver heard the commands");
    flood.store(false, Ordering::Relaxed);
    let _ = commander.join();
    let seen_before = received_len();
    let result = link.shutdown().await;
    assert!(result.is_ok(), "{result:?}");
    pty.slow.store(false, Ordering::Relaxed);
    wait_until("driver saw stop", || {
        last_motor_values(&pty.frames()) == [Some(0.0), Some(0.0)]
    });
    // What reached the driver after shutdown was asked: stop, not the backlog of old
    // commands (a frame or two may have been in the driver's read at that moment).
    let after = pty.received.lock().unwrap_or_else(|p| p.into_inner())[seen_before..].to_vec();
    let mut d = Decoder::new();
    d.push(&after);
    let frames: Vec<Frame> = std::iter::from_fn(|| d.next()).flatten().collect();
    let moving = frames
        .iter()
        .filter(|f| {
            matches!(f, Frame::Set { command, .. }
                if command.kind == SetKind::Value && command.target == Target::Motor
                    && command.value != 0)
        })
        .count();
    assert!(
        moving <= 4,
        "{moving} old motor frames reached the driver after shutdown"
    );
    let _ = std::fs::remove_file(&path);
}
