//! Scenario 3: sensor to actuator. The bench plays the plant for a running scomberd in heading
//! hold (setpoint 0 rad): the emulated Sabertooth 2x32 behind a pty at the daemon's device path
//! ([`EmulatedPort`] + the plant's [`IdealHardware`], answering the link's Gets), both counter
//! files, and the IMU publisher at 100 Hz. The motors are ideal (crank Hz = duty x `hz_per_duty` of
//! the daemon's config, counts integrated every 100 µs): enough for the daemon's encoder checks, not
//! physics. With the measured heading at ∓0.5 rad the fin runs port (+) or starboard (−); once a
//! direction has held for 300 ms plus a random 0-10 ms (so flips fall at random phases of the
//! daemon's ticks) the bench flips the heading, publishes that IMU sample at once
//! (stamp = `CLOCK_MONOTONIC` at publication) and times until the last byte of the first fin
//! motor frame with the new sign is read off the pty (decoded with the Sabertooth decoder).
//!
//! The bench config raises `ngc.speed_loops.fin.setpoint_rate_hz_s` to its maximum (1e4 Hz/s)
//! so the figure is the pipeline (IMU -> bus -> tick -> heading filter -> link thread -> pty),
//! not the designed 0.15 s reversal ramp. The heading Kalman filter's own response to a 1 rad
//! step is still in it. The pty has no wire time; the baseline adds a 9-byte frame at 115200 8N1.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use scomber_daemon::bus::{CommandRequest, ImuPublisherBus, Ipc, MonitorBus, monotonic_ns};
use scomber_daemon::sabertooth::packet::{SetCommand, SetKind};
use scomber_daemon::sabertooth::types::{Channel, Target};
use scomber_daemon::sabertooth::{DriverConfig, Frame};
use scomber_daemon::service::encoder_file::write_count_atomically;
use scomber_daemon::time::sleep_until_ns;
use scomber_daemon::vocabulary::{Fault, LinkState, Mode};

use super::Sizes;
use super::daemon::{DaemonPaths, DaemonRun};
use super::footprint::Footprint;
use super::stats::{Summary, summarize};
use super::table::{Row, Value};
use scomber_plant::hil::pty::EmulatedPort;
use scomber_plant::ideal_hardware::IdealHardware;
pub use scomber_plant::ideal_hardware::IdealMotors;

/// Player loop period, ns (the time resolution of the last-byte stamp).
const POLL_NS: u64 = 100_000;
/// IMU period, ns (configs/sim.toml plant.imu.rate_hz = 100).
const IMU_NS: u64 = 10_000_000;
/// Measured heading either side of the setpoint, rad.
const HEADING_OFFSET_RAD: f64 = 0.5;
/// A direction must hold this long before the next flip, ns.
const SETTLE_NS: u64 = 300_000_000;
/// Longest wait for the new sign, ns.
const FLIP_TIMEOUT_NS: u64 = 2_000_000_000;

/// Wire time of one 9-byte packet-serial Set frame at 115200 bit/s, 10 bits per byte, µs.
pub const FRAME_WIRE_US: f64 = 9.0 * 10.0 / 115_200.0 * 1e6;

/// Yaw rate the flip sample carries in the second half of the flips, rad/s, towards the new
/// heading (a hard turn; the heading filter then reverses the demand from one sample).
pub const FLIP_RATE_RAD_S: f64 = 1.0;

#[derive(Default)]
struct Outcome {
    /// Per flip kind (0: gyro 0, 1: flip sample carries [`FLIP_RATE_RAD_S`]).
    latencies_us: [Vec<f64>; 2],
    timeouts: [usize; 2],
}

impl Outcome {
    fn done(&self) -> usize {
        self.latencies_us[0].len()
            + self.latencies_us[1].len()
            + self.timeouts[0]
            + self.timeouts[1]
    }
}

fn fin_value(frame: &Frame) -> Option<i16> {
    match frame {
        Frame::Set {
            command:
                SetCommand {
                    kind: SetKind::Value,
                    value,
                    target: Target::Motor,
                    channel: Channel::One,
                },
            ..
        } => Some(*value),
        _ => None,
    }
}

