//! Across processes: `scomber-plant hil` and `scomberd` as real processes over the pty
//! and shared memory, each test on its own bus prefix and paths (see `scomber_rig`).
//!
//! Bounds: every wait is bounded; the only time bound asserted is the serial-timeout stop,
//! derived from the configured `link.serial_timeout_ms` plus one truth period and one plant
//! tick, plus [`SCHEDULING_SLACK`] for a loaded machine (the plant and this test are ordinary
//! processes on a shared 2-core box).

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use std::f64::consts::FRAC_PI_2;
use std::time::Duration;

use scomber_daemon::bus::CommandRequest;
use scomber_daemon::bus::messages::link_state_from_u32;
use scomber_daemon::time::monotonic_ns;
use scomber_daemon::vocabulary::{LinkState, Mode};
use scomber_rig::{Rig, angle_diff, wait_until};

/// Heading tolerance for "reached", rad (5°, the band the step-response study settles into).
const REACHED_RAD: f64 = 5.0 * std::f64::consts::PI / 180.0;
/// Longest a 60–90° turn at 0.25 BL/s may take here (measured ~6–8 s on a loaded machine).
const TURN_TIMEOUT: Duration = Duration::from_secs(40);
/// Allowance for the OS scheduling the plant late on a loaded machine.
const SCHEDULING_SLACK: Duration = Duration::from_millis(150);
const CRUISE_BL_S: f64 = 0.25;

/// Commands cruise and `target_rad`; returns once the daemon's estimate and the truth are
/// both within 5° of it.
fn turn_to(rig: &mut Rig, target_rad: f64) {
    let commanded_ns = monotonic_ns();
    rig.command(
        CommandRequest::set_speed(CRUISE_BL_S),
        Duration::from_secs(5),
    );
    rig.command(
        CommandRequest::set_heading(target_rad),
        Duration::from_secs(5),
    );
    let state = rig.wait_state(TURN_TIMEOUT, "the daemon's heading at the setpoint", |s| {
        s.stamp_ns > commanded_ns
            && s.mode() == Some(Mode::HeadingHold)
            && angle_diff(s.heading_setpoint_rad, target_rad).abs() < 1e-6
            && angle_diff(s.heading_rad, target_rad).abs() < REACHED_RAD
    });
    assert!(
        (state.speed_setpoint_bl_s - CRUISE_BL_S).abs() < 1e-9,
        "{state:?}"
    );
    let truth = rig.wait_truth(
        Duration::from_secs(10),
        "the true heading at the setpoint",
        |t| {
            t.stamp_ns > state.stamp_ns && angle_diff(t.heading_rad, target_rad).abs() < REACHED_RAD
        },
    );
    assert_eq!(truth.driver_timed_out, 0, "{truth:?}");
    eprintln!(
        "[{}] heading {:.1} deg reached: estimate after {:.2} s, truth after {:.2} s",
        rig.tag,
        target_rad.to_degrees(),
        (state.stamp_ns - commanded_ns) as f64 * 1e-9,
        (truth.stamp_ns - commanded_ns) as f64 * 1e-9
    );
}

/// Waits until the driver runs the tail motor for the daemon.
fn wait_tail_driven(rig: &mut Rig) {
    let started = monotonic_ns();
    rig.wait_truth(Duration::from_secs(10), "the tail motor driven", |t| {
        t.stamp_ns > started && t.driver_timed_out == 0 && t.tail_duty > 0.05
    });
}

