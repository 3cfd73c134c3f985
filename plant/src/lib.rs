//! Scomber simulated plant: the paper's physics and the hardware it stands in for.

// PLANT-A: mechanism, fins, motors, fin drive, shared parameter errors.
pub mod fin;
pub mod fin_drive;
pub mod mechanism;
pub mod motor;
pub mod params;

// --- PLANT-B: body, tail, integrator, assembled vehicle, sweep ---
pub mod body;
pub mod calibration;
pub mod integrator;
pub mod plot;
pub mod sweep;
pub mod tail;
pub mod vehicle;

// Emulated hardware and sensors.
pub mod bench;
pub mod hil;
pub mod imu;
pub mod rng;
pub mod sim;
pub mod sim_config;
