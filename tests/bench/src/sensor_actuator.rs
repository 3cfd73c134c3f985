//! Scenario 3: from an input to the motor frame on the line. The bench plays the plant for a
//! running scomberd in heading hold: the emulated Sabertooth 2x32 behind a pty at the daemon's
//! device path ([`EmulatedPort`] + the plant's [`IdealHardware`], answering the link's Gets),
//! both counter files, and an IMU that a real AHRS could be (the daemon's plausibility checks
//! accept every sample). The motors are ideal (crank Hz = duty x `hz_per_duty` of the daemon's
//! config, counts integrated every 100 µs): enough for the daemon's encoder checks, not physics.
//! The player logs every fin-channel motor frame with the time its last byte was read (100 µs
//! polling, the resolution of every figure here); the figures are computed from that log
//! afterwards ([`command_latencies`], [`pipeline_latencies`], pure and unit-tested).
//!
//! Two phases on one daemon:
//! 1. **Command**: the IMU holds heading 0 with the gyro at 0; the bench steps the heading
//!    setpoint between +0.5 and −0.5 rad by operator command (at random phases of the daemon's
//!    ticks, after the fin direction has held 300 ms) and times each step until the last byte of
//!    the first fin frame with the new sign. The bench config sets
//!    `ngc.speed_loops.fin.setpoint_rate_hz_s = 1e4` (its maximum) so the figure is the pipeline
//!    (command → bus → tick → heading control → link thread → pty), not the designed 0.15 s
//!    reversal ramp.
//! 2. **Pipeline** (independent of any control decision): the IMU weaves ([`super::weave`]) so
//!    the fin duty changes every tick. The daemon publishes its state every tick
//!    (`bus.state_rate_hz` = the control rate here) and each state names the IMU sample that
//!    tick used; for each tick that used a sample for the first time, the figure runs from that
//!    sample's publication to the last byte of the motor frame the tick sent. The AHRS's clock is
//!    its own (period 10.037 ms), so the sample's phase against the 100 Hz ticks sweeps a whole
//!    period every 2.7 s: on the fixed grid the wait for the tick is sampled uniformly.
//!
//! The daemon runs the default wake-up mode (`loop.wake` of sim.toml: `imu_event`, the tick
//! starts on the sample's iceoryx2 wake-up); a second daemon in the same run repeats the
//! pipeline phase in the other mode (`grid`), for the row against it and for the daemon's own
//! sample → tick in both modes. The footprint is measured in both modes too.
//!
//! The pty has no wire time; the baseline adds a 9-byte frame at 115200 8N1.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use scomber_daemon::bus::{
    CommandRequest, ImuPublisherBus, ImuSample, Ipc, MonitorBus, VehicleState, monotonic_ns,
};
use scomber_daemon::sabertooth::legacy::BaudRate;
use scomber_daemon::sabertooth::link::budget::{BITS_PER_BYTE, LineBudget};
use scomber_daemon::sabertooth::packet::{SetCommand, SetKind};
use scomber_daemon::sabertooth::scaling::duty_to_motor_value;
use scomber_daemon::sabertooth::types::{Channel, Target};
use scomber_daemon::sabertooth::{DriverConfig, Frame};
use scomber_daemon::service::encoder_file::write_count_atomically;
use scomber_daemon::time::sleep_until_ns;
use scomber_daemon::vocabulary::{Fault, LinkState, Mode};

use scomber_daemon::service::config::DaemonConfig;
use scomber_daemon::service::wake::Wake;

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
/// The AHRS's sample period, ns: 100 Hz on a clock of its own, 0.37 % slow against the
/// daemon's (configs/sim.toml plant.imu.rate_hz = 100).
const IMU_NS: u64 = 10_037_000;
/// The daemon's control period, ns (configs/ngc.toml rates.control_hz = 100).
const TICK_NS: u64 = 10_000_000;
/// Heading setpoint either side of the measured heading (0), rad.
const SETPOINT_RAD: f64 = 0.5;
/// A direction must hold this long before the next setpoint step, ns.
const SETTLE_NS: u64 = 300_000_000;
/// Longest wait for the new sign (command) or a tick's frame (pipeline), ns.
const TIMEOUT_NS: u64 = 2_000_000_000;
/// The player's hard limit, ns.
const PLAYER_LIMIT_NS: u64 = 180_000_000_000;

