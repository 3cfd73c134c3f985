//! Typed, validated vehicle parameters: the shared error type and range checks.
//!
//! Each `[section]` of `configs/vehicle.toml` deserialises (serde, `deny_unknown_fields`) into a
//! params struct owned by the module that uses it; each struct has
//! `validate(&self, section: &str) -> Result<(), ParamError>` built from the helpers here.

pub mod error;
pub mod water;

pub use error::{ParamError, check_closed, check_open_closed};
pub use water::WaterParams;

#[cfg(test)]
mod config_file_tests;

// --- PLANT-B: body, tail, caudal fin, sim sections and the whole-file loader ---
pub mod body;
pub mod sim;
pub mod tail;
pub mod vehicle;

pub use body::BodyParams;
pub use sim::SimParams;
pub use tail::{CaudalFinParams, TailParams};
pub use vehicle::{ConfigError, DEFAULT_VEHICLE_TOML, VehicleParams};
