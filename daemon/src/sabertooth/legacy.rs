//! Legacy "Packetized Serial" commands (4-byte frames), which every Sabertooth speaks.
//!
//! Models section 1 of `shared/hardware/sabertooth-2x32.md`: frame
//! `[address, command, data, sum7(address, command, data)]`, every byte after the address
//! 0..=127. This module maps typed commands to and from `(command, data)`; framing is in
//! [`super::frame`]. On the 2x32 these give 8-bit motor resolution and no read-back.

use super::types::{Channel, EncodeError, check_range};

wire_enum! {
    /// Baud-rate settings of command 15 (stored in the driver's EEPROM; it restarts after it);
    /// the wire value is the command's data byte.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
    pub enum BaudRate: u8, decode from_data {
        B2400 = 1,
        B9600 = 2,
        B19200 = 3,
        B38400 = 4,
        B115200 = 5,
    }
}

impl BaudRate {
    pub fn bits_per_s(self) -> u32 {
        match self {
            BaudRate::B2400 => 2400,
            BaudRate::B9600 => 9600,
            BaudRate::B19200 => 19200,
            BaudRate::B38400 => 38400,
            BaudRate::B115200 => 115200,
        }
    }

    pub fn from_bits_per_s(baud: u32) -> Option<BaudRate> {
        Self::ALL.into_iter().find(|b| b.bits_per_s() == baud)
    }
}

/// One legacy packetized-serial command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LegacyCommand {
    /// Commands 0 (motor 1) / 4 (motor 2): forward, `speed` 0..=127.
    MotorForward { motor: Channel, speed: u8 },
    /// Commands 1 (motor 1) / 5 (motor 2): backward, `speed` 0..=127.
    MotorBackward { motor: Channel, speed: u8 },
    /// Commands 6 (motor 1) / 7 (motor 2): 7-bit signed, `value` -64..=63 sent as
    /// `value + 64` (0 full reverse, 64 stop, 127 full forward).
    MotorSigned { motor: Channel, value: i8 },
    /// Command 2: minimum battery voltage, `data = (V - 6) * 5`, 0..=120.
    MinVoltage { data: u8 },
    /// Command 3: maximum battery voltage, `data` 0..=127 (sources differ on the scale,
    /// see [`LegacyCommand::max_voltage_from_volts`]).
    MaxVoltage { data: u8 },
    /// Command 14: serial timeout in units of 100 ms, 0 = disabled, 0..=127.
    SerialTimeout { units_100ms: u8 },
    /// Command 15: baud rate.
    Baud(BaudRate),
    /// Command 16: ramping, 1..=10 fast, 11..=20 slow, 21..=80 intermediate.
    Ramping { setting: u8 },
    /// Command 17: deadband 0..=127 (default 3).
    Deadband { data: u8 },
    /// Any other command (mixed mode 8..=13, unknown numbers, out-of-spec data), kept
    /// losslessly so that a decoder never has to fail on a well-framed packet.
    Other { command: u8, data: u8 },
}

fn motor_command(motor: Channel, for_one: u8, for_two: u8) -> Result<u8, EncodeError> {
    match motor {
        Channel::One => Ok(for_one),
        Channel::Two => Ok(for_two),
        Channel::All => Err(EncodeError::LegacyChannelAll),
    }
}

impl LegacyCommand {
    /// `data` of command 2 for a minimum voltage in volts (6..=30 V).
    pub fn min_voltage_from_volts(volts: f64) -> Result<LegacyCommand, EncodeError> {
        let data = ((volts - 6.0) * 5.0).round();
        check_range("min_voltage_data", float_to_i32(data), 0, 120)?;
        Ok(LegacyCommand::MinVoltage { data: data as u8 })
    }

    /// `data` of command 3 for a maximum voltage in volts, using `V * 5.12` (one of the two
    /// scales the sources give; verify on hardware).
    pub fn max_voltage_from_volts(volts: f64) -> Result<LegacyCommand, EncodeError> {
        let data = (volts * 5.12).round();
        check_range("max_voltage_data", float_to_i32(data), 0, 127)?;
        Ok(LegacyCommand::MaxVoltage { data: data as u8 })
    }