/// Wire time of one 9-byte packet-serial Set frame at 115200 bit/s, 10 bits per byte, µs.
pub const FRAME_WIRE_US: f64 = 9.0 * 10.0 / 115_200.0 * 1e6;

/// A fin-channel motor frame read off the pty: when its last byte was read
/// (`CLOCK_MONOTONIC`, ns) and its motor value (±2047).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FinFrame {
    pub at_ns: u64,
    pub value: i16,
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

/// The command phase's outcome.
#[derive(Debug, Default, PartialEq)]
pub struct CommandOutcome {
    /// Command sent → last byte of the first fin frame with the new sign, µs.
    pub latencies_us: Vec<f64>,
    /// Steps with no frame of the new sign within `TIMEOUT_NS`.
    pub timeouts: usize,
    /// Steps taken while the fin still ran the new direction (not counted).
    pub unsettled: usize,
}

/// For each setpoint step `(stamp_ns, wanted sign)`: the time from the stamp to the first fin
/// frame of that sign, if the last frame before the stamp had the other sign.
pub fn command_latencies(frames: &[FinFrame], steps: &[(u64, i32)]) -> CommandOutcome {
    let mut out = CommandOutcome::default();
    for &(stamp, want) in steps {
        let split = frames.partition_point(|f| f.at_ns < stamp);
        let before = split
            .checked_sub(1)
            .map(|i| i32::from(frames[i].value.signum()));
        if before == Some(want) {
            out.unsettled += 1;
            continue;
        }
        match frames[split..]
            .iter()
            .take_while(|f| f.at_ns - stamp <= TIMEOUT_NS)
            .find(|f| i32::from(f.value.signum()) == want)
        {
            Some(f) => out.latencies_us.push((f.at_ns - stamp) as f64 * 1e-3),
            None => out.timeouts += 1,
        }
    }
    out
}

/// What one tick's state says about its input and output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TickRecord {
    /// The state's bus sequence (consecutive ticks have consecutive sequences here).
    pub state_sequence: u64,
    /// When the tick ran (the state's stamp), ns.
    pub tick_ns: u64,
    /// Bus sequence of the newest IMU sample the tick used.
    pub imu_sequence: u64,
    /// That sample's publication stamp, ns.
    pub imu_stamp_ns: u64,
    /// The fin motor value the tick handed to the link.
    pub fin_value: i16,
}

impl TickRecord {
    pub fn from_state(s: &VehicleState) -> TickRecord {
        TickRecord {
            state_sequence: s.sequence,
            tick_ns: s.stamp_ns,
            imu_sequence: s.imu_sequence_used,
            imu_stamp_ns: s.imu_stamp_used_ns,
            fin_value: duty_to_motor_value(s.fin_duty),
        }
    }
}

/// The pipeline phase's outcome.
#[derive(Debug, Default, PartialEq)]
pub struct PipelineOutcome {
    /// IMU sample published → last byte of the frame of the tick that first used it, µs.
    pub latencies_us: Vec<f64>,
    /// The same, split: sample → tick, µs.
    pub wait_us: Vec<f64>,
    /// Tick → last byte of its frame, µs.
    pub tick_to_frame_us: Vec<f64>,
    /// Ticks that used a sample first whose fin value equalled the previous frame's (the link
    /// sends a channel only when it changes: no frame to time).
    pub unchanged: usize,
    /// Ticks whose frame never came: the next frame carried another value (a later tick's
    /// duty replaced it before the link wrote it) or none came within `TIMEOUT_NS`.
    pub missing: usize,
    /// Ticks whose previous tick's state was not received (not known to be a first use).
    pub gaps: usize,
    /// Ticks that used the sample the previous tick had already used (no new sample between).
    pub repeats: usize,
}