fn play(
    paths: &DaemonPaths,
    motors: IdealMotors,
    flips: usize,
    go: &AtomicBool,
    quit: &AtomicBool,
) -> Result<Outcome, String> {
    let mut port = EmulatedPort::create(&paths.device).map_err(|e| format!("pty: {e}"))?;
    let mut imu =
        ImuPublisherBus::<Ipc>::open(&paths.prefix, "bench-imu").map_err(|e| e.to_string())?;
    let mut hw = IdealHardware::new(motors, DriverConfig::default());
    hw.set_telemetry(12.0, [0.0; 2], [30.0; 2]);
    let mut buf = [0u8; 256];
    let mut replies = Vec::with_capacity(64);
    let mut fin_values = Vec::with_capacity(16);
    let t0 = monotonic_ns();
    let mut heading = -HEADING_OFFSET_RAD; // error +0.5 rad: port, positive fin duty
    let mut next_imu = t0;
    let mut next_counts = t0;
    let mut last = t0;
    let mut sign_now: i32 = 0;
    let mut sign_since = t0;
    let mut awaiting: Option<(i32, u64, usize)> = None;
    let mut out = Outcome::default();
    let mut rng: u64 = t0 | 1;
    let mut phase_ns: u64 = 0;
    let mut deadline = t0;
    let hard_end = t0 + 120_000_000_000;
    while !quit.load(Ordering::Acquire) && out.done() < 2 * flips {
        deadline += POLL_NS;
        sleep_until_ns(deadline);
        let now = monotonic_ns();
        if now > hard_end {
            return Err("sensor-to-actuator run took over 120 s".into());
        }
        if now > deadline + 50 * POLL_NS {
            deadline = now;
        }
        let now_s = (now - t0) as f64 * 1e-9;
        let n = port
            .read_available(&mut buf)
            .map_err(|e| format!("pty read: {e}"))?;
        if n > 0 {
            replies.clear();
            fin_values.clear();
            hw.receive(&buf[..n], now_s, &mut replies, |frame| {
                fin_values.extend(fin_value(frame));
            });
            port.write_all(&replies)
                .map_err(|e| format!("pty write: {e}"))?;
            for &v in &fin_values {
                let s = i32::from(v.signum());
                if s != sign_now {
                    sign_now = s;
                    sign_since = now;
                }
                if let Some((want, stamp, kind)) = awaiting
                    && s == want
                {
                    out.latencies_us[kind].push((now - stamp) as f64 * 1e-3);
                    if std::env::var_os("SCOMBER_BENCH_DEBUG").is_some() {
                        eprintln!(
                            "flip kind {kind}: value {v} after {} us",
                            (now - stamp) / 1000
                        );
                    }
                    awaiting = None;
                }
            }
        }
        let dt_s = (now - last) as f64 * 1e-9;
        last = now;
        hw.advance(now_s, dt_s, [false, false]);
        if now >= next_counts {
            next_counts = now + 2_000_000;
            let [fin_count, tail_count] = hw.counts();
            write_count_atomically(&paths.fin_count, fin_count)
                .and_then(|()| write_count_atomically(&paths.tail_count, tail_count))
                .map_err(|e| format!("counter files: {e}"))?;
        }
        if go.load(Ordering::Acquire) {
            if let Some((_, stamp, kind)) = awaiting
                && now - stamp > FLIP_TIMEOUT_NS
            {
                out.timeouts[kind] += 1;
                awaiting = None;
            }
            let want_now = if heading < 0.0 { 1 } else { -1 };
            if awaiting.is_none()
                && sign_now == want_now
                && now - sign_since >= SETTLE_NS + phase_ns
            {
                // Random phase against the daemon's ticks (sign_since is itself a tick time).
                rng ^= rng << 13;
                rng ^= rng >> 7;
                rng ^= rng << 17;
                phase_ns = rng % IMU_NS;
                let kind = usize::from(out.done() >= flips);
                let rate = if kind == 1 {
                    FLIP_RATE_RAD_S.copysign(-heading)
                } else {
                    0.0
                };
                heading = -heading;
                // Publish at a random instant of its own (not on this loop's 100 µs grid).
                sleep_until_ns(monotonic_ns() + (rng >> 20) % IMU_NS);
                let stamp = monotonic_ns();
                imu.publish(&scomber_daemon::bus::ImuSample::new(
                    stamp, heading, rate, true,
                ))
                .map_err(|e| e.to_string())?;
                awaiting = Some((-want_now, stamp, kind));
                next_imu = stamp + IMU_NS;
                continue;
            }
        }
        if now >= next_imu {
            next_imu += IMU_NS;
            if next_imu < now {
                next_imu = now + IMU_NS;
            }
            imu.publish(&scomber_daemon::bus::ImuSample::new(
                monotonic_ns(),
                heading,
                0.0,
                true,
            ))
            .map_err(|e| e.to_string())?;
        }
    }
    Ok(out)
}

