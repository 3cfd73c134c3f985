//! Small value types shared by every Sabertooth frame: driver address, channel, target,
//! framing, and the encode error.
//!
//! Facts from `shared/hardware/sabertooth-2x32.md`: addresses 128..=135 (DIP switches);
//! targets are ASCII letters ('M' motor, 'P' power, 'R' ramp, 'Q' freewheel, 'T' current
//! limit); channels '1', '2', '*' (all).

use thiserror::Error;

/// A driver address, 128..=135 as set by the DIP switches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Address(u8);

impl Address {
    pub const MIN: u8 = 128;
    pub const MAX: u8 = 135;

    /// `None` outside 128..=135.
    pub fn new(value: u8) -> Option<Address> {
        (Self::MIN..=Self::MAX)
            .contains(&value)
            .then_some(Address(value))
    }

    pub fn get(self) -> u8 {
        self.0
    }

    /// First byte of a frame: the address itself with checksum framing, `address + 112`
    /// (i.e. `0xF0..=0xF7`) with CRC framing.
    pub fn frame_byte(self, framing: Framing) -> u8 {
        match framing {
            Framing::Checksum => self.0,
            Framing::Crc => self.0 | 0xF0,
        }
    }

    /// Inverse of [`Address::frame_byte`].
    pub fn from_frame_byte(byte: u8) -> Option<(Address, Framing)> {
        match byte {
            0x80..=0x87 => Some((Address(byte), Framing::Checksum)),
            0xF0..=0xF7 => Some((Address(0x80 | (byte & 0x07)), Framing::Crc)),
            _ => None,
        }
    }
}

impl Default for Address {
    fn default() -> Self {
        Address(128)
    }
}

/// How a 2x32 packet frame is protected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Framing {
    /// Two 7-bit sums (`sum7`).
    #[default]
    Checksum,
    /// CRC7 over the header, CRC14 over the data (one byte longer).
    Crc,
}

/// Motor channel of the dual driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Channel {
    One,
    Two,
    /// `'*'`: every channel (packet serial only).
    All,
}

impl Channel {
    pub fn byte(self) -> u8 {
        match self {
            Channel::One => b'1',
            Channel::Two => b'2',
            Channel::All => b'*',
        }
    }

    pub fn from_byte(byte: u8) -> Option<Channel> {
        match byte {
            b'1' => Some(Channel::One),
            b'2' => Some(Channel::Two),
            b'*' => Some(Channel::All),
            _ => None,
        }
    }

    /// 0 for channel 1, 1 for channel 2, `None` for all.
    pub fn index(self) -> Option<usize> {
        match self {
            Channel::One => Some(0),
            Channel::Two => Some(1),
            Channel::All => None,
        }
    }
}

/// `1`, `2` or `*`, as the driver's documentation and the configuration files write them.
impl std::fmt::Display for Channel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Channel::One => "1",
            Channel::Two => "2",
            Channel::All => "*",
        })
    }
}

/// A motor channel in a configuration file is the integer `1` or `2` (one motor each; `All`
/// is no motor's channel, so it cannot be configured).
impl<'de> serde::Deserialize<'de> for Channel {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        match i64::deserialize(deserializer)? {
            1 => Ok(Channel::One),
            2 => Ok(Channel::Two),
            n => Err(serde::de::Error::custom(format!(
                "motor channel {n} is out of range: allowed 1 or 2"
            ))),
        }
    }
}

wire_enum! {
    /// What a packet-serial Set/Get addresses; the wire value is its letter.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
    pub enum Target: u8, decode from_byte, encode byte {
        /// 'M': motor output.
        Motor = b'M',
        /// 'P': power output.
        Power = b'P',
        /// 'R': ramping.
        Ramp = b'R',
        /// 'Q': freewheel.
        Freewheel = b'Q',
        /// 'T': current limit.
        CurrentLimit = b'T',
    }
}

/// A command value that cannot be put on the wire.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum EncodeError {
    #[error("{field} = {value} is outside {min}..={max}")]
    OutOfRange {
        field: &'static str,
        value: i32,
        min: i32,
        max: i32,
    },
    #[error("legacy packetized serial addresses motor 1 or 2, not all channels")]
    LegacyChannelAll,
    #[error("command {0} is a 2x32 packet-serial command (Set 40, Get 41, Reply 73), not legacy")]
    ReservedCommand(u8),
}

/// `Ok(())` if `min <= value <= max`, else [`EncodeError::OutOfRange`].
pub(crate) fn check_range(
    field: &'static str,
    value: i32,
    min: i32,
    max: i32,
) -> Result<(), EncodeError> {
    if (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(EncodeError::OutOfRange {
            field,
            value,
            min,
            max,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn address_range_and_frame_bytes() {
        assert_eq!(Address::new(127), None);
        assert_eq!(Address::new(136), None);
        for a in 128..=135u8 {
            let addr = Address::new(a).expect("in range");
            for framing in [Framing::Checksum, Framing::Crc] {
                let byte = addr.frame_byte(framing);
                assert_eq!(Address::from_frame_byte(byte), Some((addr, framing)));
            }
        }
        assert_eq!(
            Address::new(128).map(|a| a.frame_byte(Framing::Crc)),
            Some(240)
        );
        assert_eq!(Address::from_frame_byte(0x88), None);
        assert_eq!(Address::from_frame_byte(0x7F), None);
    }

    #[test]
    fn targets_and_channels_round_trip() {
        for t in Target::ALL {
            assert_eq!(Target::from_byte(t.byte()), Some(t));
        }
        for c in [Channel::One, Channel::Two, Channel::All] {
            assert_eq!(Channel::from_byte(c.byte()), Some(c));
        }
        assert_eq!(Target::from_byte(b'X'), None);
        assert_eq!(Channel::from_byte(b'3'), None);
    }
}