/// The pipeline figures from the fin frame log and the ticks' states (in sequence order).
pub fn pipeline_latencies(frames: &[FinFrame], ticks: &[TickRecord]) -> PipelineOutcome {
    let mut out = PipelineOutcome::default();
    for pair in ticks.windows(2) {
        let (prev, t) = (pair[0], pair[1]);
        if t.state_sequence != prev.state_sequence + 1 {
            out.gaps += 1;
            continue;
        }
        if t.imu_sequence <= prev.imu_sequence || t.imu_stamp_ns == 0 || t.imu_stamp_ns > t.tick_ns
        {
            out.repeats += 1;
            continue;
        }
        let split = frames.partition_point(|f| f.at_ns < t.tick_ns);
        if split > 0 && frames[split - 1].value == t.fin_value {
            out.unchanged += 1;
            continue;
        }
        match frames.get(split) {
            Some(f) if f.value == t.fin_value && f.at_ns - t.tick_ns <= TIMEOUT_NS => {
                out.latencies_us
                    .push((f.at_ns - t.imu_stamp_ns) as f64 * 1e-3);
                out.wait_us.push((t.tick_ns - t.imu_stamp_ns) as f64 * 1e-3);
                out.tick_to_frame_us
                    .push((f.at_ns - t.tick_ns) as f64 * 1e-3);
            }
            _ => out.missing += 1,
        }
    }
    out
}

/// What the player and the main thread share: what the IMU sends (heading 0 and gyro 0, or
/// the weave), the stop flag, and the bytes seen on the line so far.
#[derive(Default)]
struct Stimulus {
    weave: AtomicBool,
    quit: AtomicBool,
    /// Bytes the daemon wrote to the line (host → driver).
    host_bytes: AtomicU64,
    /// Bytes the emulated driver answered (driver → host).
    driver_bytes: AtomicU64,
}

impl Stimulus {
    fn bytes(&self) -> (u64, u64, std::time::Instant) {
        (
            self.host_bytes.load(Ordering::Acquire),
            self.driver_bytes.load(Ordering::Acquire),
            std::time::Instant::now(),
        )
    }
}

/// Line traffic over a window, bytes/s (host → driver, driver → host).
fn rate_since(stimulus: &Stimulus, (h0, d0, t0): (u64, u64, std::time::Instant)) -> (f64, f64) {
    let (h1, d1, t1) = stimulus.bytes();
    let s = (t1 - t0).as_secs_f64().max(1e-9);
    ((h1 - h0) as f64 / s, (d1 - d0) as f64 / s)
}

