//! Tests of the sans-IO link core in virtual time (plain `Mono` offsets; no clock), some
//! against the emulated driver.

use std::time::Duration;

use crate::time::Mono;

use super::config::{LinkConfig, Protocol};
use super::core::{DutyError, LinkCore, LinkEvent, MotorDuties, TxKind};
use crate::sabertooth::decoder::Decoder;
use crate::sabertooth::driver::{DriverConfig, EmulatedDriver};
use crate::sabertooth::frame::Frame;
use crate::sabertooth::legacy::LegacyCommand;
use crate::sabertooth::packet::{GetKind, SetCommand, SetKind};
use crate::sabertooth::types::{Channel, Target};

fn cfg(protocol: Protocol) -> LinkConfig {
    LinkConfig {
        device_path: "/dev/null".into(),
        protocol,
        ..LinkConfig::default()
    }
}

fn ms(v: u64) -> Duration {
    Duration::from_millis(v)
}

/// Drain the transmit queue, decoding every frame (and checking each decodes).
fn drain(core: &mut LinkCore) -> Vec<(TxKind, Frame)> {
    let mut out = Vec::new();
    while let Some(t) = core.poll_transmit() {
        let mut d = Decoder::new();
        d.push(&t.bytes);
        match d.next() {
            Some(Ok(f)) => out.push((t.kind, f)),
            other => panic!(
                "core produced an undecodable frame {:?}: {other:?}",
                t.bytes
            ),
        }
        assert!(d.next().is_none(), "one frame per transmit");
    }
    out
}

fn motor_values(frames: &[(TxKind, Frame)]) -> Vec<(Channel, i16)> {
    frames
        .iter()
        .filter_map(|(_, f)| match f {
            Frame::Set {
                command:
                    SetCommand {
                        kind: SetKind::Value,
                        target: Target::Motor,
                        channel,
                        value,
                    },
                ..
            } => Some((*channel, *value)),
            _ => None,
        })
        .collect()
}

#[test]
fn packet_connect_sets_timeout_ramp_and_stop() {
    let t0 = Mono::from_ns(1_000_000_000);
    let mut core = LinkCore::new(&cfg(Protocol::Packet));
    core.on_connect(t0);
    let frames = drain(&mut core);
    let kinds: Vec<_> = frames
        .iter()
        .filter_map(|(_, f)| match f {
            Frame::Set { command, .. } => Some((command.kind, command.target, command.value)),
            _ => None,
        })
        .collect();
    assert_eq!(kinds[0], (SetKind::Timeout, Target::Motor, 500));
    // The legacy ramp setting is not sent on the packet scale; no packet ramp configured.
    assert!(kinds.iter().all(|k| k.1 != Target::Ramp), "{kinds:?}");
    assert_eq!(
        motor_values(&frames),
        vec![(Channel::One, 0), (Channel::Two, 0)]
    );
    // Telemetry is due at once.
    assert_eq!(core.poll_timeout(), Some(t0));
}

#[test]
fn legacy_connect_sets_timeout_in_100ms_units_and_ramp() {
    let t0 = Mono::from_ns(1_000_000_000);
    let mut c = cfg(Protocol::Legacy);
    c.serial_timeout_ms = 450;
    let mut core = LinkCore::new(&c);
    core.on_connect(t0);
    let frames: Vec<_> = drain(&mut core).into_iter().map(|(_, f)| f).collect();
    let cmds: Vec<_> = frames
        .iter()
        .filter_map(|f| match f {
            Frame::Legacy { command, .. } => Some(*command),
            _ => None,
        })
        .collect();
    assert_eq!(
        cmds,
        vec![
            LegacyCommand::SerialTimeout { units_100ms: 5 },
            LegacyCommand::Ramping { setting: 1 },
            LegacyCommand::MotorForward {
                motor: Channel::One,
                speed: 0
            },
            LegacyCommand::MotorForward {
                motor: Channel::Two,
                speed: 0
            },
        ]
    );
    // No read-back with legacy: the only deadline is the keep-alive re-send.
    assert_eq!(core.poll_timeout(), Some(t0 + ms(100)));
}

