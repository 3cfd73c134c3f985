//! Scomber simulated plant: physics of the paper and emulated hardware.
