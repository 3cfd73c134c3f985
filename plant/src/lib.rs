//! Scomber simulated plant: physics of the paper and emulated hardware.

// --- PLANT-B: body, tail, integrator, assembled vehicle, sweep ---
pub mod body;
pub mod integrator;
pub mod tail;
