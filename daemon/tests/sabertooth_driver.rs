//! Behaviour of the emulated Sabertooth 2x32 (the plant's side of the line).

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use scomber_daemon::sabertooth::packet::{GetKind, SetKind};
use scomber_daemon::sabertooth::{
    Address, Channel, Decoder, DriverConfig, EmulatedDriver, Frame, Framing, GetRequest,
    LegacyCommand, Reply, SetCommand, Target,
};

const A: u8 = 128;

fn addr(a: u8) -> Address {
    Address::new(a).unwrap_or_default()
}

fn bytes(f: Frame) -> Vec<u8> {
    match f.to_bytes() {
        Ok(b) => b,
        Err(e) => panic!("{f:?}: {e}"),
    }
}

fn set(framing: Framing, kind: SetKind, value: i16, target: Target, channel: Channel) -> Vec<u8> {
    bytes(Frame::Set {
        address: addr(A),
        framing,
        command: SetCommand {
            kind,
            value,
            target,
            channel,
        },
    })
}

fn motor(value: i16, channel: Channel) -> Vec<u8> {
    set(
        Framing::Checksum,
        SetKind::Value,
        value,
        Target::Motor,
        channel,
    )
}

fn legacy(command: LegacyCommand) -> Vec<u8> {
    bytes(Frame::Legacy {
        address: addr(A),
        command,
    })
}

/// A driver with ramping effectively off (setting 10 = 25.6 ms full range) unless a test sets it.
fn driver() -> EmulatedDriver {
    EmulatedDriver::new(DriverConfig {
        ramp: 10,
        ..DriverConfig::default()
    })
}

#[test]
fn applies_packet_motor_values_per_channel() {
    let mut d = driver();
    d.receive(&motor(2047, Channel::One), 0.0);
    d.receive(&motor(-1024, Channel::Two), 0.0);
    assert_eq!(d.duty(Channel::One, 1.0), 1.0);
    assert!((d.duty(Channel::Two, 1.0) + 1024.0 / 2047.0).abs() < 1e-12);
}

#[test]
fn applies_legacy_motor_commands() {
    let mut d = driver();
    d.receive(
        &legacy(LegacyCommand::MotorBackward {
            motor: Channel::One,
            speed: 127,
        }),
        0.0,
    );
    d.receive(
        &legacy(LegacyCommand::MotorSigned {
            motor: Channel::Two,
            value: 63,
        }),
        0.0,
    );
    assert_eq!(d.duty(Channel::One, 1.0), -1.0);
    assert_eq!(d.duty(Channel::Two, 1.0), 1.0);
    d.receive(
        &legacy(LegacyCommand::MotorSigned {
            motor: Channel::Two,
            value: 0,
        }),
        1.0,
    );
    assert_eq!(d.duty(Channel::Two, 2.0), 0.0);
}

#[test]
fn ignores_bad_checksums_and_other_addresses() {
    let mut d = driver();
    let mut bad = motor(2047, Channel::One);
    let last = bad.len() - 1;
    bad[last] ^= 0x01;
    assert!(d.receive(&bad, 0.0).is_empty());
    let other = bytes(Frame::Set {
        address: addr(129),
        framing: Framing::Checksum,
        command: SetCommand {
            kind: SetKind::Value,
            value: 2047,
            target: Target::Motor,
            channel: Channel::One,
        },
    });
    d.receive(&other, 0.0);
    assert_eq!(d.duty(Channel::One, 1.0), 0.0);
    assert_eq!(d.stats().accepted, 0);
    assert_eq!(d.stats().other_address, 1);
    assert_eq!(d.decoder_stats().invalid_frames, 1);
    // A good frame after the bad ones still works.
    d.receive(&motor(2047, Channel::One), 1.0);
    assert_eq!(d.duty(Channel::One, 2.0), 1.0);
}

#[test]
fn serial_timeout_stops_and_next_valid_command_restarts() {
    for (timeout, expected_s) in [
        (legacy(LegacyCommand::SerialTimeout { units_100ms: 3 }), 0.3),
        (
            set(
                Framing::Crc,
                SetKind::Timeout,
                300,
                Target::Motor,
                Channel::All,
            ),
            0.3,
        ),
    ] {
        let mut d = driver();
        assert_eq!(d.serial_timeout_s(), None, "off at power-up");
        d.receive(&timeout, 0.0);
        assert_eq!(d.serial_timeout_s(), Some(expected_s));
        d.receive(&motor(1000, Channel::One), 0.0);
        d.tick(0.29);
        assert!(!d.is_timed_out());
        assert!(d.duty(Channel::One, 0.29) > 0.0);
        // A keep-alive holds it off.
        d.receive(
            &set(
                Framing::Checksum,
                SetKind::KeepAlive,
                0,
                Target::Motor,
                Channel::All,
            ),
            0.29,
        );
        d.tick(0.5);
        assert!(!d.is_timed_out());
        d.tick(0.6);
        assert!(d.is_timed_out());
        assert_eq!(d.duty(Channel::One, 0.6), 0.0);
        assert_eq!(d.stats().serial_timeouts, 1);
        d.receive(&motor(500, Channel::One), 0.7);
        assert!(!d.is_timed_out());
        assert!((d.duty(Channel::One, 0.9) - 500.0 / 2047.0).abs() < 1e-12);
    }
}

