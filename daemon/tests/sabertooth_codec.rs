//! Property tests of the Sabertooth codec: every command and value round-trips, the fact
//! sheet's vectors hold, garbage and corruption never panic and lose at most the corrupted
//! frame.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use proptest::prelude::*;
use scomber_daemon::sabertooth::frame::{CheckField, MAX_FRAME_LEN, Parsed, parse};
use scomber_daemon::sabertooth::packet::{GetKind, SetKind, VALUE_MAX};
use scomber_daemon::sabertooth::{
    Address, BaudRate, Channel, DecodeError, Decoder, Frame, Framing, GetRequest, LegacyCommand,
    Reply, SetCommand, Target,
};

fn address() -> impl Strategy<Value = Address> {
    (128u8..=135).prop_map(|a| Address::new(a).unwrap_or_default())
}
fn motor() -> impl Strategy<Value = Channel> {
    prop_oneof![Just(Channel::One), Just(Channel::Two)]
}
fn channel() -> impl Strategy<Value = Channel> {
    prop_oneof![Just(Channel::One), Just(Channel::Two), Just(Channel::All)]
}
fn framing() -> impl Strategy<Value = Framing> {
    prop_oneof![Just(Framing::Checksum), Just(Framing::Crc)]
}
fn target() -> impl Strategy<Value = Target> {
    proptest::sample::select(Target::ALL.to_vec())
}
fn value() -> impl Strategy<Value = i16> {
    -VALUE_MAX..=VALUE_MAX
}

fn legacy_command() -> impl Strategy<Value = LegacyCommand> {
    prop_oneof![
        (motor(), 0u8..=127)
            .prop_map(|(motor, speed)| LegacyCommand::MotorForward { motor, speed }),
        (motor(), 0u8..=127)
            .prop_map(|(motor, speed)| LegacyCommand::MotorBackward { motor, speed }),
        (motor(), -64i8..=63)
            .prop_map(|(motor, value)| LegacyCommand::MotorSigned { motor, value }),
        (0u8..=120).prop_map(|data| LegacyCommand::MinVoltage { data }),
        (0u8..=127).prop_map(|data| LegacyCommand::MaxVoltage { data }),
        (0u8..=127).prop_map(|units_100ms| LegacyCommand::SerialTimeout { units_100ms }),
        proptest::sample::select(BaudRate::ALL.to_vec()).prop_map(LegacyCommand::Baud),
        (1u8..=80).prop_map(|setting| LegacyCommand::Ramping { setting }),
        (0u8..=127).prop_map(|data| LegacyCommand::Deadband { data }),
        // Mixed-mode and unassigned numbers, never the packet commands 40, 41, 73.
        (
            prop_oneof![8u8..=13, 18u8..=39, 42u8..=72, 74u8..=127],
            0u8..=127
        )
            .prop_map(|(command, data)| LegacyCommand::Other { command, data }),
    ]
}

fn frame() -> impl Strategy<Value = Frame> {
    let set = (
        address(),
        framing(),
        proptest::sample::select(SetKind::ALL.to_vec()),
        value(),
        target(),
        channel(),
    )
        .prop_map(
            |(address, framing, kind, value, target, channel)| Frame::Set {
                address,
                framing,
                command: SetCommand {
                    kind,
                    value,
                    target,
                    channel,
                },
            },
        );
    let get = (
        address(),
        framing(),
        proptest::sample::select(GetKind::ALL.to_vec()),
        any::<bool>(),
        target(),
        channel(),
    )
        .prop_map(
            |(address, framing, kind, raw, target, channel)| Frame::Get {
                address,
                framing,
                request: GetRequest {
                    kind,
                    raw,
                    target,
                    channel,
                },
            },
        );
    let reply = (
        address(),
        framing(),
        proptest::sample::select(GetKind::ALL.to_vec()),
        any::<bool>(),
        value(),
        target(),
        channel(),
    )
        .prop_map(
            |(address, framing, kind, raw, value, target, channel)| Frame::Reply {
                address,
                framing,
                reply: Reply {
                    kind,
                    raw,
                    value,
                    target,
                    channel,
                },
            },
        );
    let legacy = (address(), legacy_command())
        .prop_map(|(address, command)| Frame::Legacy { address, command });
    prop_oneof![legacy, set, get, reply]
}

fn encode(f: &Frame) -> Vec<u8> {
    match f.to_bytes() {
        Ok(b) => b,
        Err(e) => panic!("valid frame {f:?} did not encode: {e}"),
    }
}

fn decode_all(bytes: &[u8]) -> (Vec<Frame>, Vec<DecodeError>) {
    let mut d = Decoder::new();
    d.push(bytes);
    let mut frames = Vec::new();
    let mut errors = Vec::new();
    while let Some(item) = d.next() {
        match item {
            Ok(f) => frames.push(f),
            Err(e) => errors.push(e),
        }
    }
    (frames, errors)
}

