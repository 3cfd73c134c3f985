//! Framing of every Sabertooth frame on the wire, and parsing one frame from the start of a
//! buffer.
//!
//! Layouts (`shared/hardware/sabertooth-2x32.md`, sections 1 and 2):
//! - legacy, 4 bytes: `[addr, cmd, data, sum7(b0..=b2)]`;
//! - Set / Reply, checksum framing, 9 bytes: `[addr, 40|73, type, sum7(b0..=b2), lo, hi,
//!   target, channel, sum7(b4..=b7)]`; CRC framing, 10 bytes: `[addr|0xF0, .., crc7(b0..=b2),
//!   lo, hi, target, channel, crc14 lo, crc14 hi]`;
//! - Get, checksum framing, 7 bytes: `[addr, 41, type, sum7(b0..=b2), target, channel,
//!   sum7(b4..=b5)]`; CRC framing, 8 bytes.
//!
//! Every frame starts with a byte >= 0x80 (an address) and every other byte is < 0x80. The
//! parser leans on that to resynchronise: a candidate frame that contains a byte >= 0x80 after
//! its first is not a frame, and parsing restarts at that byte, so garbage can never swallow
//! the start of a good frame. "Incomplete" (wait for more bytes) is distinct from "invalid".

use thiserror::Error;

use super::checksum::sum7;
use super::crc::{crc7, crc14};
use super::legacy::LegacyCommand;
use super::packet::{self, GetRequest, Malformed, Reply, SetCommand};
use super::types::{Address, EncodeError, Framing};

/// Longest frame on the wire (Set or Reply with CRC framing), in bytes.
pub const MAX_FRAME_LEN: usize = 10;

/// One decoded frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Frame {
    /// Legacy packetized serial (checksum framing only).
    Legacy {
        address: Address,
        command: LegacyCommand,
    },
    Set {
        address: Address,
        framing: Framing,
        command: SetCommand,
    },
    Get {
        address: Address,
        framing: Framing,
        request: GetRequest,
    },
    Reply {
        address: Address,
        framing: Framing,
        reply: Reply,
    },
}

/// Which check a frame failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CheckField {
    /// The legacy 7-bit sum (byte 3).
    Legacy,
    /// The header check (byte 3): sum7 or CRC7.
    Header,
    /// The data check: sum7 (last byte) or CRC14 (last two bytes).
    Data,
}

/// A frame-shaped run of bytes that is not a valid frame. It is consumed whole.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum DecodeError {
    #[error("bad {field:?} check: expected {expected:#06x}, received {actual:#06x}")]
    Checksum {
        field: CheckField,
        expected: u16,
        actual: u16,
    },
    #[error("well-framed packet with no meaning: {0:?}")]
    Malformed(Malformed),
}

/// Result of looking at the start of a buffer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Parsed {
    /// The bytes so far may be the start of a frame: wait for more.
    Incomplete,
    /// The first `n` bytes cannot start a frame: skip them.
    Garbage(usize),
    /// A frame of `n` bytes.
    Frame(Frame, usize),
    /// `n` bytes shaped like a frame that failed its checks: drop them.
    Invalid(DecodeError, usize),
}

fn frame_len(command: u8, framing: Framing) -> Option<usize> {
    let crc = usize::from(framing == Framing::Crc);
    match command {
        packet::SET | packet::REPLY => Some(9 + crc),
        packet::GET => Some(7 + crc),
        0..=0x7F if framing == Framing::Checksum => Some(4),
        _ => None,
    }
}

fn is_start(byte: u8) -> bool {
    Address::from_frame_byte(byte).is_some()
}