    /// `(command, data)` bytes, both 0..=127.
    pub fn to_bytes(self) -> Result<(u8, u8), EncodeError> {
        let seven = |field, v: u8| check_range(field, i32::from(v), 0, 127).map(|_| v);
        Ok(match self {
            LegacyCommand::MotorForward { motor, speed } => {
                (motor_command(motor, 0, 4)?, seven("speed", speed)?)
            }
            LegacyCommand::MotorBackward { motor, speed } => {
                (motor_command(motor, 1, 5)?, seven("speed", speed)?)
            }
            LegacyCommand::MotorSigned { motor, value } => {
                check_range("signed_value", i32::from(value), -64, 63)?;
                (motor_command(motor, 6, 7)?, (i16::from(value) + 64) as u8)
            }
            LegacyCommand::MinVoltage { data } => {
                check_range("min_voltage_data", i32::from(data), 0, 120)?;
                (2, data)
            }
            LegacyCommand::MaxVoltage { data } => (3, seven("max_voltage_data", data)?),
            LegacyCommand::SerialTimeout { units_100ms } => {
                (14, seven("serial_timeout_units_100ms", units_100ms)?)
            }
            LegacyCommand::Baud(b) => (15, b as u8),
            LegacyCommand::Ramping { setting } => {
                check_range("ramping", i32::from(setting), 1, 80)?;
                (16, setting)
            }
            LegacyCommand::Deadband { data } => (17, seven("deadband", data)?),
            LegacyCommand::Other { command, data } => {
                if super::packet::is_packet_command(command) {
                    return Err(EncodeError::ReservedCommand(command));
                }
                (seven("command", command)?, seven("data", data)?)
            }
        })
    }

    /// Typed command for `(command, data)` (both already known to be 0..=127).
    pub fn from_bytes(command: u8, data: u8) -> LegacyCommand {
        let other = LegacyCommand::Other { command, data };
        match command {
            0 => LegacyCommand::MotorForward {
                motor: Channel::One,
                speed: data,
            },
            1 => LegacyCommand::MotorBackward {
                motor: Channel::One,
                speed: data,
            },
            4 => LegacyCommand::MotorForward {
                motor: Channel::Two,
                speed: data,
            },
            5 => LegacyCommand::MotorBackward {
                motor: Channel::Two,
                speed: data,
            },
            6 | 7 => LegacyCommand::MotorSigned {
                motor: if command == 6 {
                    Channel::One
                } else {
                    Channel::Two
                },
                value: (i16::from(data) - 64) as i8,
            },
            2 if data <= 120 => LegacyCommand::MinVoltage { data },
            3 => LegacyCommand::MaxVoltage { data },
            14 => LegacyCommand::SerialTimeout { units_100ms: data },
            15 => BaudRate::from_data(data).map_or(other, LegacyCommand::Baud),
            16 if (1..=80).contains(&data) => LegacyCommand::Ramping { setting: data },
            17 => LegacyCommand::Deadband { data },
            _ => other,
        }
    }
}

fn float_to_i32(v: f64) -> i32 {
    if v.is_nan() {
        i32::MIN
    } else {
        v.clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn voltage_helpers_follow_the_fact_sheet() {
        assert_eq!(
            LegacyCommand::min_voltage_from_volts(12.0),
            Ok(LegacyCommand::MinVoltage { data: 30 })
        );
        assert!(LegacyCommand::min_voltage_from_volts(5.0).is_err());
        assert!(LegacyCommand::min_voltage_from_volts(f64::NAN).is_err());
        assert_eq!(
            LegacyCommand::max_voltage_from_volts(16.0),
            Ok(LegacyCommand::MaxVoltage { data: 82 })
        );
    }

    #[test]
    fn signed_motor_stop_is_64() {
        let cmd = LegacyCommand::MotorSigned {
            motor: Channel::Two,
            value: 0,
        };
        assert_eq!(cmd.to_bytes(), Ok((7, 64)));
    }

    #[test]
    fn out_of_range_values_are_refused() {
        let bad = [
            LegacyCommand::MotorForward {
                motor: Channel::One,
                speed: 128,
            },
            LegacyCommand::MotorSigned {
                motor: Channel::One,
                value: 64,
            },
            LegacyCommand::MotorForward {
                motor: Channel::All,
                speed: 1,
            },
            LegacyCommand::Ramping { setting: 0 },
            LegacyCommand::Ramping { setting: 81 },
            LegacyCommand::MinVoltage { data: 121 },
        ];
        for cmd in bad {
            assert!(cmd.to_bytes().is_err(), "{cmd:?}");
        }
    }
}
