//! The whole `configs/vehicle.toml`: every section typed and validated once.

use std::path::Path;

use serde::Deserialize;

use super::{BodyParams, CaudalFinParams, ParamError, SimParams, TailParams, WaterParams};
use crate::physics::fin::FinParams;
use crate::physics::mechanism::MechanismParams;
use crate::physics::model::ModelParams;
use crate::physics::motor::GearmotorParams;

/// Every parameter of the simulated vehicle.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleParams {
    /// Which equations: the paper's or the corrected ones, and the readings of the print.
    pub model: ModelParams,
    pub water: WaterParams,
    pub mechanism: MechanismParams,
    pub fin: FinParams,
    pub fin_motor: GearmotorParams,
    pub tail_motor: GearmotorParams,
    pub body: BodyParams,
    pub tail: TailParams,
    pub caudal_fin: CaudalFinParams,
    pub sim: SimParams,
}

/// Why a vehicle file could not be loaded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read vehicle config {path}: {reason}")]
    Io { path: String, reason: String },
    /// Not TOML, a missing key, an unknown key or a value of the wrong type.
    #[error("vehicle config {path}: {reason}")]
    Parse { path: String, reason: String },
    /// A value out of its range.
    #[error("vehicle config {path}: {source}")]
    Param {
        path: String,
        source: Box<ParamError>,
    },
}

/// The default vehicle file shipped with the workspace.
pub const DEFAULT_VEHICLE_TOML: &str = include_str!("../../../../configs/vehicle.toml");

impl VehicleParams {
    /// Read, parse and validate a vehicle file.
    pub fn load(path: impl AsRef<Path>) -> Result<VehicleParams, ConfigError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Io {
            path: name.clone(),
            reason: e.to_string(),
        })?;
        Self::from_toml_str(&text, &name)
    }

    /// Parse and validate TOML text; `origin` names it in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<VehicleParams, ConfigError> {
        let p: VehicleParams = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: origin.to_owned(),
            reason: e.to_string(),
        })?;
        p.validate().map_err(|source| ConfigError::Param {
            path: origin.to_owned(),
            source: Box::new(source),
        })?;
        Ok(p)
    }

    /// The parameters of the workspace's `configs/vehicle.toml` (compiled in).
    pub fn default_vehicle() -> Result<VehicleParams, ConfigError> {
        Self::from_toml_str(DEFAULT_VEHICLE_TOML, "configs/vehicle.toml (built in)")
    }

    /// Validate every section and the cross-section consistency.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.model.validate("model")?;
        self.water.validate("water")?;
        self.mechanism.validate("mechanism")?;
        self.fin.validate("fin")?;
        self.fin_motor.validate("fin_motor")?;
        self.tail_motor.validate("tail_motor")?;
        self.body.validate("body")?;
        self.tail.validate("tail")?;
        self.caudal_fin.validate("caudal_fin")?;
        self.sim.validate("sim")?;
        let total_m = self.body.forebody_length_m
            + self.body.tail_link_lengths_m.iter().sum::<f64>()
            + self.caudal_fin.chord_m;
        if (total_m - self.body.body_length_m).abs() > 0.01 * self.body.body_length_m {
            return Err(ParamError::inconsistent(
                "caudal_fin",
                "chord_m",
                self.caudal_fin.chord_m,
                format!(
                    "forebody + tail links + caudal chord = {total_m} m must equal body.body_length_m = {} m within 1%",
                    self.body.body_length_m
                ),
            ));
        }
        Ok(())
    }
}
