//! `[sim]` section: integrator settings.

use serde::Deserialize;

use super::{ParamError, check_closed};

/// `[sim]` section of `configs/vehicle.toml`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimParams {
    /// Fixed RK4 step (s), justified by the convergence test.
    pub step_s: f64,
}

impl SimParams {
    /// Checks every value's range; the error names `section.key`, the value and the range.
    pub fn validate(&self, section: &str) -> Result<(), ParamError> {
        check_closed(section, "step_s", self.step_s, 1e-5, 0.02, "s")
    }
}
