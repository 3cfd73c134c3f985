//! scomberd's failsafes with the daemon as a real process:
//! it starts, publishes, answers commands, reacts to each failsafe and shuts down cleanly.
//!
//! No plant process: the test plays the hardware itself ([`scomber_rig::hardware::Hardware`]:
//! emulated Sabertooth behind a pty, ideal-motor counter files, IMU at 100 Hz) and reads the
//! motor commands off the wire. Each test has its own bus prefix and paths (see `scomber_rig`).
//!
//! Bounds: every wait is bounded by a configured timeout (imu_stale_s, frozen_s, the link's
//! telemetry/reply/backoff times) plus [`SLACK`] for a loaded 2-core machine; the only time
//! asserted is the "exit within one second" after SIGTERM (plus [`SIGNAL_SLACK`]).

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use std::time::{Duration, Instant};

use scomber_daemon::bus::messages::{CommandKind, EventKind};
use scomber_daemon::bus::{CommandRequest, Event, VehicleState};
use scomber_daemon::ngc::config::Reaction;
use scomber_daemon::service::config::DaemonConfig;
use scomber_daemon::time::monotonic_ns;
use scomber_daemon::vocabulary::{Fault, FinDirection, LinkState, Mode, RejectReason};
use scomber_rig::Rig;
use scomber_rig::hardware::{CounterFile, Hardware, WireDuty};

/// Scheduling allowance added to every configured bound (the daemon, the player and this test
/// are ordinary processes on a shared 2-core box).
const SLACK: Duration = Duration::from_millis(1500);
/// Allowance over the one second from SIGTERM to exit.
const SIGNAL_SLACK: Duration = Duration::from_millis(500);
/// Time the fins may take to reach the feathered park once disengaged (a crank turn at the
/// parking speed is well under this on the ideal motors).
const PARK_TIME: Duration = Duration::from_secs(2);
/// Cruise commanded by the tests, BL/s.
const CRUISE_BL_S: f64 = 0.25;
/// Heading setpoint, rad; the published heading stays 0, so the fin drive engages (port).
const SETPOINT_RAD: f64 = 0.5;
/// A duty on the wire counts as "running" above this.
const RUNNING_DUTY: f64 = 0.02;
/// Every bus round-trip.
const COMMAND_TIMEOUT: Duration = Duration::from_secs(5);

/// One test's daemon and hardware. The daemon is killed first (field order), then the player.
struct Fixture {
    rig: Rig,
    hw: Hardware,
    cfg: DaemonConfig,
}

impl Fixture {
    fn start(tag: &str) -> Fixture {
        let rig = Rig::new(tag);
        let cfg = scomber_plant::hil::SimConfig::load(&rig.config)
            .expect("rig config is valid")
            .daemon;
        let hw = Hardware::start(&rig);
        let mut f = Fixture { rig, hw, cfg };
        f.rig.start_daemon();
        f
    }

    fn imu_stale(&self) -> Duration {
        Duration::from_secs_f64(self.cfg.ngc.navigation.imu_stale_s)
    }

    fn frozen(&self) -> Duration {
        Duration::from_secs_f64(self.cfg.ngc.encoders.fin.frozen_s)
    }

    /// One telemetry poll and its answer.
    fn telemetry(&self) -> Duration {
        let l = &self.cfg.link;
        Duration::from_millis(u64::from(l.telemetry_interval_ms) + u64::from(l.reply_timeout_ms))
    }