#[test]
fn a_commanded_heading_is_reached_on_the_bus_and_in_the_truth() {
    let mut rig = Rig::new("heading");
    rig.start_plant();
    rig.start_daemon();
    let start = rig.last_truth.expect("truth seen").heading_rad;
    assert!(start.abs() < REACHED_RAD, "starts near heading 0: {start}");
    turn_to(&mut rig, FRAC_PI_2);

    // The other emulated hardware, end to end: the driver's battery read-back (packet Get) and
    // the tail encoder's counter file both reach the daemon's state.
    let battery_v = scomber_plant::hil::SimConfig::load(&rig.config)
        .expect("config")
        .plant
        .battery_v;
    let later = rig.wait_state(
        Duration::from_secs(5),
        "battery and tail encoder in the state",
        |s| (s.battery_v - battery_v).abs() < 0.11 && s.tail_hz_measured > 0.3,
    );

    // Each state names the plant's IMU sample its tick used: one taken before the state, and
    // newer samples in later states.
    let first = rig.wait_state(Duration::from_secs(5), "a state", |s| {
        s.stamp_ns > later.stamp_ns
    });
    let second = rig.wait_state(
        Duration::from_secs(5),
        "a state with a newer IMU sample",
        |s| s.imu_sequence_used > first.imu_sequence_used,
    );
    for s in [&first, &second] {
        assert!(
            s.imu_sequence_used > 0 && s.imu_stamp_used_ns > 0 && s.imu_stamp_used_ns <= s.stamp_ns,
            "{s:?}"
        );
    }
    assert!(
        second.imu_stamp_used_ns > first.imu_stamp_used_ns,
        "{second:?}"
    );

    // Clean stops: scomberd on SIGTERM stops the motors itself (no serial timeout needed) and
    // exits 0; the plant on SIGINT removes its pty link and counter files and exits 0.
    let daemon = rig.daemon.as_mut().expect("daemon running");
    let term_ns = monotonic_ns();
    daemon.signal(libc::SIGTERM);
    let status = daemon
        .wait_exit(Duration::from_secs(5))
        .expect("scomberd stops on SIGTERM");
    assert!(status.success(), "scomberd exit status {status}");
    rig.daemon = None;
    let stopped = rig.wait_truth(
        Duration::from_secs(5),
        "the motors stopped by scomberd",
        |t| t.stamp_ns > term_ns && t.fin_duty == 0.0 && t.tail_duty == 0.0,
    );
    assert!(
        stopped.since_last_frame_s < rig.serial_timeout.as_secs_f64(),
        "stopped by the daemon's stop command, before any serial timeout: {stopped:?}"
    );
    let plant = rig.plant.as_mut().expect("plant running");
    plant.signal(libc::SIGINT);
    let status = plant
        .wait_exit(Duration::from_secs(5))
        .expect("the plant stops on SIGINT");
    assert!(status.success(), "plant exit status {status}");
    rig.plant = None;
    assert!(std::fs::symlink_metadata(&rig.device).is_err());
    assert!(!rig.fin_count.exists() && !rig.tail_count.exists());
}

#[test]
fn killing_the_daemon_stops_the_motors_within_the_serial_timeout_and_a_restart_takes_over() {
    let mut rig = Rig::new("kill");
    rig.start_plant();
    rig.start_daemon();
    rig.command(
        CommandRequest::set_speed(CRUISE_BL_S),
        Duration::from_secs(5),
    );
    rig.command(CommandRequest::set_heading(0.0), Duration::from_secs(5));
    wait_tail_driven(&mut rig);

    let daemon = rig.daemon.as_mut().expect("daemon running");
    let kill_ns = monotonic_ns();
    daemon.signal(libc::SIGKILL);
    let status = daemon
        .wait_exit(Duration::from_secs(5))
        .expect("SIGKILL ends scomberd");
    assert!(!status.success());
    rig.daemon = None;
    let bound = rig.serial_timeout + rig.truth_period + rig.plant_step + SCHEDULING_SLACK;
    let stopped = rig.wait_truth(
        bound + Duration::from_secs(5),
        "the driver's serial timeout",
        |t| t.stamp_ns > kill_ns && t.driver_timed_out == 1,
    );
    assert_eq!(
        (stopped.fin_duty, stopped.tail_duty),
        (0.0, 0.0),
        "{stopped:?}"
    );
    let after = Duration::from_nanos(stopped.stamp_ns - kill_ns);
    eprintln!(
        "[kill] motors stopped {after:?} after SIGKILL (serial timeout {:?}, last frame {:.3} s before)",
        rig.serial_timeout, stopped.since_last_frame_s
    );
    assert!(
        after <= bound,
        "motors stopped {after:?} after the kill; allowed {bound:?} (serial timeout {:?})",
        rig.serial_timeout
    );
    assert!(
        stopped.since_last_frame_s >= rig.serial_timeout.as_secs_f64(),
        "stopped by silence, not by a command: {stopped:?}"
    );
    assert!(stopped.driver_serial_timeouts >= 1);

    // A new daemon takes over: link up, commands accepted, motors driven, heading control.
    rig.start_daemon();
    let here = rig.last_truth.expect("truth").heading_rad;
    let target = scomber_plant::physics::imu::wrap_pi(here + 60f64.to_radians());
    rig.command(
        CommandRequest::set_mode(Mode::HeadingHold),
        Duration::from_secs(5),
    );
    turn_to(&mut rig, target);
    wait_tail_driven(&mut rig);
}

