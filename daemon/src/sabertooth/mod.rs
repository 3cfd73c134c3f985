//! Sabertooth 2x32 motor driver: the wire protocols as a sans-IO codec, the serial link that
//! owns the port, and the driver's own side for the simulated plant.
//!
//! Protocol facts: `shared/hardware/sabertooth-2x32.md`. Layout, one purpose per file:
//!
//! - [`checksum`], [`crc`]: the 7-bit sum and the CRC7/CRC14 of the two framings.
//! - [`types`]: address, channel, target, framing, encode error.
//! - [`legacy`]: legacy 4-byte packetized-serial commands.
//! - [`packet`]: 2x32 packet-serial Set/Get and Reply.
//! - [`frame`]: bytes on the wire; parsing one frame ("incomplete" is not "invalid").
//! - [`decoder`]: incremental decoder over a byte stream (both ends of the line).
//! - [`scaling`]: duty, ramp time, read-back units.
//! - [`link`]: the host side: sans-IO core ([`link::core`]), configuration, and the shell
//!   that owns the serial port ([`link::LinkHandle`]).
//! - [`driver`]: the emulated 2x32 (sans-IO, stepped with `now_s`) for the plant.

pub mod checksum;
pub mod crc;
pub mod decoder;
pub mod driver;
pub mod frame;
pub mod legacy;
pub mod link;
pub mod packet;
pub mod scaling;
pub mod types;

pub use decoder::{Decoder, DecoderStats};
pub use driver::{DriverConfig, EmulatedDriver};
pub use frame::{CheckField, DecodeError, Frame, Parsed};
pub use legacy::{BaudRate, LegacyCommand};
pub use link::{LinkConfig, LinkError, LinkHandle, LinkStatus, MotorDuties, Protocol};
pub use packet::{GetKind, GetRequest, Reply, SetCommand, SetKind};
pub use types::{Address, Channel, EncodeError, Framing, Target};
