//! The serial AHRS driver (`scomber-ahrs`): reads a heading sensor's serial stream and
//! publishes [`crate::bus::ImuSample`]s on `<prefix>/imu`, where the daemon reads them.
//!
//! A separate process rather than a thread of scomberd: the bus topic is already the contract
//! (the simulated plant publishes on it today), so the driver is one more peer and the daemon
//! does not change; a stalled port, a flood of garbage or a driver fault cannot stall or take
//! down the control loop, and the daemon's IMU-stale failsafe already covers a driver that
//! stops; systemd restarts it on its own; it needs only the sensor's tty. The cost, one bus hop,
//! is microseconds (README, benchmark row 4) against a 10 ms sample period.
//!
//! - [`line`](mod@line): incremental, resynchronising framing of `$...*HH` sentences, checksum counted.
//! - [`vectornav`]: VectorNav VN-100 `$VNYMR` (register 27).
//! - [`nmea0183`]: NMEA 0183 `HDT` (via the `nmea` crate), `ROT`, `HDG`.
//! - [`frames`]: the one conversion from the sensors' frames to the bus's.
//! - [`decoder`]: bytes to [`reading::Reading`]s; [`assemble`]: readings to samples.
//! - [`config`]: `[ahrs]`; [`shell`]: the serial port, reconnects, staleness, the bus.

pub mod assemble;
pub mod config;
pub mod decoder;
pub mod frames;
pub mod line;
pub mod nmea0183;
pub mod reading;
pub mod shell;
pub mod vectornav;

pub use assemble::SampleAssembler;
pub use config::AhrsConfig;
pub use decoder::{AhrsDecoder, Decoded, DecoderStats};
pub use reading::Reading;