#[test]
fn new_duties_go_out_at_once_and_latest_wins() {
    let t0 = Mono::from_ns(1_000_000_000);
    let mut core = LinkCore::new(&cfg(Protocol::Packet));
    core.on_connect(t0);
    drain(&mut core);
    let t1 = t0 + ms(10);
    assert_eq!(
        core.set_duties(
            MotorDuties {
                channel_1: 0.5,
                channel_2: -1.0
            },
            t1,
            t1
        ),
        Ok(())
    );
    assert_eq!(
        core.set_duties(
            MotorDuties {
                channel_1: 0.25,
                channel_2: 1.0
            },
            t1,
            t1
        ),
        Ok(())
    );
    let frames = drain(&mut core);
    assert_eq!(
        motor_values(&frames),
        vec![(Channel::One, 512), (Channel::Two, 2047)]
    );
}

#[test]
fn keepalive_when_nothing_was_sent() {
    let t0 = Mono::from_ns(1_000_000_000);
    let mut core = LinkCore::new(&cfg(Protocol::Packet));
    core.on_connect(t0);
    core.handle_timeout(t0); // telemetry
    drain(&mut core);
    let t1 = t0 + ms(50);
    core.set_duties(
        MotorDuties {
            channel_1: 0.1,
            channel_2: 0.1,
        },
        t1,
        t1,
    )
    .ok();
    drain(&mut core);
    // Nothing due before t1 + keepalive.
    core.handle_timeout(t1 + ms(99));
    assert!(
        drain(&mut core)
            .iter()
            .all(|(k, _)| *k != TxKind::KeepAlive)
    );
    core.handle_timeout(t1 + ms(100));
    let frames = drain(&mut core);
    assert!(frames.iter().any(|(k, f)| *k == TxKind::KeepAlive
        && matches!(
            f,
            Frame::Set {
                command: SetCommand {
                    kind: SetKind::KeepAlive,
                    ..
                },
                ..
            }
        )));
}

#[test]
fn stale_command_is_replaced_by_stop_when_it_goes_stale() {
    let t0 = Mono::from_ns(1_000_000_000);
    let mut core = LinkCore::new(&cfg(Protocol::Packet));
    core.on_connect(t0);
    drain(&mut core);
    core.set_duties(
        MotorDuties {
            channel_1: 1.0,
            channel_2: 1.0,
        },
        t0,
        t0,
    )
    .ok();
    assert_eq!(
        motor_values(&drain(&mut core)),
        vec![(Channel::One, 2047), (Channel::Two, 2047)]
    );
    // Walk virtual time in 10 ms steps past the staleness (250 ms).
    let mut stop_at = None;
    for i in 1..40u64 {
        let now = t0 + ms(10 * i);
        core.handle_timeout(now);
        let m = motor_values(&drain(&mut core));
        if !m.is_empty() {
            assert_eq!(
                m,
                vec![(Channel::One, 0), (Channel::Two, 0)],
                "only stop may follow"
            );
            stop_at.get_or_insert(10 * i);
        }
    }
    assert_eq!(stop_at, Some(250));
}

#[test]
fn a_command_stale_on_arrival_is_never_sent() {
    let t0 = Mono::from_ns(1_000_000_000);
    for protocol in [Protocol::Legacy, Protocol::Packet, Protocol::PacketCrc] {
        let mut core = LinkCore::new(&cfg(protocol));
        core.on_connect(t0);
        drain(&mut core);
        let now = t0 + ms(1000);
        core.set_duties(
            MotorDuties {
                channel_1: 1.0,
                channel_2: -1.0,
            },
            t0,
            now,
        )
        .ok();
        for (_, f) in drain(&mut core) {
            match f {
                Frame::Set { command, .. } => assert_eq!(command.value, 0, "{protocol:?}"),
                Frame::Legacy { command, .. } => assert!(
                    matches!(command, LegacyCommand::MotorForward { speed: 0, .. }),
                    "{protocol:?}: {command:?}"
                ),
                other => panic!("unexpected {other:?}"),
            }
        }
    }
}

