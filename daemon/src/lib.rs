//! Scomber control daemon library.
//!
//! The daemon is a functional core wrapped in an imperative shell (see `../shared/DESIGN.md`):
//!
//! - [`sabertooth`]: the Sabertooth 2x32 motor-driver protocols as a sans-IO codec, the async
//!   serial link that owns the port, and the driver's own side (used by the simulated plant).
//! - [`ahrs`]: the serial AHRS driver `scomber-ahrs` (VectorNav, NMEA 0183 heading/rate of
//!   turn): sans-IO decoder, frame conversion, and its shell.
//! - [`bus`]: the vehicle bus contract: `#[repr(C)]` zero-copy message types and iceoryx2
//!   service names shared by every process.
//! - [`mission_file`]: mission files (waypoints or heading legs), shared by scomberctl and the sim.
//! - [`ngc`]: navigation, guidance, control and fin/tail-drive scheduling as plain structs
//!   stepped with measurements and `dt`; no clocks, no I/O.
//! - [`service`]: the imperative shell: clocks, control thread, encoder files, systemd.
//! - [`signals`]: the one flag-setting signal handler installer of the shells.
//! - [`time`]: `CLOCK_MONOTONIC` and [`time::Mono`], the instant type simulated time can drive.
//! - [`ctl`]: scomberctl, the operator tool (command line, mission files, views).
//! - [`params`]: parameter tables (key, unit, range, meaning) behind validation and the README.
//! - [`vocabulary`]: modes, faults, rejection reasons shared by the core and the bus.
//! - `wire_enum!`: the one declaration of every enum carried on a wire as an integer.

#[macro_use]
mod wire_enum;

pub mod ahrs;
pub mod bus;
pub mod ctl;
pub mod gnss;
pub mod mission_file;
pub mod ngc;
pub mod params;
pub mod sabertooth;
pub mod service;
pub mod signals;
pub mod time;
pub mod vocabulary;
