//! `[body]` section: forebody and tail-link cylinders (Eq. 12, Table 2, §2).

use serde::Deserialize;

use super::{ParamError, check_closed, check_open_closed};

/// `[body]` section of `configs/vehicle.toml`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyParams {
    /// Robot length BL (m), §2: 0.8. Radii in the sweep are reported in BL.
    pub body_length_m: f64,
    /// Forebody cylinder length (m), §2: 0.8 − 0.3 (tail spans the last 300 mm).
    pub forebody_length_m: f64,
    /// Forebody cylinder radius R (m).
    pub forebody_radius_m: f64,
    /// Tail link lengths, root to tip (m).
    pub tail_link_lengths_m: [f64; 3],
    /// Tail link radii, root to tip (m).
    pub tail_link_radii_m: [f64; 3],
    /// c_D,f, axial drag coefficient (Table 2: 0.5).
    pub drag_coefficient_axial: f64,
    /// c_D,l, cross-flow drag coefficient (Table 2: 0.8–1.2; the calibrated scalar).
    pub drag_coefficient_lateral: f64,
    /// X_u̇ / m (Table 2: 0.1).
    pub axial_added_mass_ratio: f64,
    /// Munk-moment factor k_M: 0 = Eq. 12 as printed, 1 = ideal flow (the calibrated scalar).
    pub munk_moment_factor: f64,
}

impl BodyParams {
    /// Checks every value's range; the error names `section.key`, the value and the range.
    pub fn validate(&self, section: &str) -> Result<(), ParamError> {
        check_open_closed(section, "body_length_m", self.body_length_m, 0.0, 5.0, "m")?;
        check_open_closed(
            section,
            "forebody_length_m",
            self.forebody_length_m,
            0.0,
            self.body_length_m,
            "m",
        )?;
        check_open_closed(
            section,
            "forebody_radius_m",
            self.forebody_radius_m,
            0.0,
            0.5 * self.forebody_length_m,
            "m",
        )?;
        for (i, l) in self.tail_link_lengths_m.iter().enumerate() {
            let key = format!("tail_link_lengths_m[{i}]");
            check_open_closed(section, &key, *l, 0.0, self.body_length_m, "m")?;
        }
        for (i, r) in self.tail_link_radii_m.iter().enumerate() {
            let key = format!("tail_link_radii_m[{i}]");
            check_open_closed(section, &key, *r, 0.0, self.forebody_radius_m, "m")?;
        }
        check_closed(
            section,
            "drag_coefficient_axial",
            self.drag_coefficient_axial,
            0.0,
            2.0,
            "",
        )?;
        check_closed(
            section,
            "drag_coefficient_lateral",
            self.drag_coefficient_lateral,
            0.8,
            1.2,
            "(Table 2)",
        )?;
        check_closed(
            section,
            "axial_added_mass_ratio",
            self.axial_added_mass_ratio,
            0.0,
            1.0,
            "",
        )?;
        check_closed(
            section,
            "munk_moment_factor",
            self.munk_moment_factor,
            0.0,
            1.0,
            "",
        )?;
        let chain_m = self.forebody_length_m + self.tail_link_lengths_m.iter().sum::<f64>();
        if chain_m > self.body_length_m {
            return Err(ParamError::inconsistent(
                section,
                "tail_link_lengths_m",
                format!("{:?}", self.tail_link_lengths_m),
                format!(
                    "forebody + links = {chain_m} m exceeds body_length_m = {} m",
                    self.body_length_m
                ),
            ));
        }
        Ok(())
    }
}