fn play(
    paths: &DaemonPaths,
    motors: IdealMotors,
    stimulus: &Stimulus,
) -> Result<Vec<FinFrame>, String> {
    let mut port = EmulatedPort::create(&paths.device).map_err(|e| format!("pty: {e}"))?;
    let mut imu =
        ImuPublisherBus::<Ipc>::open(&paths.prefix, "bench-imu").map_err(|e| e.to_string())?;
    let mut hw = IdealHardware::new(motors, DriverConfig::default());
    hw.set_telemetry(12.0, [0.0; 2], [30.0; 2]);
    let mut buf = [0u8; 256];
    let mut replies = Vec::with_capacity(64);
    let mut log = Vec::with_capacity(1 << 16);
    let t0 = monotonic_ns();
    let mut next_imu = t0;
    let mut next_counts = t0;
    let mut last = t0;
    let mut weave_t0: Option<u64> = None;
    let mut deadline = t0;
    while !stimulus.quit.load(Ordering::Acquire) {
        deadline += POLL_NS;
        sleep_until_ns(deadline);
        let now = monotonic_ns();
        if now > t0 + PLAYER_LIMIT_NS {
            return Err("the sensor-to-actuator player ran over 180 s".into());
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
            hw.receive(&buf[..n], now_s, &mut replies, |frame| {
                if let Some(value) = fin_value(frame) {
                    log.push(FinFrame { at_ns: now, value });
                }
            });
            port.write_all(&replies)
                .map_err(|e| format!("pty write: {e}"))?;
            stimulus.host_bytes.fetch_add(n as u64, Ordering::AcqRel);
            stimulus
                .driver_bytes
                .fetch_add(replies.len() as u64, Ordering::AcqRel);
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
        if now >= next_imu {
            next_imu += IMU_NS;
            if next_imu < now {
                next_imu = now + IMU_NS;
            }
            let stamp = monotonic_ns();
            let (heading, rate) = if stimulus.weave.load(Ordering::Acquire) {
                let w0 = *weave_t0.get_or_insert(stamp);
                super::weave::at((stamp - w0) as f64 * 1e-9)
            } else {
                (0.0, 0.0)
            };
            imu.publish(&ImuSample::new(stamp, heading, rate, true))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(log)
}

fn command(monitor: &mut MonitorBus<Ipc>, req: CommandRequest) -> Result<(), String> {
    let reply = monitor
        .send_command(&req, Duration::from_secs(2))
        .map_err(|e| e.to_string())?;
    if reply.is_accepted() {
        Ok(())
    } else {
        Err(format!(
            "scomberd rejected a bench command: {}",
            reply.message()
        ))
    }
}

/// A running scomberd with the bench playing its plant; everything stops when it ends.
struct Session {
    daemon: DaemonRun,
    cfg: DaemonConfig,
    stimulus: Arc<Stimulus>,
    player: JoinHandle<Result<Vec<FinFrame>, String>>,
}

impl Session {
    fn start(
        scomberd: &Path,
        tag: &str,
        tweak: impl FnOnce(&mut toml::Table),
    ) -> Result<Session, String> {
        let daemon = DaemonRun::start(scomberd, tag, tweak)?;
        let cfg = DaemonConfig::load(&daemon.paths.config).map_err(|e| e.to_string())?;
        let stimulus = Arc::new(Stimulus::default());
        let player = {
            let motors = IdealMotors::from_config(&cfg);
            let (paths, stimulus) = (daemon.paths.clone(), stimulus.clone());
            std::thread::Builder::new()
                .name("bench-plant".into())
                .spawn(move || play(&paths, motors, &stimulus))
                .map_err(|e| format!("plant thread: {e}"))?
        };
        Ok(Session {
            daemon,
            cfg,
            stimulus,
            player,
        })
    }

    /// Waits for the link and the IMU, then puts the daemon in heading hold on heading 0.
    fn hold(&mut self) -> Result<MonitorBus<Ipc>, String> {
        let mut monitor = MonitorBus::<Ipc>::open(&self.daemon.paths.prefix, "bench-s2a-monitor")
            .map_err(|e| e.to_string())?;
        let end = std::time::Instant::now() + Duration::from_secs(15);
        loop {
            let s = self
                .daemon
                .wait_for_state(&mut monitor, Duration::from_secs(10))?;
            let imu_ok = s.fault_flags & Fault::ImuStale as u32 == 0 && s.heading_rad.abs() < 0.05;
            if s.link_state == LinkState::Up as u32 && imu_ok {
                break;
            }
            if std::time::Instant::now() > end || self.player.is_finished() {
                return Err(format!(
                    "the daemon's link did not come up or it saw no IMU; log:\n{}",
                    self.daemon.log_tail()
                ));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        command(&mut monitor, CommandRequest::set_mode(Mode::HeadingHold))?;
        command(&mut monitor, CommandRequest::set_heading(0.0))?;
        Ok(monitor)
    }

    fn check(&mut self) -> Result<(), String> {
        self.daemon.check_alive()?;
        if self.player.is_finished() {
            return Err("the player stopped early".into());
        }
        Ok(())
    }

    /// Stops the player and the daemon; the player's frame log.
    fn end(self) -> Result<Vec<FinFrame>, String> {
        self.stimulus.quit.store(true, Ordering::Release);
        let frames = self
            .player
            .join()
            .map_err(|_| "plant thread panicked".to_string())?;
        self.daemon.stop();
        frames
    }
}

/// What the main thread collected while the player ran.
struct Driven {
    steps: Vec<(u64, i32)>,
    ticks: Vec<TickRecord>,
    /// Line traffic in steady hold and in the weave, bytes/s (host → driver, driver → host).
    steady: (f64, f64),
    weave: (f64, f64),
}

fn drive(session: &mut Session, sizes: &Sizes) -> Result<Driven, String> {
    let mut monitor = session.hold()?;
    let stimulus = session.stimulus.clone();
    // Steady hold: on heading, not turning (the fin parks, the tail beats).
    std::thread::sleep(Duration::from_secs(1));
    let w = stimulus.bytes();
    std::thread::sleep(Duration::from_secs_f64(sizes.pipeline_s / 4.0));
    let steady = rate_since(&stimulus, w);
    let mut setpoint = SETPOINT_RAD;
    command(&mut monitor, CommandRequest::set_heading(setpoint))?;
    let mut rng: u64 = monotonic_ns() | 1;
    let mut steps = Vec::with_capacity(sizes.flips);
    for _ in 0..sizes.flips {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        // A random phase against the daemon's ticks.
        std::thread::sleep(Duration::from_nanos(SETTLE_NS + rng % TICK_NS));
        session.check()?;
        setpoint = -setpoint;
        let stamp = monotonic_ns();
        command(&mut monitor, CommandRequest::set_heading(setpoint))?;
        // A setpoint above the measured heading turns to port: positive fin duty.
        steps.push((stamp, if setpoint > 0.0 { 1 } else { -1 }));
    }
    std::thread::sleep(Duration::from_nanos(SETTLE_NS));
    command(&mut monitor, CommandRequest::set_heading(0.0))?;
    let (ticks, weave) = weave_ticks(session, &mut monitor, sizes)?;
    Ok(Driven {
        steps,
        ticks,
        steady,
        weave,
    })
}

/// The pipeline phase: the IMU weaves for `sizes.pipeline_s`; every tick's record and the
/// line's traffic meanwhile (bytes/s host → driver, driver → host).
fn weave_ticks(
    session: &mut Session,
    monitor: &mut MonitorBus<Ipc>,
    sizes: &Sizes,
) -> Result<(Vec<TickRecord>, (f64, f64)), String> {
    let stimulus = session.stimulus.clone();
    stimulus.weave.store(true, Ordering::Release);
    std::thread::sleep(Duration::from_millis(500));
    let mut ticks = Vec::with_capacity((sizes.pipeline_s * 120.0) as usize);
    let _ = monitor.states().map_err(|e| e.to_string())?;
    let w = stimulus.bytes();
    let until = std::time::Instant::now() + Duration::from_secs_f64(sizes.pipeline_s);
    while std::time::Instant::now() < until {
        for s in monitor.states().map_err(|e| e.to_string())? {
            if s.mode != Mode::HeadingHold as u32 {
                return Err(format!(
                    "the daemon left heading hold (mode {}, faults {:#x}); log:\n{}",
                    s.mode,
                    s.fault_flags,
                    session.daemon.log_tail()
                ));
            }
            ticks.push(TickRecord::from_state(&s));
        }
        session.check()?;
        std::thread::sleep(Duration::from_millis(10));
    }
    Ok((ticks, rate_since(&stimulus, w)))
}

/// The wake-up mode that is not `wake`.
fn other(wake: Wake) -> Wake {
    match wake {
        Wake::ImuEvent => Wake::Grid,
        Wake::Grid => Wake::ImuEvent,
    }
}

/// `loop.wake = wake` in a bench config.
fn set_wake(t: &mut toml::Table, wake: Wake) {
    super::daemon::set(
        t,
        &["loop"],
        "wake",
        toml::Value::String(wake.name().into()),
    );
}

/// One footprint window: a scomberd with sim.toml's rates (and `wake`, if given) in heading
/// hold against the bench's weaving plant (link up, IMU 100 Hz) for `sizes.pipeline_s`.
fn footprint_window(
    scomberd: &Path,
    sizes: &Sizes,
    wake: Option<Wake>,
) -> Result<(Wake, Vec<Row>), String> {
    let mut session = Session::start(scomberd, "foot", |t| {
        if let Some(w) = wake {
            set_wake(t, w);
        }
    })?;
    let wake = session.cfg.control_loop.wake;
    let result = (|| -> Result<Vec<Row>, String> {
        let mut monitor = session.hold()?;
        session.stimulus.weave.store(true, Ordering::Release);
        let probe = Footprint::start(session.daemon.pid())?;
        let state_wait = Duration::from_secs(2);
        let first = session.daemon.wait_for_state(&mut monitor, state_wait)?;
        let until = std::time::Instant::now() + Duration::from_secs_f64(sizes.pipeline_s);
        while std::time::Instant::now() < until {
            session.check()?;
            std::thread::sleep(Duration::from_millis(50));
        }
        let last = session.daemon.wait_for_state(&mut monitor, state_wait)?;
        let mut rows = probe.finish(&format!(
            "loop.wake = {}, {} Hz control, {} Hz state, IMU 100 Hz weaving, link up",
            wake.name(),
            session.cfg.ngc.rates.control_hz,
            session.cfg.bus.state_rate_hz
        ));
        // How many ticks the CPU share paid for (the states' own count and stamps).
        let ticks = last.loop_count.saturating_sub(first.loop_count) as f64;
        let span_s = last.stamp_ns.saturating_sub(first.stamp_ns) as f64 * 1e-9;
        if let Some(cpu) = rows.first_mut() {
            cpu.note = format!("{}; {:.1} ticks/s (loop_count)", cpu.note, ticks / span_s);
        }
        Ok(rows)
    })();
    let frames = session.end();
    let rows = result?;
    frames?;
    Ok((wake, rows))
}

/// The footprint rows: CPU share and memory of scomberd in its default wake-up mode against
/// the 100 Hz ticker, then its CPU share in the other mode against the default's.
pub fn footprint(scomberd: &Path, sizes: &Sizes) -> Result<Vec<Row>, String> {
    let (wake, mut rows) = footprint_window(scomberd, sizes, None)?;
    let (other_wake, other_rows) = footprint_window(scomberd, sizes, Some(other(wake)))?;
    if let (Some(default_cpu), Some(other_cpu)) = (rows.first().cloned(), other_rows.first()) {
        rows.push(Row {
            figure: format!(
                "scomberd CPU share, loop.wake = {} (otherwise the same)",
                other_wake.name()
            ),
            value: other_cpu.value,
            baseline_name: format!(
                "the same daemon, loop.wake = {} (the CPU share two rows above)",
                wake.name()
            ),
            baseline: default_cpu.value,
            unit: other_cpu.unit,
            note: other_cpu.note.clone(),
        });
    }
    Ok(rows)
}

/// The bench's daemon config for the sensor-to-actuator sessions.
fn s2a_config(t: &mut toml::Table) {
    super::daemon::set(
        t,
        &["ngc", "speed_loops", "fin"],
        "setpoint_rate_hz_s",
        toml::Value::Float(1e4),
    );
    // Every tick's state: the pipeline row needs each tick's input and output.
    super::daemon::set(t, &["bus"], "state_rate_hz", toml::Value::Float(100.0));
}

/// The pipeline phase alone on a daemon with `loop.wake = wake`.
fn pipeline_only(scomberd: &Path, sizes: &Sizes, wake: Wake) -> Result<PipelineOutcome, String> {
    let mut session = Session::start(scomberd, "s2a-other", |t| {
        s2a_config(t);
        set_wake(t, wake);
    })?;
    let ticks = session
        .hold()
        .and_then(|mut monitor| weave_ticks(&mut session, &mut monitor, sizes));
    let frames = session.end();
    let (ticks, _) = ticks?;
    Ok(pipeline_latencies(&frames?, &ticks))
}

/// The pipeline row's note: the mode, the split, the bookkeeping.
fn pipeline_note(wake: Wake, pipe: &PipelineOutcome) -> String {
    let median = |v: &[f64]| summarize(v).map_or(f64::NAN, |s| s.p50);
    let p99 = |v: &[f64]| summarize(v).map_or(f64::NAN, |s| s.p99);
    format!(
        "loop.wake = {}; weaving IMU, AHRS period 10.037 ms; sample → tick p50 {:.0} / p99 {:.0} µs, tick → last byte p50 {:.0} / p99 {:.0} µs; {} ticks unchanged (no frame), {} frames missing, {} ticks after a state gap and {} reusing the previous tick's sample skipped; 100 µs pty polling",
        wake.name(),
        median(&pipe.wait_us),
        p99(&pipe.wait_us),
        median(&pipe.tick_to_frame_us),
        p99(&pipe.tick_to_frame_us),
        pipe.unchanged,
        pipe.missing,
        pipe.gaps,
        pipe.repeats
    )
}

/// Rows: the serial line's traffic, the pipeline to actuator in both wake-up modes, command to
/// actuator, and the daemon's own sample → tick in both modes.
pub fn run(scomberd: &Path, sizes: &Sizes) -> Result<Vec<Row>, String> {
    let mut session = Session::start(scomberd, "s2a", s2a_config)?;
    let driven = drive(&mut session, sizes);
    let cfg = session.cfg.clone();
    let frames = session.end();
    let driven = driven?;
    let frames = frames?;
    let wake = cfg.control_loop.wake;
    let other_wake = other(wake);
    let pipe_other = pipeline_only(scomberd, sizes, other_wake)?;
    let baseline = Value::Dist(loop_plus_wire());
    let baseline_name = "one control period + one 9-byte frame at 115200 8N1".to_string();
    let cmd = command_latencies(&frames, &driven.steps);
    let pipe = pipeline_latencies(&frames, &driven.ticks);
    let (event, grid) = match wake {
        Wake::ImuEvent => (&pipe, &pipe_other),
        Wake::Grid => (&pipe_other, &pipe),
    };
    let budget = LineBudget::compute(&cfg.link, cfg.ngc.rates.control_hz);
    let budget_bytes_s = budget.host_to_driver_bit_s / BITS_PER_BYTE;
    let line = |figure: &str, (host, driver): (f64, f64)| {
        Row {
        figure: figure.into(),
        value: Value::Scalar(host),
        baseline_name: "the link's worst case (LineBudget: both channels every tick, refresh, keep-alive, telemetry Gets)".into(),
        baseline: Value::Scalar(budget_bytes_s),
        unit: "B/s host → driver",
        note: format!(
            "{}; driver → host {driver:.0} B/s; packet serial with checksums, 8N1",
            baud_shares(host)
        ),
    }
    };
    let rows = vec![
        line(
            "serial line traffic, steady hold (on heading, gyro 0)",
            driven.steady,
        ),
        line(
            "serial line traffic, in a turn (the weave: fin duty changes every tick)",
            driven.weave,
        ),
        Row {
            figure: format!("IMU sample published → the tick that first used it → last byte of that tick's fin frame (loop.wake = {}, the default)", wake.name()),
            value: Value::dist(&pipe.latencies_us),
            baseline_name: baseline_name.clone(),
            baseline,
            unit: "µs",
            note: pipeline_note(wake, &pipe),
        },
        Row {
            figure: format!("the same pipeline, loop.wake = {}", other_wake.name()),
            value: Value::dist(&pipe_other.latencies_us),
            baseline_name: format!("loop.wake = {} (the row above)", wake.name()),
            baseline: Value::dist(&pipe.latencies_us),
            unit: "µs",
            note: pipeline_note(other_wake, &pipe_other),
        },
        Row {
            figure: "heading setpoint step by command (±0.5 rad, IMU steady) → last byte of the first fin frame with the new sign".into(),
            value: Value::dist(&cmd.latencies_us),
            baseline_name,
            baseline,
            unit: "µs",
            note: format!(
                "loop.wake = {}; {} steps, {} timed out (> 2 s), {} not settled; stamp just before the command is sent (bus, next tick, heading control, fin speed loop at its fastest ramp, link thread)",
                wake.name(),
                driven.steps.len(),
                cmd.timeouts,
                cmd.unsettled
            ),
        },
        Row {
            figure: "IMU sample published → the scomberd tick that first used it (its state's stamp), loop.wake = imu_event".into(),
            value: Value::dist(&event.wait_us),
            baseline_name: "the same daemon and AHRS, loop.wake = grid (fixed 100 Hz grid)".into(),
            baseline: Value::dist(&grid.wait_us),
            unit: "µs",
            note: format!(
                "the pipeline rows' sample → tick part; ticks that first used a sample with a frame: {} (event), {} (grid); ticks reusing the previous tick's sample: {} (event), {} (grid); both daemons sim.toml's [realtime] (normal scheduler, 1 ns slack)",
                event.wait_us.len(),
                grid.wait_us.len(),
                event.repeats,
                grid.repeats
            ),
        },
    ];
    Ok(rows)
}

/// `bytes_s` host → driver as a share of each baud rate the driver supports (8N1).
fn baud_shares(bytes_s: f64) -> String {
    let shares: Vec<String> = BaudRate::ALL
        .iter()
        .map(|b| {
            let bits = f64::from(b.bits_per_s());
            format!(
                "{} {:.1} %",
                b.bits_per_s(),
                bytes_s * BITS_PER_BYTE / bits * 100.0
            )
        })
        .collect();
    format!("share of the line at {} baud", shares.join(", "))
}

/// The bound of a sample that just missed a tick: one control period + the frame's wire time.
fn loop_plus_wire() -> Summary {
    let v = TICK_NS as f64 * 1e-3 + FRAME_WIRE_US;
    Summary {
        n: 1,
        p50: v,
        p99: v,
        max: v,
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

    fn f(at_ns: u64, value: i16) -> FinFrame {
        FinFrame { at_ns, value }
    }

    #[test]
    fn command_steps_are_timed_to_the_first_frame_of_the_new_sign() {
        let frames = [f(100, 500), f(1_000, 600), f(5_000, -30), f(9_000, -400)];
        let out = command_latencies(
            &frames,
            &[
                (2_000, -1), // positive before: 3 µs to the -30 frame
                (6_000, -1), // already negative: not settled
                (10_000, 1), // no positive frame follows: timeout
            ],
        );
        assert_eq!(out.latencies_us, [3.0]);
        assert_eq!((out.unsettled, out.timeouts), (1, 1));
    }

    fn tick(seq: u64, tick_ns: u64, imu_seq: u64, imu_ns: u64, v: i16) -> TickRecord {
        TickRecord {
            state_sequence: seq,
            tick_ns,
            imu_sequence: imu_seq,
            imu_stamp_ns: imu_ns,
            fin_value: v,
        }
    }

    #[test]
    fn the_pipeline_times_first_uses_to_their_own_frame_only() {
        let ms = 1_000_000;
        let frames = [
            f(10 * ms + 50_000, 100),
            f(20 * ms + 60_000, 200),
            // tick 4's 300 was replaced by tick 5's 310 before it went out
            f(50 * ms + 40_000, 310),
        ];
        let ticks = [
            tick(1, 10 * ms, 1, 7 * ms, 100),
            tick(2, 20 * ms, 2, 17 * ms, 200), // first use: 3.06 ms
            tick(3, 30 * ms, 2, 17 * ms, 200), // same sample again: a repeat
            tick(4, 40 * ms, 3, 37 * ms, 300), // its frame never came: missing
            tick(5, 50 * ms, 4, 47 * ms, 310), // first use: 3.04 ms
            tick(7, 70 * ms, 6, 67 * ms, 310), // gap in the states
            tick(8, 80 * ms, 7, 77 * ms, 310), // unchanged value: no frame
        ];
        let out = pipeline_latencies(&frames, &ticks);
        assert_eq!(out.latencies_us, [3060.0, 3040.0]);
        assert_eq!(out.wait_us, [3000.0, 3000.0]);
        assert_eq!(out.tick_to_frame_us, [60.0, 40.0]);
        assert_eq!(
            (out.gaps, out.repeats, out.missing, out.unchanged),
            (1, 1, 1, 1)
        );
    }
}
