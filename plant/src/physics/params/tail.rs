//! `[tail]` (cam-driven travelling wave) and `[caudal_fin]` (Eq. 13) sections.

use serde::Deserialize;

use super::{ParamError, check_closed, check_open_closed};

/// `[tail]` section of `configs/vehicle.toml`: the wave the cam shaft imposes.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TailParams {
    /// Lateral amplitude of the wave at the caudal joint (m).
    pub tip_amplitude_m: f64,
    /// Wavelength λ (m).
    pub wavelength_m: f64,
    /// Envelope exponent p of A(s) = A_tip (s/s_tip)^p (–).
    pub envelope_exponent: f64,
}

impl TailParams {
    /// Checks every value's range; the error names `section.key`, the value and the range.
    pub fn validate(&self, section: &str) -> Result<(), ParamError> {
        check_closed(
            section,
            "tip_amplitude_m",
            self.tip_amplitude_m,
            0.0,
            0.2,
            "m",
        )?;
        check_open_closed(section, "wavelength_m", self.wavelength_m, 0.05, 10.0, "m")?;
        check_closed(
            section,
            "envelope_exponent",
            self.envelope_exponent,
            0.0,
            4.0,
            "",
        )
    }
}

/// `[caudal_fin]` section of `configs/vehicle.toml`: Eq. 13 coefficients and geometry.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaudalFinParams {
    /// K_T (–).
    pub thrust_coefficient: f64,
    /// K_L (–).
    pub lateral_coefficient: f64,
    /// K_M (–).
    pub moment_coefficient: f64,
    /// A0, translation amplitude (m).
    pub translation_amplitude_m: f64,
    /// B, span (m).
    pub span_m: f64,
    /// c, mean chord (m).
    pub chord_m: f64,
}

impl CaudalFinParams {
    /// Checks every value's range; the error names `section.key`, the value and the range.
    pub fn validate(&self, section: &str) -> Result<(), ParamError> {
        check_open_closed(
            section,
            "thrust_coefficient",
            self.thrust_coefficient,
            0.0,
            1000.0,
            "",
        )?;
        check_closed(
            section,
            "lateral_coefficient",
            self.lateral_coefficient,
            0.0,
            1000.0,
            "",
        )?;
        check_closed(
            section,
            "moment_coefficient",
            self.moment_coefficient,
            0.0,
            1000.0,
            "",
        )?;
        check_open_closed(
            section,
            "translation_amplitude_m",
            self.translation_amplitude_m,
            0.0,
            0.2,
            "m",
        )?;
        check_open_closed(section, "span_m", self.span_m, 0.0, 0.5, "m")?;
        check_open_closed(section, "chord_m", self.chord_m, 0.0, 0.3, "m")
    }
}