#[test]
fn duty_reports_a_timeout_even_before_tick() {
    let mut d = driver();
    d.receive(
        &legacy(LegacyCommand::SerialTimeout { units_100ms: 1 }),
        0.0,
    );
    d.receive(&motor(2047, Channel::One), 0.0);
    assert_eq!(d.duty(Channel::One, 0.2), 0.0);
}

#[test]
fn ramping_limits_the_rate_of_change() {
    // Setting 1: 0.256 s from full forward to full reverse, so 0 -> 1 takes 0.128 s.
    let mut d = EmulatedDriver::new(DriverConfig::default());
    d.receive(&motor(2047, Channel::One), 0.0);
    let half = d.duty(Channel::One, 0.064);
    assert!((half - 0.5).abs() < 1e-9, "{half}");
    assert_eq!(d.duty(Channel::One, 0.128), 1.0);
    // Reverse: full range in 0.256 s.
    d.receive(&motor(-2047, Channel::One), 1.0);
    assert!((d.duty(Channel::One, 1.128)).abs() < 1e-9);
    assert_eq!(d.duty(Channel::One, 1.256), -1.0);
    // A slow ramp set by legacy command 16 (setting 11: 256 / 15.25 s full range).
    d.receive(&legacy(LegacyCommand::Ramping { setting: 11 }), 2.0);
    assert_eq!(d.ramp(), 11);
    d.receive(&motor(2047, Channel::One), 2.0);
    let after_1s = d.duty(Channel::One, 3.0);
    assert!(
        (after_1s - (-1.0 + 2.0 * 15.25 / 256.0)).abs() < 1e-9,
        "{after_1s}"
    );
    // Packet Set Value 'R' is on its own scale (-16383 fast ..= 2047 slow): recorded, not
    // read as a legacy setting.
    d.receive(
        &set(
            Framing::Checksum,
            SetKind::Value,
            -16383,
            Target::Ramp,
            Channel::All,
        ),
        4.0,
    );
    assert_eq!(d.packet_ramp(), Some(-16383));
    assert_eq!(d.ramp(), 11);
}

#[test]
fn shutdown_brakes_until_released() {
    let mut d = driver();
    d.receive(&motor(2047, Channel::Two), 0.0);
    d.receive(
        &set(
            Framing::Checksum,
            SetKind::Shutdown,
            1,
            Target::Motor,
            Channel::Two,
        ),
        1.0,
    );
    assert_eq!(d.duty(Channel::Two, 2.0), 0.0);
    d.receive(
        &set(
            Framing::Checksum,
            SetKind::Shutdown,
            0,
            Target::Motor,
            Channel::Two,
        ),
        2.0,
    );
    assert_eq!(d.duty(Channel::Two, 3.0), 1.0);
}

fn ask(d: &mut EmulatedDriver, framing: Framing, kind: GetKind, channel: Channel) -> Reply {
    let req = bytes(Frame::Get {
        address: addr(A),
        framing,
        request: GetRequest {
            kind,
            raw: false,
            target: Target::Motor,
            channel,
        },
    });
    let out = d.receive(&req, 1.0);
    let mut dec = Decoder::new();
    dec.push(&out);
    match dec.next() {
        Some(Ok(Frame::Reply {
            framing: f,
            reply,
            address,
        })) => {
            assert_eq!(f, framing, "replies in the request's framing");
            assert_eq!(address, addr(A));
            reply
        }
        other => panic!("no reply: {other:?}"),
    }
}

#[test]
fn answers_get_requests_from_plant_telemetry() {
    let mut d = driver();
    d.set_telemetry(12.6, [2.5, -1.2], [40.0, 41.0]);
    for framing in [Framing::Checksum, Framing::Crc] {
        assert_eq!(
            ask(&mut d, framing, GetKind::Battery, Channel::One).value,
            126
        );
        assert_eq!(
            ask(&mut d, framing, GetKind::Current, Channel::One).value,
            25
        );
        assert_eq!(
            ask(&mut d, framing, GetKind::Current, Channel::Two).value,
            -12
        );
        assert_eq!(
            ask(&mut d, framing, GetKind::Temperature, Channel::Two).value,
            41
        );
    }
    d.receive(&motor(-700, Channel::Two), 0.5);
    assert_eq!(
        ask(&mut d, Framing::Checksum, GetKind::Value, Channel::Two).value,
        -700
    );
    // Non-finite plant values read back as 0 rather than breaking the encoder.
    d.set_telemetry(f64::NAN, [f64::INFINITY, 0.0], [0.0, 0.0]);
    assert_eq!(
        ask(&mut d, Framing::Checksum, GetKind::Battery, Channel::One).value,
        0
    );
    assert_eq!(
        ask(&mut d, Framing::Checksum, GetKind::Current, Channel::One).value,
        0
    );
}

#[test]
fn stores_settings_commands() {
    let mut d = driver();
    d.receive(&legacy(LegacyCommand::Deadband { data: 9 }), 0.0);
    assert_eq!(d.deadband(), 9);
    assert_eq!(d.stats().accepted, 1);
}

#[test]
fn random_bytes_never_panic_the_driver() {
    let mut d = driver();
    let mut x: u32 = 12345;
    for i in 0..20_000 {
        x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
        let chunk = [(x >> 24) as u8, (x >> 16) as u8, (x >> 8) as u8];
        let _ = d.receive(&chunk, f64::from(i) * 0.001);
        let duty = d.duty(Channel::One, f64::from(i) * 0.001);
        assert!((-1.0..=1.0).contains(&duty));
    }
}