    /// Heading hold at [`CRUISE_BL_S`] towards [`SETPOINT_RAD`]; returns once both motors run
    /// on the wire.
    fn drive(&mut self) -> VehicleState {
        let t = monotonic_ns();
        self.rig
            .command(CommandRequest::set_speed(CRUISE_BL_S), COMMAND_TIMEOUT);
        self.rig
            .command(CommandRequest::set_heading(SETPOINT_RAD), COMMAND_TIMEOUT);
        let state = self.rig.wait_state(COMMAND_TIMEOUT, "heading hold", |s| {
            s.stamp_ns > t && s.mode() == Some(Mode::HeadingHold)
        });
        assert!(
            (state.heading_setpoint_rad - SETPOINT_RAD).abs() < 1e-9,
            "{state:?}"
        );
        assert!(
            (state.speed_setpoint_bl_s - CRUISE_BL_S).abs() < 1e-9,
            "{state:?}"
        );
        self.wait_wire(
            COMMAND_TIMEOUT,
            "fin and tail running on the wire",
            t,
            |fin, tail| {
                fin.is_some_and(|d| d.duty > RUNNING_DUTY)
                    && tail.is_some_and(|d| d.duty > RUNNING_DUTY)
            },
        );
        state
    }

    /// Waits until `pred(last fin frame, last tail frame)` holds, considering only frames read
    /// at or after `since_ns`.
    fn wait_wire(
        &mut self,
        timeout: Duration,
        what: &str,
        since_ns: u64,
        mut pred: impl FnMut(Option<WireDuty>, Option<WireDuty>) -> bool,
    ) {
        let end = Instant::now() + timeout;
        loop {
            let wire = self.hw.wire_since(since_ns);
            let last = |ch| wire.iter().rev().find(|w| w.channel == ch).copied();
            let (fin, tail) = (last(1), last(2));
            if pred(fin, tail) {
                return;
            }
            assert!(
                Instant::now() < end,
                "[{}] timed out after {timeout:?} waiting for {what}; wire fin {fin:?} tail {tail:?}; \
                 last state {:?}",
                self.rig.tag,
                self.rig.last_state
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Waits for a state stamped after `since_ns` with `fault` raised.
    fn wait_fault(&mut self, timeout: Duration, fault: Fault, since_ns: u64) -> VehicleState {
        self.rig
            .wait_state(timeout, &format!("fault {}", fault.name()), |s| {
                s.stamp_ns > since_ns && s.faults().contains(fault)
            })
    }

    /// Waits for a state stamped after `since_ns` with `fault` cleared.
    fn wait_cleared(&mut self, timeout: Duration, fault: Fault, since_ns: u64) -> VehicleState {
        self.rig
            .wait_state(timeout, &format!("fault {} cleared", fault.name()), |s| {
                s.stamp_ns > since_ns && !s.faults().contains(fault)
            })
    }

    /// All events so far (history on the first call), kept across calls.
    fn events(&mut self, seen: &mut Vec<Event>) -> Vec<Event> {
        seen.extend(self.rig.events());
        seen.clone()
    }

    /// Waits until an event of `kind` for `fault` (0 for non-fault events) has been received.
    fn wait_event(
        &mut self,
        timeout: Duration,
        seen: &mut Vec<Event>,
        pred: impl Fn(&Event) -> bool,
        what: &str,
    ) -> Event {
        let end = Instant::now() + timeout;
        loop {
            if let Some(e) = self.events(seen).into_iter().find(|e| pred(e)) {
                return e;
            }
            assert!(
                Instant::now() < end,
                "[{}] timed out after {timeout:?} waiting for event {what}; events {seen:?}",
                self.rig.tag
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

fn fault_event(kind: EventKind, fault: Fault) -> impl Fn(&Event) -> bool {
    move |e| e.kind() == Some(kind) && e.fault_bit == fault as u32
}

fn stopped(d: Option<WireDuty>) -> bool {
    d.is_some_and(|d| d.duty == 0.0)
}

fn running(d: Option<WireDuty>) -> bool {
    d.is_some_and(|d| d.duty.abs() > RUNNING_DUTY)
}

/// Asserts the IMU failsafe reaction: mode Failsafe, fins parked, tail stopped on the wire.
fn assert_imu_failsafe(f: &mut Fixture, fault: Fault, since_ns: u64) {
    let bound = f.imu_stale() + SLACK;
    let s = f.rig.wait_state(bound, "mode failsafe", |s| {
        s.stamp_ns > since_ns && s.faults().contains(fault) && s.mode() == Some(Mode::Failsafe)
    });
    assert_eq!(s.tail_duty, 0.0, "tail stopped in the state: {s:?}");
    f.wait_wire(bound, "tail duty 0 on the wire", since_ns, |_, tail| {
        stopped(tail)
    });
    f.wait_wire(
        bound + PARK_TIME,
        "fin parked: duty 0 on the wire",
        since_ns,
        |fin, tail| stopped(fin) && stopped(tail),
    );
    let s = f
        .rig
        .wait_state(bound + PARK_TIME, "fins parked in the state", |s| {
            s.stamp_ns > since_ns
                && s.fin_engaged == 0
                && s.fin_direction() == Some(FinDirection::Parked)
                && s.fin_duty == 0.0
        });
    assert_eq!(s.mode(), Some(Mode::Failsafe), "{s:?}");
    assert_eq!(s.tail_duty, 0.0, "{s:?}");
}

#[test]
fn starts_publishes_and_answers_commands() {
    let mut f = Fixture::start("start");
    // Sequence numbers increase from state to state.
    let first = f.rig.wait_state(COMMAND_TIMEOUT, "a state", |_| true);
    let later = f.rig.wait_state(COMMAND_TIMEOUT, "a later state", |s| {
        s.sequence > first.sequence + 5
    });
    assert!(later.stamp_ns > first.stamp_ns, "{first:?} {later:?}");
    assert_eq!(first.mode(), Some(Mode::Idle), "{first:?}");
    assert_eq!(first.link_state(), Some(LinkState::Up), "{first:?}");
    // Idle: the tail never runs; the fin motor may only turn to park the fins feathered
    // (from the crank angle at start), then stops.
    f.wait_wire(
        PARK_TIME + SLACK,
        "idle: both motors 0 on the wire",
        0,
        |fin, tail| stopped(fin) && stopped(tail),
    );
    assert!(
        f.hw.wire_since(0)
            .iter()
            .all(|w| w.channel == 1 || w.duty == 0.0),
        "the tail ran while idle: {:?}",
        f.hw.wire_since(0)
    );
    let s = f.rig.wait_state(COMMAND_TIMEOUT, "idle, fins parked", |s| {
        s.fin_engaged == 0 && s.fin_duty == 0.0 && s.tail_duty == 0.0
    });
    assert_eq!(s.mode(), Some(Mode::Idle), "{s:?}");
    // Commands accepted; both motors then run (fin to port: the heading is below the setpoint).
    let t = monotonic_ns();
    let s = f.drive();
    assert!(s.faults().is_empty(), "{s:?}");
    let fin = f.hw.last_duty(1).expect("a fin frame");
    assert!(
        fin.duty > 0.0,
        "fin forward (port) for a port turn: {fin:?}"
    );
    let s = f
        .rig
        .wait_state(COMMAND_TIMEOUT, "state shows the drive", |s| {
            s.stamp_ns > t && s.fin_duty > RUNNING_DUTY && s.tail_duty > RUNNING_DUTY
        });
    assert_eq!(s.fin_direction(), Some(FinDirection::Port), "{s:?}");
    // The loop closes through the encoders: measured motor speeds follow the commands.
    let s = f.rig.wait_state(COMMAND_TIMEOUT, "measured speeds", |s| {
        s.fin_motor_hz_measured > 0.5 && s.tail_hz_measured > 0.1
    });
    assert!(
        s.battery_v > 11.0 && s.battery_v < 13.0,
        "battery read back: {s:?}"
    );
}

#[test]
fn imu_stale_parks_fins_and_stops_tail() {
    let mut f = Fixture::start("imu-stale");
    let mut seen = Vec::new();
    f.drive();
    let t = monotonic_ns();
    f.hw.set(|c| c.imu_on = false);
    let s = f.wait_fault(f.imu_stale() + SLACK, Fault::ImuStale, t);
    assert!(!s.faults().contains(Fault::ImuInvalid), "{s:?}");
    assert_imu_failsafe(&mut f, Fault::ImuStale, t);
    f.wait_event(
        SLACK,
        &mut seen,
        fault_event(EventKind::FaultRaised, Fault::ImuStale),
        "imu-stale raised",
    );
    f.wait_event(
        SLACK,
        &mut seen,
        |e| e.kind() == Some(EventKind::ModeChanged) && e.new_value == Mode::Failsafe as i64,
        "mode changed to failsafe",
    );
    // Leaving failsafe for heading hold is refused while the IMU is stale.
    let reply = f
        .rig
        .try_command(CommandRequest::set_mode(Mode::HeadingHold), COMMAND_TIMEOUT)
        .expect("reply");
    assert!(!reply.is_accepted(), "{:?}", reply.message());
    assert_eq!(
        reply.reason(),
        Some(RejectReason::FaultActive),
        "{}",
        reply.message()
    );
    // IMU back: the fault clears, the mode stays failsafe (only an operator leaves it).
    let t = monotonic_ns();
    f.hw.set(|c| c.imu_on = true);
    let s = f.wait_cleared(f.imu_stale() + SLACK, Fault::ImuStale, t);
    assert_eq!(s.mode(), Some(Mode::Failsafe), "{s:?}");
    f.wait_event(
        SLACK,
        &mut seen,
        fault_event(EventKind::FaultCleared, Fault::ImuStale),
        "imu-stale cleared",
    );
}

#[test]
fn imu_invalid_parks_fins_and_stops_tail() {
    let mut f = Fixture::start("imu-invalid");
    let mut seen = Vec::new();
    f.drive();
    let t = monotonic_ns();
    f.hw.set(|c| c.imu_valid = false);
    let s = f.wait_fault(f.imu_stale() + SLACK, Fault::ImuInvalid, t);
    assert!(
        !s.faults().contains(Fault::ImuStale),
        "samples still arrive: {s:?}"
    );
    assert_imu_failsafe(&mut f, Fault::ImuInvalid, t);
    f.wait_event(
        SLACK,
        &mut seen,
        fault_event(EventKind::FaultRaised, Fault::ImuInvalid),
        "imu-invalid raised",
    );
    let t = monotonic_ns();
    f.hw.set(|c| c.imu_valid = true);
    f.wait_cleared(f.imu_stale() + SLACK, Fault::ImuInvalid, t);
}

#[test]
fn fin_encoder_frozen_stops_the_fin_motor_only() {
    let mut f = Fixture::start("enc-frozen");
    let mut seen = Vec::new();
    f.drive();
    let t = monotonic_ns();
    f.hw.set(|c| c.freeze[0] = true);
    let bound = f.frozen() + SLACK;
    let s = f.wait_fault(bound, Fault::FinEncoderFrozen, t);
    assert!(!s.faults().contains(Fault::TailEncoderFrozen), "{s:?}");
    f.wait_wire(bound, "fin 0, tail running on the wire", t, |fin, tail| {
        stopped(fin) && running(tail)
    });
    let s = f.rig.wait_state(bound, "fin stopped in the state", |s| {
        s.stamp_ns > t && s.fin_duty == 0.0
    });
    assert!(s.tail_duty > RUNNING_DUTY, "tail keeps running: {s:?}");
    assert_eq!(
        s.mode(),
        Some(Mode::HeadingHold),
        "configured stop_motor, not failsafe: {s:?}"
    );
    assert!(
        s.faults().contains(Fault::FinEncoderFrozen),
        "latched: {s:?}"
    );
    f.wait_event(
        SLACK,
        &mut seen,
        fault_event(EventKind::FaultRaised, Fault::FinEncoderFrozen),
        "fin-encoder-frozen raised",
    );
    // Still stopped a while later (latched, not a one-off).
    let later = monotonic_ns();
    f.wait_wire(bound, "fin still 0 on the wire", later, |fin, tail| {
        stopped(fin) && running(tail)
    });
}

#[test]
fn fin_encoder_unreadable_stops_the_fin_motor() {
    let mut f = Fixture::start("enc-read");
    let mut seen = Vec::new();
    f.drive();
    let bound = f.frozen() + SLACK;
    for (what, file) in [
        ("deleted", CounterFile::Missing),
        ("garbage", CounterFile::Garbage),
    ] {
        let t = monotonic_ns();
        f.hw.set(|c| c.files[0] = file);
        let s = f.wait_fault(bound, Fault::FinEncoderRead, t);
        assert!(
            !s.faults().contains(Fault::TailEncoderRead),
            "{what}: {s:?}"
        );
        f.wait_wire(
            bound,
            &format!("{what}: fin 0 on the wire"),
            t,
            |fin, tail| stopped(fin) && running(tail),
        );
        f.wait_event(
            SLACK,
            &mut seen,
            |e| fault_event(EventKind::FaultRaised, Fault::FinEncoderRead)(e) && e.stamp_ns > t,
            &format!("{what}: fin-encoder-read raised"),
        );
        // Readable again: the fault clears and the fin drive resumes.
        let t = monotonic_ns();
        f.hw.set(|c| c.files[0] = CounterFile::Count);
        f.wait_cleared(bound, Fault::FinEncoderRead, t);
        f.wait_wire(
            bound + COMMAND_TIMEOUT,
            &format!("{what}: fin running again"),
            t,
            |fin, _| running(fin),
        );
    }
}

#[test]
fn battery_low_raises_fault_and_takes_configured_action() {
    let mut f = Fixture::start("battery");
    let mut seen = Vec::new();
    f.drive();
    let low_v = f.cfg.ngc.failsafe.battery_low_v - 1.5;
    let t = monotonic_ns();
    f.hw.set(|c| c.battery_v = low_v);
    let bound = 2 * f.telemetry() + SLACK;
    let s = f.wait_fault(bound, Fault::BatteryLow, t);
    assert!((s.battery_v - low_v).abs() < 0.2, "battery read back {s:?}");
    f.wait_event(
        SLACK,
        &mut seen,
        fault_event(EventKind::FaultRaised, Fault::BatteryLow),
        "battery-low raised",
    );
    match f.cfg.ngc.failsafe.battery_low {
        Reaction::Failsafe => {
            let s = f.rig.wait_state(bound, "mode failsafe", |s| {
                s.stamp_ns > t && s.mode() == Some(Mode::Failsafe)
            });
            assert!(s.faults().contains(Fault::BatteryLow), "{s:?}");
            f.wait_wire(bound + PARK_TIME, "motors 0 on the wire", t, |fin, tail| {
                stopped(fin) && stopped(tail)
            });
            // Leaving failsafe for a moving mode is refused while the battery is low.
            let reply = f
                .rig
                .try_command(CommandRequest::set_mode(Mode::HeadingHold), COMMAND_TIMEOUT)
                .expect("reply");
            assert!(
                !reply.is_accepted(),
                "moving with a low battery: {}",
                reply.message()
            );
            assert_eq!(
                reply.reason(),
                Some(RejectReason::FaultActive),
                "{}",
                reply.message()
            );
        }
        Reaction::Warn => {
            let s = f.rig.wait_state(bound, "a later state", |s| s.stamp_ns > t);
            assert_eq!(s.mode(), Some(Mode::HeadingHold), "warn only: {s:?}");
        }
    }
    // Recharged above threshold + hysteresis: cleared.
    let t = monotonic_ns();
    f.hw.set(|c| c.battery_v = 12.0);
    f.wait_cleared(bound, Fault::BatteryLow, t);
}

#[test]
fn link_down_is_flagged_and_recovers() {
    let mut f = Fixture::start("link");
    let mut seen = Vec::new();
    f.drive();
    let l = &f.cfg.link;
    let down_bound =
        Duration::from_millis(u64::from(l.keepalive_interval_ms) + u64::from(l.reply_timeout_ms))
            + SLACK;
    let up_bound = Duration::from_millis(2 * u64::from(l.reconnect_backoff_max_ms)) + SLACK;
    let t = monotonic_ns();
    f.hw.set(|c| c.port_present = false);
    let s = f.wait_fault(down_bound, Fault::LinkDown, t);
    assert_ne!(s.link_state(), Some(LinkState::Up), "{s:?}");
    f.wait_event(
        SLACK,
        &mut seen,
        fault_event(EventKind::FaultRaised, Fault::LinkDown),
        "link-down raised",
    );
    // Plugged back in: link up, fault cleared, the motors commanded again.
    let t = monotonic_ns();
    f.hw.set(|c| c.port_present = true);
    let s = f
        .rig
        .wait_state(up_bound, "link up, link-down cleared", |s| {
            s.stamp_ns > t
                && s.link_state() == Some(LinkState::Up)
                && !s.faults().contains(Fault::LinkDown)
        });
    assert!(s.faults().is_empty(), "{s:?}");
    f.wait_event(
        SLACK,
        &mut seen,
        fault_event(EventKind::FaultCleared, Fault::LinkDown),
        "link-down cleared",
    );
    f.wait_event(
        SLACK,
        &mut seen,
        |e| e.kind() == Some(EventKind::LinkStateChanged) && e.new_value == LinkState::Up as i64,
        "link state up",
    );
    f.wait_wire(
        COMMAND_TIMEOUT,
        "motors running after reconnect",
        t,
        |fin, tail| running(fin) && running(tail),
    );
}

#[test]
fn bad_commands_are_rejected_and_change_nothing() {
    let mut f = Fixture::start("bad-cmd");
    let before = f.drive();
    let max_bl_s = 10.0; // far above any configured cruise map
    let mut unknown_mode = CommandRequest::set_mode(Mode::Idle);
    unknown_mode.mode = 99;
    let unknown_kind = CommandRequest {
        kind: 99,
        ..CommandRequest::stop()
    };
    assert!(CommandKind::from_u32(99).is_none());
    let cases = [
        (
            "NaN heading",
            CommandRequest::set_heading(f64::NAN),
            RejectReason::NotFinite,
        ),
        (
            "infinite heading",
            CommandRequest::set_heading(f64::INFINITY),
            RejectReason::NotFinite,
        ),
        (
            "infinite speed",
            CommandRequest::set_speed(f64::INFINITY),
            RejectReason::NotFinite,
        ),
        (
            "NaN speed",
            CommandRequest::set_speed(f64::NAN),
            RejectReason::NotFinite,
        ),
        (
            "speed too high",
            CommandRequest::set_speed(max_bl_s),
            RejectReason::OutOfRange,
        ),
        (
            "negative speed",
            CommandRequest::set_speed(-0.1),
            RejectReason::OutOfRange,
        ),
        (
            "heading out of range",
            CommandRequest::set_heading(1e6),
            RejectReason::OutOfRange,
        ),
        ("unknown mode", unknown_mode, RejectReason::Malformed),
        (
            "unknown command kind",
            unknown_kind,
            RejectReason::Malformed,
        ),
    ];
    for (what, request, reason) in cases {
        let reply = f.rig.try_command(request, COMMAND_TIMEOUT).expect("reply");
        assert!(!reply.is_accepted(), "{what} accepted: {}", reply.message());
        assert_eq!(reply.reason(), Some(reason), "{what}: {}", reply.message());
        assert!(!reply.message().is_empty(), "{what}: the reply says why");
        // A state published after the reply: setpoints and mode unchanged.
        let s = f
            .rig
            .wait_state(COMMAND_TIMEOUT, "a state after the reply", |s| {
                s.stamp_ns > reply.stamp_ns
            });
        assert_eq!(s.mode(), Some(Mode::HeadingHold), "{what}: {s:?}");
        assert_eq!(
            s.heading_setpoint_rad, before.heading_setpoint_rad,
            "{what}: {s:?}"
        );
        assert_eq!(
            s.speed_setpoint_bl_s, before.speed_setpoint_bl_s,
            "{what}: {s:?}"
        );
    }
    // Still driving.
    let t = monotonic_ns();
    f.wait_wire(COMMAND_TIMEOUT, "still running", t, |fin, tail| {
        running(fin) && running(tail)
    });
}

#[test]
fn sigterm_stops_motors_publishes_final_state_and_exits_zero() {
    let mut f = Fixture::start("sigterm");
    f.drive();
    let t = monotonic_ns();
    let sent = Instant::now();
    let daemon = f.rig.daemon.as_mut().expect("daemon");
    daemon.signal(libc::SIGTERM);
    let status = daemon
        .wait_exit(Duration::from_secs(1) + SIGNAL_SLACK)
        .expect("scomberd exits within 1 s of SIGTERM");
    let took = sent.elapsed();
    eprintln!("[sigterm] exit {status} after {took:?}");
    assert!(status.success(), "exit status {status}");
    // Stop frames for both channels after the signal; nothing else after them.
    f.wait_wire(
        Duration::from_secs(1),
        "stop on the wire",
        t,
        |fin, tail| stopped(fin) && stopped(tail),
    );
    // The final state: mode Idle, published after the signal.
    let s = f
        .rig
        .wait_state(Duration::from_secs(1), "final state with mode idle", |s| {
            s.stamp_ns > t && s.mode() == Some(Mode::Idle)
        });
    assert_eq!(s.fin_duty, 0.0, "{s:?}");
    assert_eq!(s.tail_duty, 0.0, "{s:?}");
    // Every commanded field says stopped, not what was asked before the signal.
    assert_eq!(s.fin_motor_hz_commanded, 0.0, "{s:?}");
    assert_eq!(s.tail_hz_commanded, 0.0, "{s:?}");
    assert_eq!((s.fin_engaged, s.fin_direction), (0, 0), "{s:?}");
}

/// The stall: scomberd SIGSTOPped for 300 ms (longer than `rates.max_step_s`) while the
/// fin runs forward at +1 Hz. On the wire the fin channel never goes negative afterwards, the
/// motors keep running, and loop-overrun is raised (reaction `warn` in configs/ngc.toml).
#[test]
fn a_sigstopped_daemon_does_not_reverse_the_fin_and_raises_loop_overrun() {
    let mut f = Fixture::start("sigstop");
    let stall = Duration::from_millis(300);
    assert!(stall.as_secs_f64() > f.cfg.ngc.rates.max_step_s);
    let t = monotonic_ns();
    f.rig
        .command(CommandRequest::manual(1.0, 1.0), COMMAND_TIMEOUT);
    f.wait_wire(
        COMMAND_TIMEOUT,
        "fin forward and tail running",
        t,
        |fin, tail| fin.is_some_and(|d| d.duty > RUNNING_DUTY) && running(tail),
    );
    // The speed loops settle on the ideal motors.
    std::thread::sleep(Duration::from_secs(1));
    let stalled_ns = monotonic_ns();
    let daemon = f.rig.daemon.as_mut().expect("daemon");
    daemon.signal(libc::SIGSTOP);
    std::thread::sleep(stall);
    daemon.signal(libc::SIGCONT);
    let mut seen = Vec::new();
    f.wait_event(
        SLACK,
        &mut seen,
        fault_event(EventKind::FaultRaised, Fault::LoopOverrun),
        "loop-overrun raised",
    );
    // A second of the loop after the stall.
    std::thread::sleep(Duration::from_secs(1));
    let fin: Vec<f64> =
        f.hw.wire_since(stalled_ns)
            .iter()
            .filter(|w| w.channel == 1)
            .map(|w| w.duty)
            .collect();
    let min = fin.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(
        !fin.is_empty() && min >= 0.0,
        "fin reversed on the wire after the stall: min duty {min} over {} frames",
        fin.len()
    );
    let t = monotonic_ns();
    f.wait_wire(
        COMMAND_TIMEOUT,
        "still running after the stall",
        t,
        |fin, tail| running(fin) && running(tail),
    );
}
