//! `[water]` section: the fluid the vehicle swims in.

use serde::Deserialize;

use super::{ParamError, check_closed};

/// `[water]` section of `configs/vehicle.toml`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaterParams {
    /// Water density ρ (kg/m³), Eq. 4–6 and 12.
    pub density_kg_m3: f64,
}

impl WaterParams {
    /// Checks every value's range; the error names `section.key`, the value and the range.
    pub fn validate(&self, section: &str) -> Result<(), ParamError> {
        check_closed(
            section,
            "density_kg_m3",
            self.density_kg_m3,
            950.0,
            1050.0,
            "kg/m^3",
        )
    }
}