#[test]
fn the_pty_vanishing_and_returning_is_survived() {
    let mut rig = Rig::new("pty");
    rig.start_plant();
    rig.start_daemon();
    rig.command(
        CommandRequest::set_speed(CRUISE_BL_S),
        Duration::from_secs(5),
    );
    rig.command(CommandRequest::set_heading(0.0), Duration::from_secs(5));
    wait_tail_driven(&mut rig);

    // The plant goes away cleanly: exit 0, symlink and counter files gone.
    let plant = rig.plant.as_mut().expect("plant running");
    plant.signal(libc::SIGTERM);
    let status = plant
        .wait_exit(Duration::from_secs(5))
        .expect("the plant stops on SIGTERM");
    assert!(status.success(), "plant exit status {status}");
    rig.plant = None;
    assert!(
        std::fs::symlink_metadata(&rig.device).is_err(),
        "the pty symlink is removed"
    );
    assert!(!rig.fin_count.exists() && !rig.tail_count.exists());
    let gone_ns = monotonic_ns();
    rig.wait_state(
        Duration::from_secs(10),
        "the daemon noticing the line is gone",
        |s| s.stamp_ns > gone_ns && link_state_from_u32(s.link_state) != Some(LinkState::Up),
    );
    // Down long enough for several reconnect attempts (backoff from 100 ms: 100 + 200 + 400 +
    // 800 ms), each failing to open the missing device.
    std::thread::sleep(Duration::from_millis(1600));

    // The pty comes back (a new plant): the daemon reconnects and control resumes.
    rig.start_plant();
    let back_ns = monotonic_ns();
    rig.wait_state(Duration::from_secs(15), "the link back up", |s| {
        s.stamp_ns > back_ns && link_state_from_u32(s.link_state) == Some(LinkState::Up)
    });
    // The failed opens are said at warn, once for the one error they all had (not once per
    // attempt, and not only at debug level).
    let log = rig.daemon.as_ref().expect("daemon").log_tail(100_000);
    let open_warnings: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("WARN") && l.contains("(retrying with backoff)"))
        .collect();
    assert_eq!(
        open_warnings.len(),
        1,
        "one warning for the repeated open error, got:\n{}",
        open_warnings.join("\n")
    );
    rig.command(
        CommandRequest::set_mode(Mode::HeadingHold),
        Duration::from_secs(10),
    );
    turn_to(&mut rig, 60f64.to_radians());
    wait_tail_driven(&mut rig);
}

#[test]
fn the_serial_cable_pulled_and_plugged_while_the_plant_runs_is_survived() {
    let mut rig = Rig::new("cable");
    rig.start_plant();
    rig.start_daemon();
    rig.command(
        CommandRequest::set_speed(CRUISE_BL_S),
        Duration::from_secs(5),
    );
    rig.command(CommandRequest::set_heading(0.0), Duration::from_secs(5));
    wait_tail_driven(&mut rig);

    // Pull: the pty and its symlink vanish; the daemon's link goes down; with nobody talking
    // to it the driver's serial timeout stops the motors. IMU and counters carry on.
    let pulled_ns = monotonic_ns();
    rig.plant.as_ref().expect("plant").signal(libc::SIGUSR1);
    let device = rig.device.clone();
    wait_until(Duration::from_secs(5), "the pty symlink removed", || {
        std::fs::symlink_metadata(&device).is_err()
    });
    rig.wait_state(Duration::from_secs(10), "the daemon's link down", |s| {
        s.stamp_ns > pulled_ns && link_state_from_u32(s.link_state) != Some(LinkState::Up)
    });
    rig.wait_truth(Duration::from_secs(10), "the motors stopped", |t| {
        t.stamp_ns > pulled_ns && t.driver_timed_out == 1 && t.tail_duty == 0.0
    });

    // Plug: a new pty at the same path; the daemon reconnects and control resumes.
    let plugged_ns = monotonic_ns();
    rig.plant.as_ref().expect("plant").signal(libc::SIGUSR1);
    rig.wait_state(Duration::from_secs(15), "the link back up", |s| {
        s.stamp_ns > plugged_ns && link_state_from_u32(s.link_state) == Some(LinkState::Up)
    });
    rig.command(
        CommandRequest::set_mode(Mode::HeadingHold),
        Duration::from_secs(10),
    );
    let here = rig.last_truth.expect("truth").heading_rad;
    turn_to(
        &mut rig,
        scomber_plant::physics::imu::wrap_pi(here - 60f64.to_radians()),
    );
    wait_tail_driven(&mut rig);
}

#[test]
fn a_second_plant_on_the_same_prefix_refuses_and_leaves_the_first_alone() {
    let mut rig = Rig::new("second");
    rig.start_plant();
    let link_before = std::fs::read_link(&rig.device).expect("pty symlink");
    let (status, log) = rig.run_second_plant(Duration::from_secs(10));
    let status = status.expect("the second plant exits by itself");
    assert_eq!(status.code(), Some(2), "{log}");
    assert!(log.contains("another scomber-plant hil"), "{log}");
    assert_eq!(
        std::fs::read_link(&rig.device).expect("symlink kept"),
        link_before
    );
    assert!(rig.fin_count.is_file() && rig.tail_count.is_file());
    // The first plant still runs and publishes.
    let now = monotonic_ns();
    rig.wait_truth(Duration::from_secs(5), "the first plant's truth", |t| {
        t.stamp_ns > now
    });
}
