//! Sabertooth 2x32 packet-serial Set/Get commands and their Reply (14-bit values, read-back).
//!
//! Models section 2 of `shared/hardware/sabertooth-2x32.md`: command numbers Set 40, Get 41,
//! Reply 73; byte 2 is the type (Set: Value 0x00, KeepAlive 0x10, Shutdown 0x20, Timeout 0x40;
//! Get: Value 0x00, Battery 0x10, Current 0x20, Temperature 0x40, +2 for unscaled units;
//! bit 0 = negative value); values are a 14-bit magnitude in two 7-bit bytes (low first).
//! This module maps typed frames to and from their type byte and data bytes; the framing
//! (checksums or CRCs) is in [`super::frame`].

use super::types::{Channel, EncodeError, Target, check_range};

pub const SET: u8 = 40;
pub const GET: u8 = 41;
pub const REPLY: u8 = 73;

/// Largest 14-bit magnitude.
pub const VALUE_MAX: i16 = 0x3FFF;
/// Motor values are meaningful in -2047..=2047.
pub const MOTOR_MAX: i16 = 2047;

/// `true` for the command numbers that start 2x32 packet frames.
pub fn is_packet_command(command: u8) -> bool {
    matches!(command, SET | GET | REPLY)
}

wire_enum! {
    /// What a Set changes (its wire value is the type byte without the sign bit).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
    pub enum SetKind: u8, decode from_bits, encode bits {
        /// 0x00: the target's value (motor value -2047..=2047, ramp, ...).
        Value = 0x00,
        /// 0x10: resets the driver's serial timeout without changing anything.
        KeepAlive = 0x10,
        /// 0x20: value != 0 shuts the target down (hard brake), 0 starts it up again.
        Shutdown = 0x20,
        /// 0x40: serial timeout; value in milliseconds (assumed from the vendor library's
        /// argument name; verify on hardware), 0 disables it.
        Timeout = 0x40,
    }
}

wire_enum! {
    /// What a Get asks for (and a Reply answers); its wire value is the type byte without the
    /// unscaled and sign bits.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
    pub enum GetKind: u8, decode from_bits, encode bits {
        /// 0x00: the target's current value (e.g. motor value -2047..=2047).
        Value = 0x00,
        /// 0x10: battery voltage, value / 10 = volts.
        Battery = 0x10,
        /// 0x20: motor current (scale: sources disagree, see the link's
        /// `current_scale_a_per_unit`).
        Current = 0x20,
        /// 0x40: temperature, value = degrees C.
        Temperature = 0x40,
    }
}

/// A Set command (host to driver).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SetCommand {
    pub kind: SetKind,
    /// -16383..=16383; motor values -2047..=2047.
    pub value: i16,
    pub target: Target,
    pub channel: Channel,
}

/// A Get request (host to driver).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct GetRequest {
    pub kind: GetKind,
    /// Ask for unscaled units (type + 2).
    pub raw: bool,
    pub target: Target,
    pub channel: Channel,
}

/// A Reply (driver to host) to a [`GetRequest`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Reply {
    pub kind: GetKind,
    pub raw: bool,
    /// -16383..=16383.
    pub value: i16,
    pub target: Target,
    pub channel: Channel,
}

impl Reply {
    /// The request this reply answers.
    pub fn request(&self) -> GetRequest {
        GetRequest {
            kind: self.kind,
            raw: self.raw,
            target: self.target,
            channel: self.channel,
        }
    }
}

/// Why a well-framed packet has no typed meaning.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Malformed {
    Type(u8),
    Target(u8),
    Channel(u8),
}

/// `(type bit 0, lo, hi)` for a signed 14-bit value.
pub(crate) fn split_value(value: i16) -> Result<(u8, u8, u8), EncodeError> {
    check_range(
        "value",
        i32::from(value),
        -i32::from(VALUE_MAX),
        i32::from(VALUE_MAX),
    )?;
    let neg = u8::from(value < 0);
    let mag = value.unsigned_abs();
    Ok((neg, (mag & 0x7F) as u8, ((mag >> 7) & 0x7F) as u8))
}