/// Look at the start of `buf`: is it a frame, garbage, incomplete, or a bad frame?
pub fn parse(buf: &[u8]) -> Parsed {
    let Some(&first) = buf.first() else {
        return Parsed::Incomplete;
    };
    let Some((address, framing)) = Address::from_frame_byte(first) else {
        let skip = buf.iter().position(|b| is_start(*b)).unwrap_or(buf.len());
        return Parsed::Garbage(skip.max(1));
    };
    let Some(&command) = buf.get(1) else {
        return Parsed::Incomplete;
    };
    let Some(len) = frame_len(command, framing) else {
        return Parsed::Garbage(1);
    };
    if let Some(i) = buf.iter().take(len).skip(1).position(|b| *b >= 0x80) {
        return Parsed::Garbage(i + 1);
    }
    if buf.len() < len {
        return Parsed::Incomplete;
    }
    let f = &buf[..len];
    let check = |field, expected: u16, actual: u16| {
        if expected == actual {
            Ok(())
        } else {
            Err(DecodeError::Checksum {
                field,
                expected,
                actual,
            })
        }
    };
    let header_field = if len == 4 {
        CheckField::Legacy
    } else {
        CheckField::Header
    };
    let header_expected = match framing {
        Framing::Checksum => sum7(&f[..3]),
        Framing::Crc => crc7(&f[..3]),
    };
    if let Err(e) = check(header_field, header_expected.into(), f[3].into()) {
        return Parsed::Invalid(e, len);
    }
    if len == 4 {
        let command = LegacyCommand::from_bytes(f[1], f[2]);
        return Parsed::Frame(Frame::Legacy { address, command }, len);
    }
    let data_end = match framing {
        Framing::Checksum => len - 1,
        Framing::Crc => len - 2,
    };
    let data = &f[4..data_end];
    let (expected, actual) = match framing {
        Framing::Checksum => (u16::from(sum7(data)), u16::from(f[len - 1])),
        Framing::Crc => (
            crc14(data),
            u16::from(f[len - 2]) | (u16::from(f[len - 1]) << 7),
        ),
    };
    if let Err(e) = check(CheckField::Data, expected, actual) {
        return Parsed::Invalid(e, len);
    }
    let ty = f[2];
    let frame = match command {
        packet::SET => {
            packet::decode_set(ty, [data[0], data[1], data[2], data[3]]).map(|command| Frame::Set {
                address,
                framing,
                command,
            })
        }
        packet::GET => packet::decode_get(ty, [data[0], data[1]]).map(|request| Frame::Get {
            address,
            framing,
            request,
        }),
        _ => packet::decode_reply(ty, [data[0], data[1], data[2], data[3]]).map(|reply| {
            Frame::Reply {
                address,
                framing,
                reply,
            }
        }),
    };
    match frame {
        Ok(frame) => Parsed::Frame(frame, len),
        Err(m) => Parsed::Invalid(DecodeError::Malformed(m), len),
    }
}

fn push_packet(
    out: &mut Vec<u8>,
    address: Address,
    framing: Framing,
    command: u8,
    ty: u8,
    data: &[u8],
) {
    let header = [address.frame_byte(framing), command, ty];
    out.extend_from_slice(&header);
    match framing {
        Framing::Checksum => {
            out.push(sum7(&header));
            out.extend_from_slice(data);
            out.push(sum7(data));
        }
        Framing::Crc => {
            out.push(crc7(&header));
            out.extend_from_slice(data);
            let c = crc14(data);
            out.push((c & 0x7F) as u8);
            out.push((c >> 7) as u8);
        }
    }
}

impl Frame {
    pub fn address(&self) -> Address {
        match self {
            Frame::Legacy { address, .. }
            | Frame::Set { address, .. }
            | Frame::Get { address, .. }
            | Frame::Reply { address, .. } => *address,
        }
    }

