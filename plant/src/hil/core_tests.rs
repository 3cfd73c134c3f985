//! The HIL core in-process: frames the daemon would send go in, duties, counters, IMU samples
//! and truth come out on the plant clock.

use std::path::Path;

use scomber_daemon::sabertooth::{Address, Channel, Frame, Framing, SetCommand, SetKind, Target};

use super::*;

fn config() -> SimConfig {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/sim.toml");
    SimConfig::load(&path).expect("shipped sim.toml is valid")
}

fn set(kind: SetKind, target: Target, channel: Channel, value: i16) -> Vec<u8> {
    Frame::Set {
        address: Address::new(128).expect("128 is a valid address"),
        framing: Framing::Checksum,
        command: SetCommand {
            kind,
            value,
            target,
            channel,
        },
    }
    .to_bytes()
    .expect("encodable")
}

/// Steps the core at 1 ms from `from_s` to `to_s`, calling `each` with every output.
fn run(core: &mut HilCore, from_s: f64, to_s: f64, mut each: impl FnMut(f64, &TickOutput)) {
    let n = ((to_s - from_s) / 0.001).round() as usize;
    for k in 1..=n {
        let t = from_s + k as f64 * 0.001;
        let out = core.tick(t);
        each(t, &out);
    }
}

#[test]
fn commanded_duties_drive_the_motors_and_the_serial_timeout_stops_them() {
    let cfg = config();
    let mut core = HilCore::new(&cfg).unwrap();
    let mut replies = Vec::new();
    // What the daemon does on connect: timeout 500 ms, then motor values.
    core.receive(
        &set(SetKind::Timeout, Target::Motor, Channel::All, 500),
        0.0005,
        &mut replies,
    );
    let tail = cfg.tail_channel();
    let fin = cfg.fin_channel();
    core.receive(
        &set(SetKind::Value, Target::Motor, tail, 2047),
        0.0005,
        &mut replies,
    );
    core.receive(
        &set(SetKind::Value, Target::Motor, fin, -1024),
        0.0005,
        &mut replies,
    );
    assert!(replies.is_empty(), "Set commands are not answered");
    let mut last = TickOutput::default();
    run(&mut core, 0.0, 0.4, |_, o| last = *o);
    // Ramp 1 reaches full duty well within 0.4 s.
    assert!((last.input.tail_duty - 1.0).abs() < 1e-9, "{last:?}");
    assert!(
        (last.input.fin_duty + 1024.0 / 2047.0).abs() < 1e-3,
        "{last:?}"
    );
    let s = *core.vehicle().state();
    assert!(s.tail_crank_rate_rad_s > 1.0, "tail turns: {s:?}");
    assert!(s.fin_crank_rate_rad_s < -1.0, "fin turns backwards: {s:?}");

    // Silence: the driver stops both motors once 500 ms have passed since the last frame.
    let mut stopped_at = None;
    run(&mut core, 0.4, 0.7, |t, o| {
        if stopped_at.is_none() && o.input == PlantInput::default() {
            stopped_at = Some(t);
        }
    });
    let stopped_at = stopped_at.expect("the serial timeout stopped the motors");
    assert!(
        stopped_at > 0.5005 && stopped_at <= 0.5005 + 0.0011,
        "stopped at {stopped_at} s, last frame at 0.0005 s, timeout 0.5 s"
    );
    assert!(core.driver().is_timed_out());
    assert_eq!(core.driver().stats().serial_timeouts, 1);

    // A new motor command restarts them.
    core.receive(
        &set(SetKind::Value, Target::Motor, tail, 1000),
        0.7005,
        &mut replies,
    );
    let mut truth = None;
    run(&mut core, 0.7, 1.0, |_, o| {
        if let Some(t) = o.truth {
            truth = Some(t);
        }
    });
    let truth = truth.expect("truth is published");
    assert_eq!(truth.driver_timed_out, 0);
    assert!(truth.tail_duty > 0.4, "{truth:?}");
    assert!((truth.since_last_frame_s - (truth_time(&core) - 0.7005)).abs() < 0.02);
    assert_eq!(truth.driver_serial_timeouts, 1);
}

fn truth_time(core: &HilCore) -> f64 {
    core.last_now_s
}

#[test]
fn imu_counters_and_truth_come_at_their_rates_and_get_requests_are_answered() {
    let cfg = config();
    let mut core = HilCore::new(&cfg).unwrap();
    let (mut imu, mut counters, mut truth) = (0, 0, 0);
    run(&mut core, 0.0, 2.0, |_, o| {
        imu += usize::from(o.imu.is_some());
        counters += usize::from(o.counters.is_some());
        truth += usize::from(o.truth.is_some());
        if let Some(r) = o.imu {
            assert!(r.heading_rad > -std::f64::consts::PI && r.heading_rad <= std::f64::consts::PI);
        }
    });
    let expect = |rate_hz: f64| (2.0 * rate_hz).round() as usize;
    assert!(imu.abs_diff(expect(cfg.plant.imu.rate_hz)) <= 1, "{imu}");
    assert!(
        counters.abs_diff(expect(cfg.plant.counter_write_hz)) <= 1,
        "{counters}"
    );
    assert!(
        truth.abs_diff(expect(cfg.plant.truth_rate_hz)) <= 1,
        "{truth}"
    );

    // Get battery: answered with the configured pack voltage.
    let get = Frame::Get {
        address: Address::new(128).unwrap(),
        framing: Framing::Checksum,
        request: scomber_daemon::sabertooth::GetRequest {
            kind: scomber_daemon::sabertooth::GetKind::Battery,
            raw: false,
            target: Target::Motor,
            channel: Channel::One,
        },
    }
    .to_bytes()
    .unwrap();
    let mut replies = Vec::new();
    core.receive(&get, 2.0005, &mut replies);
    let mut decoder = scomber_daemon::sabertooth::Decoder::new();
    decoder.push(&replies);
    match decoder.next() {
        Some(Ok(Frame::Reply { reply, .. })) => {
            let v = scomber_daemon::sabertooth::scaling::battery_v(reply.value);
            assert!((v - cfg.plant.battery_v).abs() < 0.11, "battery {v} V");
        }
        other => panic!("expected a reply, got {other:?}"),
    }
}

#[test]
fn a_stall_is_dropped_not_integrated_in_one_burst_and_bad_clocks_do_nothing() {
    let cfg = config();
    let mut core = HilCore::new(&cfg).unwrap();
    run(&mut core, 0.0, 0.1, |_, _| {});
    let before = core.vehicle().state().time_s;
    let out = core.tick(3.1); // 3 s stall
    assert!(
        (out.dropped_s - (3.0 - MAX_CATCH_UP_S)).abs() < 1e-9,
        "{out:?}"
    );
    let after = core.vehicle().state().time_s;
    assert!((after - before - MAX_CATCH_UP_S).abs() < 1e-9);
    assert!((core.dropped_total_s() - out.dropped_s).abs() < 1e-12);
    // Time going backwards, standing still or NaN advances nothing.
    for t in [3.0, 3.1, f64::NAN, f64::INFINITY] {
        let out = core.tick(t);
        assert_eq!(out, TickOutput::default(), "t = {t}");
    }
    assert_eq!(core.vehicle().state().time_s, after);
}
