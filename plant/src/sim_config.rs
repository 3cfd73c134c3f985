//! Configuration of the simulated plant (`scomber-plant hil`, `sim` and `step`): the daemon's own
//! file (`configs/sim.toml`) read with
//! [`DaemonConfig::load`] — so the plant puts the emulated hardware exactly where the daemon
//! looks for it — plus the `[plant]` table, parsed here into [`PlantTable`] (serde,
//! `deny_unknown_fields`) and validated once. A bad value is an error naming the key, the value
//! and the allowed range.
//!
//! `[plant].vehicle` may be absolute, or relative to the file that defined it (which, with
//! `include = [...]`, need not be the file given on the command line): [`defining_file`]
//! follows the include chain with the same precedence as the daemon's merge.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use scomber_daemon::sabertooth::{Address, Channel, DriverConfig};
use scomber_daemon::service::config::{DaemonConfig, DaemonConfigError};

use crate::physics::imu::ImuModel;
use crate::physics::params::{ConfigError, VehicleParams};

/// Includes nest at most this deep (the daemon's limit; a cycle is an error, not a hang).
const MAX_INCLUDE_DEPTH: usize = 4;

/// `[plant]` of sim.toml.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantTable {
    /// Vehicle parameter file: absolute, or relative to the config file that set this key.
    pub vehicle: PathBuf,
    /// Real-time physics tick of the HIL loop, s (also the physics sub-step).
    pub step_s: f64,
    /// How often the emulated counter files are rewritten, Hz.
    pub counter_write_hz: f64,
    /// How often the ground truth is published on `<prefix>/plant/truth`, Hz.
    #[serde(default = "default_truth_rate_hz")]
    pub truth_rate_hz: f64,
    /// Emulated pack voltage the driver reports on Get battery, V.
    pub battery_v: f64,
    /// Emulated driver temperature the driver reports on Get temperature, °C.
    pub driver_temperature_c: f64,
    /// IMU error model and rate.
    pub imu: ImuModel,
}

fn default_truth_rate_hz() -> f64 {
    100.0
}

/// Why the HIL configuration cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum SimConfigError {
    #[error("{0}")]
    Daemon(#[from] DaemonConfigError),
    #[error(
        "config file {path}: no [plant] table (scomber-plant hil needs one; see configs/sim.toml)"
    )]
    MissingPlant { path: PathBuf },
    #[error("config file {path}: [plant]: {message}")]
    Plant { path: PathBuf, message: String },
    #[error("config file {path}: plant.vehicle = {vehicle:?}: {source}")]
    Vehicle {
        path: PathBuf,
        vehicle: PathBuf,
        source: Box<ConfigError>,
    },
}

/// Everything `scomber-plant hil` needs, checked.
#[derive(Debug, Clone)]
pub struct SimConfig {
    /// The file given on the command line.
    pub path: PathBuf,
    /// The daemon's view of the same file (device path, counter files, bus, link, channels).
    pub daemon: DaemonConfig,
    /// `[plant]`.
    pub plant: PlantTable,
    /// `[plant].vehicle` resolved to a path.
    pub vehicle_path: PathBuf,
    /// The vehicle parameters it holds.
    pub vehicle: VehicleParams,
}

impl SimConfig {
    /// Reads, merges includes, parses and validates `path` and the vehicle file it names.
    pub fn load(path: &Path) -> Result<SimConfig, SimConfigError> {
        let daemon = DaemonConfig::load(path)?;
        let plant_error = |message: String| SimConfigError::Plant {
            path: path.to_path_buf(),
            message,
        };
        let table = daemon
            .plant
            .clone()
            .ok_or_else(|| SimConfigError::MissingPlant {
                path: path.to_path_buf(),
            })?;
        let plant: PlantTable = toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| plant_error(e.message().to_string()))?;
        plant.validate().map_err(plant_error)?;
        let anchor = defining_file(path, &["plant", "vehicle"], 0)
            .map_err(plant_error)?
            .unwrap_or_else(|| path.to_path_buf());
        let vehicle_path = anchor
            .parent()
            .unwrap_or(Path::new("."))
            .join(&plant.vehicle);
        let vehicle =
            VehicleParams::load(&vehicle_path).map_err(|source| SimConfigError::Vehicle {
                path: path.to_path_buf(),
                vehicle: plant.vehicle.clone(),
                source: Box::new(source),
            })?;
        Ok(SimConfig {
            path: path.to_path_buf(),
            daemon,
            plant,
            vehicle_path,
            vehicle,
        })
    }

    /// The emulated hardware this file describes (driver, channels, read-back, IMU).
    pub fn hardware(&self) -> crate::emulator::HardwareConfig {
        crate::emulator::HardwareConfig {
            driver: self.driver_config(),
            fin_channel: self.fin_channel(),
            tail_channel: self.tail_channel(),
            battery_v: self.plant.battery_v,
            driver_temperature_c: self.plant.driver_temperature_c,
            imu: self.plant.imu,
        }
    }

    /// The lockstep set-up this file describes (the daemon's core, the plant, the IMU model and
    /// the emulated driver as the daemon's link would find it).
    pub fn lockstep_setup(&self) -> crate::lockstep::LockstepSetup {
        crate::lockstep::LockstepSetup {
            vehicle: self.vehicle.clone(),
            ngc: self.daemon.ngc.clone(),
            daemon: self.daemon.clone(),
            hardware: self.hardware(),
            record_wire: false,
        }
    }

    /// Sabertooth channel of the fin motor.
    pub fn fin_channel(&self) -> Channel {
        channel(self.daemon.motors.fin_channel)
    }

    /// Sabertooth channel of the tail motor.
    pub fn tail_channel(&self) -> Channel {
        channel(self.daemon.motors.tail_channel)
    }

    /// The emulated driver's DIP switches and power-up ramp, from `[link]` (the daemon sets the
    /// serial timeout and the ramp itself on connect; the address and current scale must agree).
    pub fn driver_config(&self) -> DriverConfig {
        let link = &self.daemon.link;
        DriverConfig {
            // Validated 128..=135 by DaemonConfig; the default address is the fallback.
            address: Address::new(link.address).unwrap_or_default(),
            ramp: link.ramp,
            current_scale_a_per_unit: link.current_scale_a_per_unit,
        }
    }
}

