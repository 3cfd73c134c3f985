//! Hardware-in-the-loop emulation: the physics in real time behind the hardware interfaces the
//! daemon uses on the vehicle (serial port, counter files, IMU samples on the bus), plus the
//! plant's ground truth on `<prefix>/plant/truth`.
//!
//! - [`crate::sim_config`]: `[plant]` of sim.toml and the daemon's sections the plant reads.
//! - [`core`]: the one [emulated hardware](crate::emulator) stepped with the plant clock
//!   (sans-IO), and what is due when.
//! - [`truth`]: the ground-truth payload and its publisher/subscriber.
//! - [`counters`]: the emulated Linux counter `count` files.
//! - [`pty`]: the driver's serial port (a pty behind a symlink).
//! - [`ahrs_out`]: the emulated serial AHRS's sentences (VectorNav `$VNYMR`, NMEA `ROT`/`HDT`);
//!   [`imu_sink`]: where IMU readings go (the bus, or that AHRS on a pty).
//! - [`fix_out`]: the emulated position fixes, on `<prefix>/position_fix` (when enabled).
//! - [`signals`], [`run`]: the real-time shell (`scomber-plant hil`; SIGTERM/SIGINT stop it,
//!   SIGUSR1 pulls/plugs the emulated serial cable).
//!
//! The cross-process suite is `tests/hil_closed_loop.rs` in the root package.

pub mod ahrs_out;
pub mod core;
pub mod counters;
pub mod fix_out;
pub mod imu_sink;
pub mod pty;
pub mod run;
pub mod signals;
pub mod truth;

pub use crate::sim_config::{PlantTable, SimConfig, SimConfigError};
pub use core::{HilCore, TickOutput};
pub use run::{HilError, run_hil};
pub use truth::{PlantTruth, TRUTH_QOS, TruthPublisher, TruthSubscriber, truth_service_name};