#[test]
fn nan_stops_and_reports_out_of_range_clamps() {
    let t0 = Mono::from_ns(1_000_000_000);
    let mut core = LinkCore::new(&cfg(Protocol::Packet));
    core.on_connect(t0);
    drain(&mut core);
    let r = core.set_duties(
        MotorDuties {
            channel_1: 0.5,
            channel_2: f64::NAN,
        },
        t0,
        t0,
    );
    assert!(matches!(r, Err(DutyError::NotFinite { channel: 2, .. })));
    assert_eq!(
        motor_values(&drain(&mut core)),
        vec![(Channel::One, 0), (Channel::Two, 0)]
    );
    let r = core.set_duties(
        MotorDuties {
            channel_1: -3.0,
            channel_2: 0.5,
        },
        t0,
        t0,
    );
    assert!(matches!(r, Err(DutyError::OutOfRange { channel: 1, .. })));
    assert_eq!(
        motor_values(&drain(&mut core)),
        vec![(Channel::One, -2047), (Channel::Two, 1024)]
    );
    let r = core.set_duties(
        MotorDuties {
            channel_1: f64::INFINITY,
            channel_2: 0.5,
        },
        t0,
        t0,
    );
    assert!(matches!(r, Err(DutyError::NotFinite { channel: 1, .. })));
}

#[test]
fn shutdown_sends_only_stop() {
    let t0 = Mono::from_ns(1_000_000_000);
    let mut core = LinkCore::new(&cfg(Protocol::PacketCrc));
    core.on_connect(t0);
    core.set_duties(
        MotorDuties {
            channel_1: 0.7,
            channel_2: 0.7,
        },
        t0,
        t0,
    )
    .ok();
    core.shutdown(t0);
    let frames = drain(&mut core);
    assert_eq!(
        motor_values(&frames),
        vec![(Channel::One, 0), (Channel::Two, 0)]
    );
    assert_eq!(frames.len(), 2);
    assert_eq!(core.poll_timeout(), None);
    // Nothing is sent after shutdown, whatever comes in.
    core.set_duties(
        MotorDuties {
            channel_1: 0.7,
            channel_2: 0.7,
        },
        t0,
        t0,
    )
    .ok();
    core.handle_timeout(t0 + ms(5000));
    assert!(drain(&mut core).is_empty());
}

#[test]
fn unanswered_get_is_a_reply_timeout() {
    let t0 = Mono::from_ns(1_000_000_000);
    let mut core = LinkCore::new(&cfg(Protocol::Packet));
    core.on_connect(t0);
    core.handle_timeout(t0);
    let gets = drain(&mut core)
        .into_iter()
        .filter(|(k, _)| *k == TxKind::Get)
        .count();
    assert_eq!(gets, 5);
    core.handle_timeout(t0 + ms(199));
    assert_eq!(core.poll_event(), None);
    core.handle_timeout(t0 + ms(200));
    assert_eq!(core.poll_event(), Some(LinkEvent::ReplyTimeout));
}

/// Core and emulated driver wired back to back in virtual time, 1 ms steps.
fn run_pair(core: &mut LinkCore, driver: &mut EmulatedDriver, t0: Mono, from_ms: u64, to_ms: u64) {
    for step in from_ms..to_ms {
        let now = t0 + ms(step);
        let now_s = step as f64 / 1000.0;
        core.handle_timeout(now);
        while let Some(t) = core.poll_transmit() {
            let reply = driver.receive(&t.bytes, now_s);
            core.handle_input(&reply, now);
        }
        driver.tick(now_s);
    }
}