fn channel(number: u8) -> Channel {
    // DaemonConfig validated 1 or 2.
    if number == 2 {
        Channel::Two
    } else {
        Channel::One
    }
}

impl PlantTable {
    /// Checks every value; the message names `plant.<key>`, the value and the allowed range.
    pub fn validate(&self) -> Result<(), String> {
        let check = |key: &str, v: f64, lo: f64, hi: f64, unit: &str| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(format!(
                    "plant.{key} = {v} is out of range: allowed [{lo}, {hi}] {unit}"
                ))
            }
        };
        // 0.1 ms .. 10 ms: finer is beyond what a desk machine keeps in real time, coarser
        // misses the 2x32's 1/4 s ramp and the daemon's 100 Hz commands.
        check("step_s", self.step_s, 1e-4, 0.01, "s")?;
        let tick_hz = 1.0 / self.step_s;
        check(
            "counter_write_hz",
            self.counter_write_hz,
            1.0,
            tick_hz,
            "Hz (at most 1 / plant.step_s)",
        )?;
        check(
            "truth_rate_hz",
            self.truth_rate_hz,
            1.0,
            tick_hz,
            "Hz (at most 1 / plant.step_s)",
        )?;
        // Sabertooth 2x32: 6–30 V nominal input (shared/hardware/sabertooth-2x32.md, datasheet).
        check("battery_v", self.battery_v, 6.0, 30.0, "V")?;
        check(
            "driver_temperature_c",
            self.driver_temperature_c,
            -40.0,
            125.0,
            "degrees C",
        )?;
        self.imu.validate().map_err(|e| format!("plant.{e}"))?;
        if self.imu.rate_hz > tick_hz {
            return Err(format!(
                "plant.imu.rate_hz = {} is out of range: allowed at most 1 / plant.step_s = {tick_hz} Hz",
                self.imu.rate_hz
            ));
        }
        if self.vehicle.as_os_str().is_empty() {
            return Err("plant.vehicle = \"\" is not allowed: a file name".to_string());
        }
        Ok(())
    }
}

/// The file whose own text sets `key` (e.g. `["plant", "vehicle"]`), following `include` with
/// the daemon's precedence (the including file over its includes, a later include over an
/// earlier one). `Ok(None)` if no file sets it.
pub fn defining_file(path: &Path, key: &[&str], depth: usize) -> Result<Option<PathBuf>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let table: toml::Table =
        toml::from_str(&text).map_err(|e| format!("{}: {}", path.display(), e.message()))?;
    let mut node = Some(&table);
    for (i, k) in key.iter().enumerate() {
        let value = node.and_then(|t| t.get(*k));
        if i + 1 == key.len() {
            if value.is_some() {
                return Ok(Some(path.to_path_buf()));
            }
        } else {
            node = value.and_then(|v| v.as_table());
        }
    }
    let Some(includes) = table.get("include").and_then(|v| v.as_array()) else {
        return Ok(None);
    };
    if depth >= MAX_INCLUDE_DEPTH {
        return Err(format!(
            "{}: include nests deeper than {MAX_INCLUDE_DEPTH} files (a cycle?)",
            path.display()
        ));
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    for entry in includes.iter().rev() {
        if let Some(name) = entry.as_str()
            && let Some(found) = defining_file(&dir.join(name), key, depth + 1)?
        {
            return Ok(Some(found));
        }
    }
    Ok(None)
}

#[cfg(test)]
#[path = "sim_config_tests.rs"]
mod tests;