    /// Append this frame's bytes to `out`; returns how many were appended. On error nothing
    /// is appended.
    pub fn encode(&self, out: &mut Vec<u8>) -> Result<usize, EncodeError> {
        let before = out.len();
        match self {
            Frame::Legacy { address, command } => {
                let (cmd, data) = command.to_bytes()?;
                let header = [address.get(), cmd, data];
                out.extend_from_slice(&header);
                out.push(sum7(&header));
            }
            Frame::Set {
                address,
                framing,
                command,
            } => {
                let (ty, data) = packet::encode_set(command)?;
                push_packet(out, *address, *framing, packet::SET, ty, &data);
            }
            Frame::Get {
                address,
                framing,
                request,
            } => {
                let (ty, data) = packet::encode_get(request);
                push_packet(out, *address, *framing, packet::GET, ty, &data);
            }
            Frame::Reply {
                address,
                framing,
                reply,
            } => {
                let (ty, data) = packet::encode_reply(reply)?;
                push_packet(out, *address, *framing, packet::REPLY, ty, &data);
            }
        }
        Ok(out.len() - before)
    }

    /// This frame's bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>, EncodeError> {
        let mut out = Vec::with_capacity(MAX_FRAME_LEN);
        self.encode(&mut out)?;
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sabertooth::packet::{GetKind, SetKind};
    use crate::sabertooth::types::{Channel, Target};

    fn addr(a: u8) -> Address {
        Address::new(a).expect("valid test address")
    }

    #[test]
    fn crc_test_vector_encodes_and_parses() {
        let frame = Frame::Get {
            address: addr(128),
            framing: Framing::Crc,
            request: GetRequest {
                kind: GetKind::Value,
                raw: false,
                target: Target::Motor,
                channel: Channel::One,
            },
        };
        let bytes = [240, 41, 0, 109, 77, 49, 6, 36];
        assert_eq!(frame.to_bytes(), Ok(bytes.to_vec()));
        assert_eq!(parse(&bytes), Parsed::Frame(frame, 8));
    }

    #[test]
    fn manual_legacy_example() {
        let frame = Frame::Legacy {
            address: addr(130),
            command: LegacyCommand::MotorForward {
                motor: Channel::One,
                speed: 64,
            },
        };
        assert_eq!(frame.to_bytes(), Ok(vec![130, 0, 64, 66]));
    }

    #[test]
    fn set_checksum_layout() {
        let frame = Frame::Set {
            address: addr(128),
            framing: Framing::Checksum,
            command: SetCommand {
                kind: SetKind::Value,
                value: -2047,
                target: Target::Motor,
                channel: Channel::Two,
            },
        };
        let b = frame.to_bytes().expect("encodes");
        assert_eq!(b, vec![128, 40, 1, 41, 0x7F, 0x0F, 77, 50, 13]);
    }

    #[test]
    fn incomplete_is_not_invalid() {
        let bytes = [240, 41, 0, 109, 77, 49, 6, 36];
        for n in 0..bytes.len() {
            assert_eq!(parse(&bytes[..n]), Parsed::Incomplete, "prefix {n}");
        }
    }

    #[test]
    fn bad_checksums_carry_expected_and_actual_and_consume_the_frame() {
        let mut bytes = vec![240, 41, 0, 109, 77, 49, 6, 36];
        bytes[7] = 37;
        assert_eq!(
            parse(&bytes),
            Parsed::Invalid(
                DecodeError::Checksum {
                    field: CheckField::Data,
                    expected: 4614,
                    actual: 6 + 37 * 128
                },
                8
            )
        );
        assert_eq!(
            parse(&[130, 0, 64, 67]),
            Parsed::Invalid(
                DecodeError::Checksum {
                    field: CheckField::Legacy,
                    expected: 66,
                    actual: 67
                },
                4
            )
        );
    }

    #[test]
    fn garbage_is_skipped_up_to_the_next_start_byte() {
        assert_eq!(parse(&[1, 2, 3, 130, 0]), Parsed::Garbage(3));
        // A candidate containing another start byte restarts there.
        assert_eq!(parse(&[130, 0, 130, 0, 64, 66]), Parsed::Garbage(2));
        // CRC framing with a legacy command number is not a frame.
        assert_eq!(parse(&[0xF0, 0, 64, 66]), Parsed::Garbage(1));
        assert_eq!(parse(&[0x80, 0x90]), Parsed::Garbage(1));
    }
}