#[test]
fn closed_loop_with_emulated_driver_reads_telemetry_and_drives_motors() {
    for protocol in [Protocol::Packet, Protocol::PacketCrc] {
        let t0 = Mono::from_ns(1_000_000_000);
        let mut core = LinkCore::new(&cfg(protocol));
        let mut driver = EmulatedDriver::new(DriverConfig::default());
        driver.set_telemetry(24.3, [1.5, -0.7], [31.0, 35.0]);
        core.on_connect(t0);
        run_pair(&mut core, &mut driver, t0, 0, 20);
        let tel = core.telemetry();
        assert_eq!(tel.battery_v, Some(24.3));
        let close = |a: Option<f64>, b: f64| a.is_some_and(|a| (a - b).abs() < 1e-9);
        assert!(
            close(tel.current_a[0], 1.5) && close(tel.current_a[1], -0.7),
            "{tel:?}"
        );
        assert_eq!(tel.temperature_c, [Some(31.0), Some(35.0)]);
        assert_eq!(driver.serial_timeout_s(), Some(0.5));
        // Hand over commands every 20 ms for a second; the driver follows after the ramp.
        for k in 1..50u64 {
            let at = t0 + ms(20 * k);
            core.set_duties(
                MotorDuties {
                    channel_1: 0.6,
                    channel_2: -0.3,
                },
                at,
                at,
            )
            .ok();
            run_pair(&mut core, &mut driver, t0, 20 * k, 20 * k + 20);
        }
        assert!((driver.duty(Channel::One, 1.0) - 0.6).abs() < 1e-3);
        assert!((driver.duty(Channel::Two, 1.0) + 0.3).abs() < 1e-3);
        assert!(core.poll_event().is_some_and(|e| e == LinkEvent::Telemetry));
        // Commands stop coming: the link sends stop once they are stale, the driver stops.
        run_pair(&mut core, &mut driver, t0, 1000, 1600);
        assert_eq!(driver.duty(Channel::One, 1.6), 0.0);
        assert!(
            !driver.is_timed_out(),
            "keep-alives hold the serial timeout off"
        );
        // The host goes silent: the serial timeout stops the motors.
        core.on_disconnect();
        driver.tick(2.2);
        assert!(driver.is_timed_out());
    }
}

#[test]
fn reply_from_other_address_is_ignored() {
    let t0 = Mono::from_ns(1_000_000_000);
    let mut core = LinkCore::new(&cfg(Protocol::Packet));
    let mut driver = EmulatedDriver::new(DriverConfig {
        address: crate::sabertooth::Address::new(129).unwrap_or_default(),
        ..DriverConfig::default()
    });
    driver.set_telemetry(24.0, [0.0; 2], [20.0; 2]);
    core.on_connect(t0);
    run_pair(&mut core, &mut driver, t0, 0, 300);
    assert_eq!(core.telemetry().battery_v, None);
    assert_eq!(driver.stats().accepted, 0);
    let mut saw_timeout = false;
    while let Some(e) = core.poll_event() {
        saw_timeout |= e == LinkEvent::ReplyTimeout;
    }
    assert!(saw_timeout);
    let _ = GetKind::Battery;
}

