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

use scomber_daemon::ngc::BODY_LENGTH_M;
use scomber_daemon::ngc::config::NgcConfig;
use scomber_daemon::params::{Allowed, Bound, Get, Param, check};
use scomber_daemon::sabertooth::{Address, Channel, DriverConfig};
use scomber_daemon::service::config::{DaemonConfig, DaemonConfigError};

use crate::hil::ahrs_out::ImuOutput;
use crate::physics::fix_source::FixModel;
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
    /// Emulated position fixes (absent: none).
    #[serde(default)]
    pub position_fix: FixModel,
    /// Where the IMU readings go: the bus, or an emulated serial AHRS on a pty.
    pub imu_output: ImuOutput,
    /// Where the position fixes go: the bus, or an emulated NMEA GNSS receiver on a pty.
    pub fix_output: FixOutput,
}

/// Where `hil` sends its position fixes (`plant.fix_output`; [`crate::hil::fix_out`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FixOutput {
    /// `PositionFix`es on `<prefix>/position_fix`, published by the plant.
    Bus,
    /// `GGA` sentences on a pty at `gnss.device_path`, for scomber-gnss.
    Nmea,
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
        if plant.imu_output != ImuOutput::Bus {
            match &daemon.ahrs {
                None => {
                    return Err(plant_error(format!(
                        "plant.imu_output = {:?} needs an [ahrs] table: the emulated AHRS's pty \
                         goes to ahrs.device_path",
                        plant.imu_output.name()
                    )));
                }
                Some(a) if a.device_path == daemon.link.device_path => {
                    return Err(plant_error(format!(
                        "ahrs.device_path = {:?} is not allowed with plant.imu_output = {:?}: \
                         it is link.device_path (the motor driver's pty)",
                        a.device_path,
                        plant.imu_output.name()
                    )));
                }
                Some(_) => {}
            }
        }
        if plant.fix_output == FixOutput::Nmea {
            check_nmea_fix_output(&daemon, &plant).map_err(plant_error)?;
        }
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
            position_fix: self.plant.position_fix,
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
        self.daemon.motors.fin_channel
    }

    /// Sabertooth channel of the tail motor.
    pub fn tail_channel(&self) -> Channel {
        self.daemon.motors.tail_channel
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

/// Facts the daemon's configuration and the vehicle file both state, which must agree: the
/// encoders' counts per motor revolution and gear ratios (`ngc.encoders.*` against
/// `[fin_motor]`/`[tail_motor]`), and the body length behind the BL/s speed unit
/// ([`BODY_LENGTH_M`] against `body.body_length_m`). One line per disagreement, naming both
/// keys and both values; empty when they agree.
pub fn cross_file_mismatches(ngc: &NgcConfig, vehicle: &VehicleParams) -> Vec<String> {
    let mut out = Vec::new();
    for (name, encoder, motor) in [
        ("fin", &ngc.encoders.fin, &vehicle.fin_motor),
        ("tail", &ngc.encoders.tail, &vehicle.tail_motor),
    ] {
        if encoder.counts_per_rev != motor.counts_per_rev {
            out.push(format!(
                "ngc.encoders.{name}.counts_per_rev = {} but {name}_motor.counts_per_rev = {}",
                encoder.counts_per_rev, motor.counts_per_rev
            ));
        }
        if encoder.gear_ratio != motor.gear_ratio {
            out.push(format!(
                "ngc.encoders.{name}.gear_ratio = {} but {name}_motor.gear_ratio = {}",
                encoder.gear_ratio, motor.gear_ratio
            ));
        }
    }
    if BODY_LENGTH_M != vehicle.body.body_length_m {
        out.push(format!(
            "the daemon's BODY_LENGTH_M = {BODY_LENGTH_M} m but body.body_length_m = {} m",
            vehicle.body.body_length_m
        ));
    }
    out
}

const fn n(v: f64) -> Bound {
    Bound::Num(v)
}

/// At most one sample per physics tick.
const PER_TICK: Allowed = Allowed::Closed(n(1.0), Bound::InverseOf("step_s"));

/// Every key of `[plant]` (keys relative to `plant.`) but its `[plant.imu]` and
/// `[plant.position_fix]` tables ([`crate::physics::imu::IMU_PARAMS`],
/// [`crate::physics::fix_source::FIX_PARAMS`]): unit, allowed values, meaning.
/// [`PlantTable::validate`] checks these and the README's reference is generated from them.
pub const PARAMS: &[Param<PlantTable>] = &[
    Param {
        key: "vehicle",
        unit: "",
        allowed: &[Allowed::Rule(
            "a file name, relative to the file that sets it",
        )],
        meaning: "physical parameter file",
        get: Get::Other,
    },
    Param {
        key: "step_s",
        unit: "s",
        // 0.1 ms .. 10 ms: finer is beyond what a desk machine keeps in real time, coarser
        // misses the 2x32's 1/4 s ramp and the daemon's 100 Hz commands.
        allowed: &[Allowed::Closed(n(1e-4), n(0.01))],
        meaning: "real-time physics tick of `hil` (also the physics sub-step)",
        get: Get::Num(|p| p.step_s),
    },
    Param {
        key: "counter_write_hz",
        unit: "Hz",
        allowed: &[PER_TICK],
        meaning: "emulated counter-file rewrite rate",
        get: Get::Num(|p| p.counter_write_hz),
    },
    Param {
        key: "truth_rate_hz",
        unit: "Hz",
        allowed: &[PER_TICK],
        meaning: "rate of the plant's ground truth on `<prefix>/plant/truth` (optional, default 100)",
        get: Get::Num(|p| p.truth_rate_hz),
    },
    Param {
        key: "battery_v",
        unit: "V",
        // Sabertooth 2x32: 6–30 V nominal input (shared/hardware/sabertooth-2x32.md, datasheet).
        allowed: &[Allowed::Closed(n(6.0), n(30.0))],
        meaning: "pack voltage the emulated driver reads back",
        get: Get::Num(|p| p.battery_v),
    },
    Param {
        key: "driver_temperature_c",
        unit: "°C",
        allowed: &[Allowed::Closed(n(-40.0), n(125.0))],
        meaning: "driver temperature it reads back",
        get: Get::Num(|p| p.driver_temperature_c),
    },
    Param {
        key: "imu_output",
        unit: "",
        allowed: &[Allowed::Rule("`bus`, `vectornav` or `nmea`")],
        meaning: "hil: `bus` publishes `ImuSample`s itself; `vectornav` (`$VNYMR`) or `nmea` (`ROT` + `HDT`) sends them as a serial AHRS on a pty at `ahrs.device_path`, for scomber-ahrs",
        get: Get::Other,
    },
    Param {
        key: "fix_output",
        unit: "",
        allowed: &[Allowed::Rule("`bus` or `nmea`")],
        meaning: "hil: `bus` publishes the `[plant.position_fix]` fixes itself; `nmea` sends them as `GGA` from an emulated GNSS receiver on a pty at `gnss.device_path`, for scomber-gnss",
        get: Get::Other,
    },
];

/// `plant.fix_output = "nmea"` needs a `[gnss]` table (the pty's path, the frame's origin, the
/// receiver's range error) on a path of its own, and fixes whose σ is an HDOP scomber-gnss
/// publishes (0.5 to `gnss.max_hdop`: a receiver's HDOP is rarely below 0.5).
fn check_nmea_fix_output(daemon: &DaemonConfig, plant: &PlantTable) -> Result<(), String> {
    let Some(gnss) = &daemon.gnss else {
        return Err(
            "plant.fix_output = \"nmea\" needs a [gnss] table: the emulated receiver's \
                    pty goes to gnss.device_path, its positions are in gnss's frame"
                .into(),
        );
    };
    let taken = [
        ("link.device_path", Some(&daemon.link.device_path)),
        (
            "ahrs.device_path",
            daemon.ahrs.as_ref().map(|a| &a.device_path),
        ),
    ];
    for (key, path) in taken {
        if path == Some(&gnss.device_path) {
            return Err(format!(
                "gnss.device_path = {:?} is not allowed with plant.fix_output = \"nmea\": it is \
                 {key}",
                gnss.device_path
            ));
        }
    }
    let hdop = crate::hil::fix_out::hdop_for(plant.position_fix.sigma_m, gnss.uere_m);
    if !(0.5..=gnss.max_hdop).contains(&hdop) {
        return Err(format!(
            "plant.position_fix.sigma_m = {} is out of range with plant.fix_output = \"nmea\": \
             its HDOP at gnss.uere_m = {} would be {hdop:.2}, allowed 0.5 to gnss.max_hdop = {} \
             (sigma_m {:.3} to {:.3} m)",
            plant.position_fix.sigma_m,
            gnss.uere_m,
            gnss.max_hdop,
            0.5 * gnss.uere_m / std::f64::consts::SQRT_2,
            gnss.max_hdop * gnss.uere_m / std::f64::consts::SQRT_2
        ));
    }
    Ok(())
}

impl PlantTable {
    /// Checks every value against [`PARAMS`]; the message names `plant.<key>`, the value and
    /// the allowed range.
    pub fn validate(&self) -> Result<(), String> {
        if self.vehicle.as_os_str().is_empty() {
            return Err("plant.vehicle = \"\" is not allowed: a file name".to_string());
        }
        check(PARAMS, self).map_err(|v| v.message("plant."))?;
        self.imu.validate()?;
        self.position_fix.validate()?;
        if self.imu.rate_hz > 1.0 / self.step_s {
            return Err(format!(
                "plant.imu.rate_hz = {} is out of range: allowed at most 1 / step_s = {} Hz (one sample per physics tick)",
                self.imu.rate_hz,
                1.0 / self.step_s
            ));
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
