//! The GNSS fix source (`scomber-gnss`): reads a GNSS receiver's NMEA 0183 stream and publishes
//! [`crate::bus::PositionFix`]es (world frame, 1σ, source `gnss`) on `<prefix>/position_fix`,
//! where the daemon's navigation fuses them with the dead reckoning
//! ([`crate::ngc::position_fix`]).
//!
//! A process of its own rather than a mode of `scomber-ahrs`: the receiver is a separate device
//! on its own port (often its own baud rate), and it publishes another topic; in one process a
//! receiver that hangs up or floods would take the heading down with it, and the heading is
//! what the daemon fails safe without, the fixes are not. What is shared is shared as code: the
//! `$...*HH` framing ([`crate::ahrs::line`]), the number parsing, the bus publisher pattern.
//!
//! - [`nmea_fix`]: `GGA` and `RMC` through the `nmea` crate.
//! - [`local_frame`]: the one latitude/longitude to world conversion (a tangent plane at the
//!   configured origin).
//! - [`decoder`]: bytes to world fixes with their σ (UERE × HDOP), counted.
//! - [`config`]: `[gnss]`; [`shell`]: the serial port, reconnects, the bus.

pub mod config;
pub mod decoder;
pub mod local_frame;
pub mod nmea_fix;
pub mod shell;

pub use config::GnssConfig;
pub use decoder::{GnssDecoded, GnssDecoder, GnssStats, LocalFix};
pub use local_frame::LocalFrame;
