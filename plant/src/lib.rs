//! Scomber simulated plant: the paper's physics and the hardware it stands in for.

// PLANT-A: mechanism, fins, motors, fin drive, shared parameter errors.
pub mod fin;
pub mod fin_drive;
pub mod mechanism;
pub mod motor;
pub mod params;

// Emulated hardware and sensors.
pub mod hil;
pub mod imu;
pub mod rng;
