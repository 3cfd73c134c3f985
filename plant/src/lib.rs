//! Scomber simulated plant: the paper's physics and the hardware it stands in for.
//!
//! - [`physics`]: the vehicle model of Costa et al. 2022 (mechanism, fins, fin drive, gearmotors,
//!   body and tail multibody, integrator, IMU model, parameters).
//! - [`emulator`]: the one emulated hardware (Sabertooth 2x32, gearmotors with encoders, IMU)
//!   behind both `hil` and the lockstep.
//! - [`ideal_hardware`]: the ideal-motor player's core (driver + ideal motors) for harnesses
//!   that play the vehicle without the physics.
//! - [`lockstep`]: the daemon against the plant in simulated time, deterministic and faster than
//!   real time.
//! - [`hil`]: the real-time shell: the plant behind a pty, counter files and the bus, for the
//!   daemon as a process.
//! - [`studies`]: what is run on the plant: the Table 3 sweep, the controller's calibration,
//!   heading steps, missions, their plots.
//! - [`sim_config`]: `configs/sim.toml` as the plant reads it.

pub mod emulator;
pub mod hil;
pub mod ideal_hardware;
pub mod lockstep;
pub mod physics;
pub mod rng;
pub mod sim_config;
pub mod studies;