pub(crate) fn join_value(neg: bool, lo: u8, hi: u8) -> i16 {
    let mag = (i16::from(hi & 0x7F) << 7) | i16::from(lo & 0x7F);
    if neg { -mag } else { mag }
}

/// Type byte and four data bytes of a Set: `(type|neg, [lo, hi, target, channel])`.
pub(crate) fn encode_set(cmd: &SetCommand) -> Result<(u8, [u8; 4]), EncodeError> {
    let (neg, lo, hi) = split_value(cmd.value)?;
    Ok((
        cmd.kind.bits() | neg,
        [lo, hi, cmd.target.byte(), cmd.channel.byte()],
    ))
}

pub(crate) fn decode_set(ty: u8, data: [u8; 4]) -> Result<SetCommand, Malformed> {
    let kind = SetKind::from_bits(ty & !1).ok_or(Malformed::Type(ty))?;
    Ok(SetCommand {
        kind,
        value: join_value(ty & 1 != 0, data[0], data[1]),
        target: Target::from_byte(data[2]).ok_or(Malformed::Target(data[2]))?,
        channel: Channel::from_byte(data[3]).ok_or(Malformed::Channel(data[3]))?,
    })
}

/// Type byte and two data bytes of a Get: `(type, [target, channel])`.
pub(crate) fn encode_get(req: &GetRequest) -> (u8, [u8; 2]) {
    let raw = if req.raw { 2 } else { 0 };
    (
        req.kind.bits() | raw,
        [req.target.byte(), req.channel.byte()],
    )
}

fn kind_and_raw(ty: u8) -> Result<(GetKind, bool), Malformed> {
    let kind = GetKind::from_bits(ty & !0x03).ok_or(Malformed::Type(ty))?;
    Ok((kind, ty & 2 != 0))
}

pub(crate) fn decode_get(ty: u8, data: [u8; 2]) -> Result<GetRequest, Malformed> {
    if ty & 1 != 0 {
        return Err(Malformed::Type(ty));
    }
    let (kind, raw) = kind_and_raw(ty)?;
    Ok(GetRequest {
        kind,
        raw,
        target: Target::from_byte(data[0]).ok_or(Malformed::Target(data[0]))?,
        channel: Channel::from_byte(data[1]).ok_or(Malformed::Channel(data[1]))?,
    })
}

pub(crate) fn encode_reply(reply: &Reply) -> Result<(u8, [u8; 4]), EncodeError> {
    let (neg, lo, hi) = split_value(reply.value)?;
    let raw = if reply.raw { 2 } else { 0 };
    Ok((
        reply.kind.bits() | raw | neg,
        [lo, hi, reply.target.byte(), reply.channel.byte()],
    ))
}

pub(crate) fn decode_reply(ty: u8, data: [u8; 4]) -> Result<Reply, Malformed> {
    let (kind, raw) = kind_and_raw(ty)?;
    Ok(Reply {
        kind,
        raw,
        value: join_value(ty & 1 != 0, data[0], data[1]),
        target: Target::from_byte(data[2]).ok_or(Malformed::Target(data[2]))?,
        channel: Channel::from_byte(data[3]).ok_or(Malformed::Channel(data[3]))?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_split_is_seven_bit_low_first() {
        assert_eq!(split_value(2047), Ok((0, 0x7F, 0x0F)));
        assert_eq!(split_value(-1023), Ok((1, 0x7F, 0x07)));
        assert_eq!(join_value(true, 0x7F, 0x07), -1023);
        assert!(split_value(16384).is_err());
        assert!(split_value(i16::MIN).is_err());
    }

    #[test]
    fn get_type_with_negative_bit_is_malformed() {
        assert_eq!(decode_get(0x11, [b'M', b'1']), Err(Malformed::Type(0x11)));
        assert_eq!(
            decode_set(0x30, [0, 0, b'M', b'1']),
            Err(Malformed::Type(0x30))
        );
    }
}