/// `needle` appears in `hay` in order (extra frames decoded from garbage are allowed).
fn is_subsequence(needle: &[Frame], hay: &[Frame]) -> bool {
    let mut it = hay.iter();
    needle.iter().all(|n| it.any(|h| h == n))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn every_frame_round_trips(f in frame()) {
        let bytes = encode(&f);
        prop_assert!(bytes.len() <= MAX_FRAME_LEN);
        prop_assert!(bytes[0] >= 0x80);
        prop_assert!(bytes[1..].iter().all(|b| *b < 0x80));
        prop_assert_eq!(parse(&bytes), Parsed::Frame(f, bytes.len()));
    }

    #[test]
    fn streams_of_frames_round_trip_in_any_chunking(frames in proptest::collection::vec(frame(), 1..20), chunk in 1usize..12) {
        let bytes: Vec<u8> = frames.iter().flat_map(encode).collect();
        let mut d = Decoder::new();
        let mut out = Vec::new();
        for c in bytes.chunks(chunk) {
            d.push(c);
            while let Some(item) = d.next() {
                prop_assert!(item.is_ok());
                out.extend(item.ok());
            }
        }
        prop_assert_eq!(out, frames);
    }

    #[test]
    fn garbage_between_frames_loses_no_frame(
        frames in proptest::collection::vec(frame(), 1..12),
        garbage in proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..24), 12),
    ) {
        let mut bytes = Vec::new();
        for (f, g) in frames.iter().zip(garbage.iter()) {
            bytes.extend_from_slice(g);
            bytes.extend(encode(f));
        }
        let (decoded, _errors) = decode_all(&bytes);
        prop_assert!(is_subsequence(&frames, &decoded), "frames {:?}\ndecoded {:?}", frames, decoded);
    }

    #[test]
    fn a_corrupted_frame_costs_at_most_itself(
        frames in proptest::collection::vec(frame(), 3..10),
        which in any::<prop::sample::Index>(),
        byte in any::<prop::sample::Index>(),
        flip in 1u8..=255,
    ) {
        let k = which.index(frames.len());
        let mut encoded: Vec<Vec<u8>> = frames.iter().map(encode).collect();
        let i = byte.index(encoded[k].len());
        encoded[k][i] ^= flip;
        let bytes: Vec<u8> = encoded.concat();
        let (decoded, _) = decode_all(&bytes);
        let mut others = frames.clone();
        others.remove(k);
        prop_assert!(is_subsequence(&others, &decoded), "lost more than frame {}: {:?}", k, decoded);
    }

    #[test]
    fn arbitrary_bytes_never_panic_and_stay_bounded(bytes in proptest::collection::vec(any::<u8>(), 0..512), chunk in 1usize..64) {
        let mut d = Decoder::new();
        for c in bytes.chunks(chunk) {
            d.push(c);
            while d.next().is_some() {}
            prop_assert!(d.pending() < MAX_FRAME_LEN);
        }
        let s = d.stats();
        prop_assert!(s.garbage_bytes as usize <= bytes.len());
    }

    #[test]
    fn out_of_range_values_do_not_encode(v in prop_oneof![i16::MIN..-VALUE_MAX, (VALUE_MAX + 1)..=i16::MAX], a in address()) {
        let f = Frame::Set {
            address: a,
            framing: Framing::Checksum,
            command: SetCommand { kind: SetKind::Value, value: v, target: Target::Motor, channel: Channel::One },
        };
        let mut out = Vec::new();
        prop_assert!(f.encode(&mut out).is_err());
        prop_assert!(out.is_empty());
    }
}

#[test]
fn fact_sheet_crc_vector() {
    let bytes = [240u8, 41, 0, 109, 77, 49, 6, 36];
    let f = Frame::Get {
        address: Address::new(128).unwrap_or_default(),
        framing: Framing::Crc,
        request: GetRequest {
            kind: GetKind::Value,
            raw: false,
            target: Target::Motor,
            channel: Channel::One,
        },
    };
    assert_eq!(parse(&bytes), Parsed::Frame(f, 8));
    assert_eq!(encode(&f), bytes.to_vec());
}

#[test]
fn fact_sheet_legacy_example() {
    assert_eq!(
        parse(&[130, 0, 64, 66]),
        Parsed::Frame(
            Frame::Legacy {
                address: Address::new(130).unwrap_or_default(),
                command: LegacyCommand::MotorForward {
                    motor: Channel::One,
                    speed: 64
                },
            },
            4
        )
    );
}

#[test]
fn bad_checksum_is_an_error_with_expected_and_actual_then_decoding_resumes() {
    let mut bytes = vec![130u8, 0, 64, 65];
    bytes.extend([130, 4, 10, (130 + 4 + 10) & 0x7F]);
    let (frames, errors) = decode_all(&bytes);
    assert_eq!(
        errors,
        vec![DecodeError::Checksum {
            field: CheckField::Legacy,
            expected: 66,
            actual: 65
        }]
    );
    assert_eq!(frames.len(), 1);
}
