//! The vehicle's hardware played by the test itself, for a real `scomberd` (no plant process):
//! the emulated Sabertooth 2x32 behind a pty at the daemon's device path
//! ([`EmulatedPort`] + the plant's [`IdealHardware`], answering the link's Gets with a battery voltage the
//! test chooses), both counter files, and IMU samples at 100 Hz with a heading the test chooses.
//!
//! The motors are ideal (crank Hz = duty x `hz_per_duty` from the daemon's own config, counts
//! integrated every loop), unless a test freezes a channel's counts or breaks its file. Every
//! motor Set Value frame read off the pty is decoded and recorded with its arrival time, so a
//! test can read "the motors as commanded on the wire".
//!
//! [`Hardware`] runs on its own thread and stops (and removes the pty symlink) when dropped.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;

use scomber_daemon::bus::{ImuPublisherBus, ImuSample, Ipc};
use scomber_daemon::sabertooth::DriverConfig;
use scomber_daemon::sabertooth::frame::Frame;
use scomber_daemon::sabertooth::packet::{SetCommand, SetKind};
use scomber_daemon::sabertooth::types::{Channel, Target};
use scomber_daemon::service::encoder_file::write_count;
use scomber_daemon::time::monotonic_ns;
use scomber_plant::hil::pty::EmulatedPort;
use scomber_plant::ideal_hardware::{IdealHardware, IdealMotors};

use super::Rig;

/// Player loop period.
const LOOP: Duration = Duration::from_millis(1);
/// IMU period, ns (100 Hz, configs/sim.toml plant.imu.rate_hz).
const IMU_NS: u64 = 10_000_000;
/// Counter-file rewrite period, ns (500 Hz, configs/sim.toml plant.counter_write_hz).
const COUNTS_NS: u64 = 2_000_000;

/// What a counter file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CounterFile {
    /// The ideal motor's count (or the frozen count).
    Count,
    /// The file is deleted (and not rewritten).
    Missing,
    /// The file holds text that is no count.
    Garbage,
}

/// One motor Set Value frame as read off the pty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WireDuty {
    /// CLOCK_MONOTONIC when the frame's last byte was read, ns.
    pub stamp_ns: u64,
    /// 1 = fin (channel 1 in configs/sim.toml), 2 = tail.
    pub channel: u8,
    /// Sabertooth value / 2047, in [-1, 1].
    pub duty: f64,
}

/// The test's knobs and what the player observed.
#[derive(Debug, Clone)]
pub struct Controls {
    /// Publish IMU samples at all.
    pub imu_on: bool,
    /// Period of the IMU samples, ns (the player's 1 ms loop quantises it).
    pub imu_period_ns: u64,
    /// The `valid` flag of the published samples.
    pub imu_valid: bool,
    /// Heading published, rad.
    pub heading_rad: f64,
    /// Keep the fin / tail count constant whatever the duty.
    pub freeze: [bool; 2],
    /// What each counter file holds.
    pub files: [CounterFile; 2],
    /// Battery voltage the driver reports, V.
    pub battery_v: f64,
    /// The pty exists (false: dropped, symlink removed, as if the cable were pulled).
    pub port_present: bool,
    /// Every motor frame read, oldest first.
    pub wire: Vec<WireDuty>,
    /// Error that stopped the player, if any.
    pub error: Option<String>,
}

impl Default for Controls {
    fn default() -> Self {
        Controls {
            imu_on: true,
            imu_period_ns: IMU_NS,
            imu_valid: true,
            heading_rad: 0.0,
            freeze: [false; 2],
            files: [CounterFile::Count; 2],
            battery_v: 12.0,
            port_present: true,
            wire: Vec::new(),
            error: None,
        }
    }
}

/// The hardware player thread.
pub struct Hardware {
    controls: Arc<Mutex<Controls>>,
    quit: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

struct Paths {
    device: PathBuf,
    counts: [PathBuf; 2],
    prefix: String,
}

impl Hardware {
    /// Starts playing the hardware at the rig's paths; returns once the pty and both counter
    /// files exist.
    pub fn start(rig: &Rig) -> Hardware {
        let cfg = scomber_plant::hil::SimConfig::load(&rig.config).expect("rig config is valid");
        let motors = IdealMotors::from_config(&cfg.daemon);
        let paths = Paths {
            device: rig.device.clone(),
            counts: [rig.fin_count.clone(), rig.tail_count.clone()],
            prefix: rig.prefix.clone(),
        };
        let controls = Arc::new(Mutex::new(Controls::default()));
        let quit = Arc::new(AtomicBool::new(false));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel::<Result<(), String>>();
        let thread = {
            let (controls, quit) = (controls.clone(), quit.clone());
            std::thread::Builder::new()
                .name("test-hardware".into())
                .spawn(move || {
                    let result = play(&paths, motors, &controls, &quit, &ready_tx);
                    if let Err(e) = result {
                        let _ = ready_tx.send(Err(e.clone()));
                        lock(&controls).error = Some(e);
                    }
                })
                .expect("spawn the hardware thread")
        };
        let hw = Hardware {
            controls,
            quit,
            thread: Some(thread),
        };
        match ready_rx.recv_timeout(Duration::from_secs(10)) {
            Ok(Ok(())) => hw,
            Ok(Err(e)) => panic!("hardware player failed to start: {e}"),
            Err(e) => panic!("hardware player not ready within 10 s: {e}"),
        }
    }

