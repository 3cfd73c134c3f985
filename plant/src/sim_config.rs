//! The `[plant]` table of `configs/sim.toml` and the whole simulation set-up read from one
//! file: the daemon's own configuration (its core, channels, driver address) plus the plant's
//! table (vehicle parameters, IMU error model, emulated read-backs).

use std::path::{Path, PathBuf};

use scomber_daemon::sabertooth::DriverConfig;
use scomber_daemon::service::config::DaemonConfig;
use serde::Deserialize;

use crate::imu::ImuModel;
use crate::params::VehicleParams;
use crate::sim::lockstep::LockstepSetup;

/// `[plant]` of sim.toml.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantTable {
    /// Vehicle parameter file, relative to the config file's directory (or absolute).
    pub vehicle: PathBuf,
    /// Real-time physics tick of `scomber-plant hil`, s.
    pub step_s: f64,
    /// How often `hil` rewrites the emulated counter files, Hz.
    pub counter_write_hz: f64,
    /// Emulated pack voltage, V.
    pub battery_v: f64,
    /// Emulated driver temperature, degrees C.
    pub driver_temperature_c: f64,
    pub imu: ImuModel,
}

/// Everything a simulation needs, from one file.
#[derive(Debug, Clone)]
pub struct SimConfig {
    pub daemon: DaemonConfig,
    pub plant: PlantTable,
    pub vehicle: VehicleParams,
    /// Directory the relative paths are resolved against.
    pub base_dir: PathBuf,
}

impl PlantTable {
    pub fn validate(&self) -> Result<(), String> {
        let check = |key: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(format!(
                    "plant.{key} = {v} is out of range: allowed [{lo}, {hi}]"
                ))
            }
        };
        check("step_s", self.step_s, 1e-4, 0.01)?;
        check("counter_write_hz", self.counter_write_hz, 10.0, 10_000.0)?;
        check("battery_v", self.battery_v, 6.0, 30.0)?;
        check(
            "driver_temperature_c",
            self.driver_temperature_c,
            -20.0,
            100.0,
        )?;
        self.imu.validate()
    }
}

impl SimConfig {
    /// Reads `path` (a daemon config with a `[plant]` table) and the vehicle file it names.
    pub fn load(path: &Path) -> Result<SimConfig, String> {
        let daemon = DaemonConfig::load(path).map_err(|e| e.to_string())?;
        let table = daemon.plant.clone().ok_or_else(|| {
            format!(
                "config file {}: no [plant] table (is this sim.toml?)",
                path.display()
            )
        })?;
        let plant: PlantTable =
            toml::Value::Table(table)
                .try_into()
                .map_err(|e: toml::de::Error| {
                    format!("config file {}: [plant]: {e}", path.display())
                })?;
        plant
            .validate()
            .map_err(|e| format!("config file {}: {e}", path.display()))?;
        let base_dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        let vehicle_path = base_dir.join(&plant.vehicle);
        let vehicle = VehicleParams::load(&vehicle_path)
            .map_err(|e| format!("{}: {e}", vehicle_path.display()))?;
        Ok(SimConfig {
            daemon,
            plant,
            vehicle,
            base_dir,
        })
    }

    /// The lockstep set-up this file describes.
    pub fn lockstep_setup(&self) -> LockstepSetup {
        let link = &self.daemon.link;
        LockstepSetup {
            vehicle: self.vehicle.clone(),
            ngc: self.daemon.ngc.clone(),
            imu: self.plant.imu,
            fin_channel: self.daemon.motors.fin_channel,
            driver: DriverConfig {
                address: link.driver_address(),
                ramp: link.ramp,
                current_scale_a_per_unit: link.current_scale_a_per_unit,
            },
        }
    }
}
