//! Scomber simulated plant: the paper's physics and the hardware it stands in for.

pub mod hil;
pub mod imu;
pub mod rng;