    /// The knobs and the record, locked (keep it short: the player waits for it).
    pub fn controls(&self) -> MutexGuard<'_, Controls> {
        lock(&self.controls)
    }

    /// Applies `f` to the knobs.
    pub fn set(&self, f: impl FnOnce(&mut Controls)) {
        f(&mut self.controls());
    }

    /// The motor frames read at or after `since_ns`.
    pub fn wire_since(&self, since_ns: u64) -> Vec<WireDuty> {
        let c = self.controls();
        assert!(c.error.is_none(), "hardware player stopped: {:?}", c.error);
        c.wire
            .iter()
            .filter(|w| w.stamp_ns >= since_ns)
            .copied()
            .collect()
    }

    /// The last duty on the wire for `channel` (1 fin, 2 tail), if any frame was seen.
    pub fn last_duty(&self, channel: u8) -> Option<WireDuty> {
        let c = self.controls();
        assert!(c.error.is_none(), "hardware player stopped: {:?}", c.error);
        c.wire.iter().rev().find(|w| w.channel == channel).copied()
    }
}

impl Drop for Hardware {
    fn drop(&mut self) {
        self.quit.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn lock(m: &Mutex<Controls>) -> MutexGuard<'_, Controls> {
    // A panicking test thread must not take the player down with a poisoned lock.
    m.lock().unwrap_or_else(|p| p.into_inner())
}

fn motor_value(frame: &Frame) -> Option<(u8, i16)> {
    match frame {
        Frame::Set {
            command:
                SetCommand {
                    kind: SetKind::Value,
                    value,
                    target: Target::Motor,
                    channel,
                },
            ..
        } => Some((if *channel == Channel::One { 1 } else { 2 }, *value)),
        _ => None,
    }
}

fn write_file(path: &std::path::Path, what: CounterFile, count: i64) -> Result<(), String> {
    let r = match what {
        CounterFile::Count => write_count(path, count),
        CounterFile::Missing => match std::fs::remove_file(path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
            _ => Ok(()),
        },
        CounterFile::Garbage => std::fs::write(path, b"not a count\n"),
    };
    r.map_err(|e| format!("counter file {}: {e}", path.display()))
}

fn play(
    paths: &Paths,
    motors: IdealMotors,
    controls: &Mutex<Controls>,
    quit: &AtomicBool,
    ready: &std::sync::mpsc::Sender<Result<(), String>>,
) -> Result<(), String> {
    let mut port = Some(EmulatedPort::create(&paths.device).map_err(|e| format!("pty: {e}"))?);
    let mut imu =
        ImuPublisherBus::<Ipc>::open(&paths.prefix, "test-imu").map_err(|e| e.to_string())?;
    let mut hw = IdealHardware::new(motors, DriverConfig::default());
    let mut buf = [0u8; 512];
    let mut replies = Vec::with_capacity(64);
    let t0 = monotonic_ns();
    for (path, c) in paths.counts.iter().zip(hw.counts()) {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        write_file(path, CounterFile::Count, c)?;
    }
    let _ = ready.send(Ok(()));
    let (mut last, mut next_imu, mut next_counts) = (t0, t0, t0);
    while !quit.load(Ordering::Acquire) {
        std::thread::sleep(LOOP);
        let now = monotonic_ns();
        let now_s = (now - t0) as f64 * 1e-9;
        let c = lock(controls).clone_knobs();
        hw.set_telemetry(c.battery_v, [0.5; 2], [30.0; 2]);

        // The line: plug / unplug, then answer what the daemon wrote.
        match (&port, c.port_present) {
            (Some(_), false) => {
                port = None;
                hw.line_reset();
            }
            (None, true) => {
                port = Some(EmulatedPort::create(&paths.device).map_err(|e| format!("pty: {e}"))?);
            }
            _ => {}
        }
        let mut frames = Vec::new();
        if let Some(p) = port.as_mut() {
            let n = p
                .read_available(&mut buf)
                .map_err(|e| format!("pty read: {e}"))?;
            if n > 0 {
                replies.clear();
                hw.receive(&buf[..n], now_s, &mut replies, |frame| {
                    if let Some((channel, value)) = motor_value(frame) {
                        frames.push(WireDuty {
                            stamp_ns: now,
                            channel,
                            duty: f64::from(value) / 2047.0,
                        });
                    }
                });
                // The daemon may be gone (SIGTERM test): a failed answer is not our error.
                let _ = p.write_all(&replies);
            }
        }

        // Ideal motors.
        let dt_s = (now - last) as f64 * 1e-9;
        last = now;
        hw.advance(now_s, dt_s, c.freeze);
        if now >= next_counts {
            next_counts = now + COUNTS_NS;
            for ((path, file), count) in paths.counts.iter().zip(c.files).zip(hw.counts()) {
                write_file(path, file, count)?;
            }
        }

        if now >= next_imu {
            next_imu = (next_imu + c.imu_period_ns).max(now);
            if c.imu_on {
                imu.publish(&ImuSample::new(
                    monotonic_ns(),
                    c.heading_rad,
                    0.0,
                    c.imu_valid,
                ))
                .map_err(|e| e.to_string())?;
            }
        }
        if !frames.is_empty() {
            lock(controls).wire.extend(frames);
        }
    }
    Ok(())
}

impl Controls {
    /// The knobs without the record (cheap to copy every loop).
    fn clone_knobs(&self) -> Controls {
        Controls {
            wire: Vec::new(),
            error: None,
            ..*self
        }
    }
}