#[test]
fn unchanged_duties_are_not_resent_a_keepalive_goes_instead() {
    let t0 = Mono::now();
    let mut core = LinkCore::new(&cfg(Protocol::Packet));
    core.on_connect(t0);
    core.handle_timeout(t0); // telemetry
    drain(&mut core);
    let duties = MotorDuties {
        channel_1: 0.5,
        channel_2: -0.25,
    };
    let mut motor_frames = 0;
    let mut keepalives = 0;
    // The control loop hands the same duties over every 10 ms for 500 ms.
    for tick in 1..=50u64 {
        let t = t0 + ms(10 * tick);
        core.set_duties(duties, t, t).ok();
        core.handle_timeout(t);
        for (kind, _) in drain(&mut core) {
            match kind {
                TxKind::Motor => motor_frames += 1,
                TxKind::KeepAlive => keepalives += 1,
                _ => {}
            }
        }
    }
    assert_eq!(
        motor_frames, 2,
        "one frame per channel, then nothing new to say"
    );
    assert!(
        keepalives >= 4,
        "keep-alives keep the driver's timeout fed: {keepalives}"
    );
    // One channel changes: only that channel goes out.
    let t = t0 + ms(510);
    core.set_duties(
        MotorDuties {
            channel_1: 0.5,
            channel_2: 0.25,
        },
        t,
        t,
    )
    .ok();
    assert_eq!(motor_values(&drain(&mut core)), vec![(Channel::Two, 512)]);
    // An unchanged value is refreshed after MOTOR_REFRESH (a lost frame is corrected).
    let t = t0 + ms(10) + super::core::MOTOR_REFRESH;
    core.set_duties(
        MotorDuties {
            channel_1: 0.5,
            channel_2: 0.25,
        },
        t,
        t,
    )
    .ok();
    assert_eq!(motor_values(&drain(&mut core)), vec![(Channel::One, 1024)]);
}

#[test]
fn packet_ramp_is_sent_on_the_packet_scale() {
    let t0 = Mono::now();
    for value in [-16383i16, 2047] {
        let mut c = cfg(Protocol::PacketCrc);
        c.ramp = 20; // legacy only: must not leak into the packet frame
        c.packet_ramp = Some(value);
        let mut core = LinkCore::new(&c);
        core.on_connect(t0);
        let ramps: Vec<i16> = drain(&mut core)
            .into_iter()
            .filter_map(|(_, f)| match f {
                Frame::Set { command, .. } if command.target == Target::Ramp => Some(command.value),
                _ => None,
            })
            .collect();
        assert_eq!(ramps, vec![value]);
    }
}

#[test]
fn equal_motor_values_mean_equal_motor_frames() {
    use super::core::motor_values as values_of;
    // Duties either side of the quantisation steps of both scales, and of zero.
    let duties = [
        0.0, -0.0, 1e-6, -1e-6, 0.00024, 0.00025, -0.00025, 0.0039, 0.004, 0.5, 0.50001, -0.5,
        0.9998, 1.0, -1.0,
    ];
    for protocol in [Protocol::Packet, Protocol::PacketCrc, Protocol::Legacy] {
        // The frames a fresh, connected core queues for channel 1 = `d` (channel 2 at 0).
        let frames_for = |d: f64| {
            let t0 = Mono::from_ns(1_000_000_000);
            let mut core = LinkCore::new(&cfg(protocol));
            core.on_connect(t0);
            drain(&mut core);
            let duties = MotorDuties {
                channel_1: d,
                channel_2: 0.0,
            };
            assert!(core.set_duties(duties, t0, t0).is_ok());
            // Forced out whatever was sent on connect: the frame of this duty.
            core.on_connect(t0);
            drain(&mut core)
                .into_iter()
                .filter(|(k, _)| *k == TxKind::Motor)
                .map(|(_, f)| f)
                .collect::<Vec<_>>()
        };
        for &a in &duties {
            for &b in &duties {
                let key = |d: f64| {
                    values_of(
                        protocol,
                        MotorDuties {
                            channel_1: d,
                            channel_2: 0.0,
                        },
                    )
                };
                assert!(key(a).is_some() && key(b).is_some());
                assert_eq!(
                    key(a) == key(b),
                    frames_for(a) == frames_for(b),
                    "{protocol:?}: {a} against {b}"
                );
            }
        }
    }
    // Duties the link would change or refuse have no values: they are always handed over.
    let bad = |c1: f64| {
        values_of(
            Protocol::Packet,
            MotorDuties {
                channel_1: c1,
                channel_2: 0.0,
            },
        )
    };
    assert_eq!(bad(f64::NAN), None);
    assert_eq!(bad(1.5), None);
}