/// Rows: sensor to actuator, and the footprint rows measured on the same daemon meanwhile.
pub fn run(scomberd: &Path, sizes: &Sizes) -> Result<(Vec<Row>, Vec<Row>), String> {
    let mut daemon = DaemonRun::start(scomberd, "s2a", |t| {
        super::daemon::set(
            t,
            &["ngc", "speed_loops", "fin"],
            "setpoint_rate_hz_s",
            toml::Value::Float(1e4),
        )
    })?;
    let go = Arc::new(AtomicBool::new(false));
    let quit = Arc::new(AtomicBool::new(false));
    let player = {
        let cfg = scomber_daemon::service::config::DaemonConfig::load(&daemon.paths.config)
            .map_err(|e| e.to_string())?;
        let motors = IdealMotors::from_config(&cfg);
        let (paths, go, quit, flips) =
            (daemon.paths.clone(), go.clone(), quit.clone(), sizes.flips);
        std::thread::Builder::new()
            .name("bench-plant".into())
            .spawn(move || play(&paths, motors, flips, &go, &quit))
            .map_err(|e| format!("plant thread: {e}"))?
    };
    // Stop the player however this function ends.
    struct Quit(Arc<AtomicBool>);
    impl Drop for Quit {
        fn drop(&mut self) {
            self.0.store(true, Ordering::Release);
        }
    }
    let quit_guard = Quit(quit);
    let result = (|| {
        let mut monitor = MonitorBus::<Ipc>::open(&daemon.paths.prefix, "bench-s2a-monitor")
            .map_err(|e| e.to_string())?;
        let end = std::time::Instant::now() + Duration::from_secs(15);
        loop {
            let s = daemon.wait_for_state(&mut monitor, Duration::from_secs(10))?;
            let imu_ok = s.fault_flags & Fault::ImuStale as u32 == 0
                && (s.heading_rad + HEADING_OFFSET_RAD).abs() < 0.05;
            if s.link_state == LinkState::Up as u32 && imu_ok {
                break;
            }
            if std::time::Instant::now() > end || player.is_finished() {
                return Err(format!(
                    "the daemon's link did not come up or it saw no IMU; log:\n{}",
                    daemon.log_tail()
                ));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        for req in [
            CommandRequest::set_mode(Mode::HeadingHold),
            CommandRequest::set_heading(0.0),
        ] {
            let reply = monitor
                .send_command(&req, Duration::from_secs(2))
                .map_err(|e| e.to_string())?;
            if !reply.is_accepted() {
                return Err(format!(
                    "scomberd rejected a bench command: {}",
                    reply.message()
                ));
            }
        }
        let probe = Footprint::start(daemon.pid())?;
        go.store(true, Ordering::Release);
        while !player.is_finished() {
            daemon.check_alive()?;
            std::thread::sleep(Duration::from_millis(50));
        }
        Ok(probe.finish())
    })();
    drop(quit_guard);
    let outcome = player
        .join()
        .map_err(|_| "plant thread panicked".to_string())?;
    let footprint = result?;
    let outcome = outcome?;
    daemon.stop();
    let baseline = LoopPlusWire::summary();
    let row = |kind: usize, figure: &str, what: &str| Row {
        figure: figure.into(),
        value: summarize(&outcome.latencies_us[kind]).map_or(Value::Missing, Value::Dist),
        baseline_name: "one control period + one 9-byte frame at 115200 8N1".into(),
        baseline: Value::Dist(baseline),
        unit: "µs",
        note: format!(
            "{} flips, {} timed out (> 2 s), {} answered within 100 µs (published as a tick woke); {what}",
            outcome.latencies_us[kind].len(),
            outcome.timeouts[kind],
            outcome.latencies_us[kind]
                .iter()
                .filter(|&&l| l < 100.0)
                .count()
        ),
    };
    let rows = vec![
        row(
            1,
            "IMU sample demanding the other fin direction → last byte of the first fin frame with the new sign",
            "flip sample: heading ±0.5 rad → ∓0.5 rad and yaw rate 1 rad/s towards it",
        ),
        row(
            0,
            "1 rad heading step (gyro 0) → last byte of the first fin frame with the new sign",
            "includes the heading Kalman filter's step response (it trusts the gyro)",
        ),
    ];
    Ok((rows, footprint))
}

struct LoopPlusWire;
impl LoopPlusWire {
    fn summary() -> Summary {
        let v = 10_000.0 + FRAME_WIRE_US;
        Summary {
            n: 1,
            p50: v,
            p99: v,
            max: v,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scomber_daemon::sabertooth::types::{Address, Framing};

    fn set_frame(channel: Channel, value: i16) -> Vec<u8> {
        let f = Frame::Set {
            address: Address::default(),
            framing: Framing::Checksum,
            command: SetCommand {
                kind: SetKind::Value,
                value,
                target: Target::Motor,
                channel,
            },
        };
        f.to_bytes().unwrap()
    }

    #[test]
    fn only_fin_channel_motor_values_are_taken_from_the_wire() {
        let mut d = scomber_daemon::sabertooth::Decoder::new();
        let mut bytes = set_frame(Channel::Two, 900);
        bytes.extend(set_frame(Channel::One, -1234));
        d.push(&bytes);
        let values: Vec<Option<i16>> = std::iter::from_fn(|| d.next())
            .map(|f| f.ok().as_ref().and_then(fin_value))
            .collect();
        assert_eq!(values, [None, Some(-1234)]);
        assert_eq!(bytes.len(), 18, "a checksum-framed Set is 9 bytes");
        assert!((FRAME_WIRE_US - 781.25).abs() < 1e-9);
    }
}
