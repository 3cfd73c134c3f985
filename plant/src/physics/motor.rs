//! Brushed DC gearmotor driven by a duty cycle, with a 64 counts/rev quadrature encoder on the
//! motor shaft (paper §3.3; DESIGN.md). Values are not in the paper; see `configs/vehicle.toml`.
//!
//! Model (quasi-static electrics): the driver applies `d·V_batt` (duty `d` in [−1, 1], as the
//! Sabertooth's signed value scaled), the winding draws `i = (d V − k N ω)/R` and the output
//! shaft receives `τ = η N k i − τ_c tanh(ω/ω_s) − c_v ω`, with `k = kt = ke` (SI), gear ratio
//! `N`, gearbox efficiency `η`, Coulomb friction `τ_c` (regularised over `ω_s` = 0.01 rad/s so
//! the integrator sees a smooth function) and viscous friction `c_v`, all at the output.
//! Inductance is neglected: L/R of such a motor is ~0.1–1 ms, the crank's mechanical time
//! constant is ~10–100 ms, and the integrator steps ~1 ms, so the current settles within a
//! step. The driver is modelled as regenerative (current may flow back to the battery), as the
//! Sabertooth 2x32 is.
//!
//! The rotor inertia reflected to the output is `J_rotor N²`.

use std::f64::consts::TAU;

use serde::Deserialize;
use thiserror::Error;

use crate::physics::params::{ParamError, check_closed, check_open_closed};

/// Speed (rad/s, output side) over which Coulomb friction is smoothed from 0 to full.
pub const COULOMB_SMOOTHING_RAD_S: f64 = 0.01;

/// `[fin_motor]` / `[tail_motor]` section of `configs/vehicle.toml`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GearmotorParams {
    /// Battery voltage at the driver (V).
    pub supply_voltage_v: f64,
    /// Winding resistance (Ω).
    pub winding_resistance_ohm: f64,
    /// Torque constant kt = back-EMF constant ke, motor side (N m/A = V s/rad).
    pub torque_constant_nm_a: f64,
    /// Gear ratio N (motor turns per output turn).
    pub gear_ratio: f64,
    /// Rotor inertia, motor side (kg m²).
    pub rotor_inertia_kg_m2: f64,
    /// Coulomb friction at the output shaft (N m).
    pub coulomb_friction_nm: f64,
    /// Viscous friction at the output shaft (N m s/rad).
    pub viscous_friction_nm_s_rad: f64,
    /// Gearbox efficiency η in (0, 1].
    pub gearbox_efficiency: f64,
    /// Quadrature counts per motor-shaft revolution (§3.3: 64).
    pub counts_per_rev: u32,
}

impl GearmotorParams {
    /// Checks every value's range; the error names `section.key`, the value and the range.
    pub fn validate(&self, section: &str) -> Result<(), ParamError> {
        check_open_closed(
            section,
            "supply_voltage_v",
            self.supply_voltage_v,
            0.0,
            60.0,
            "V",
        )?;
        check_open_closed(
            section,
            "winding_resistance_ohm",
            self.winding_resistance_ohm,
            0.0,
            1000.0,
            "ohm",
        )?;
        check_open_closed(
            section,
            "torque_constant_nm_a",
            self.torque_constant_nm_a,
            0.0,
            10.0,
            "N m/A",
        )?;
        check_closed(section, "gear_ratio", self.gear_ratio, 1.0, 10_000.0, "")?;
        check_closed(
            section,
            "rotor_inertia_kg_m2",
            self.rotor_inertia_kg_m2,
            0.0,
            0.01,
            "kg m^2",
        )?;
        check_closed(
            section,
            "coulomb_friction_nm",
            self.coulomb_friction_nm,
            0.0,
            100.0,
            "N m",
        )?;
        check_closed(
            section,
            "viscous_friction_nm_s_rad",
            self.viscous_friction_nm_s_rad,
            0.0,
            100.0,
            "N m s/rad",
        )?;
        check_open_closed(
            section,
            "gearbox_efficiency",
            self.gearbox_efficiency,
            0.0,
            1.0,
            "",
        )?;
        if self.counts_per_rev == 0 || self.counts_per_rev > 1_000_000 {
            return Err(ParamError::out_of_range(
                section,
                "counts_per_rev",
                self.counts_per_rev,
                "[1, 1000000]",
            ));
        }
        Ok(())
    }
}

/// A gearmotor that cannot be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MotorError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error("{section}: friction {friction_nm} N m is not below the stall torque {stall_nm} N m")]
    CannotTurn {
        section: String,
        friction_nm: f64,
        stall_nm: f64,
    },
}

/// A brushed DC gearmotor with its encoder.
#[derive(Debug, Clone, PartialEq)]
pub struct Gearmotor {
    p: GearmotorParams,
}

impl Gearmotor {
    /// Builds a motor from params, validated under `section` (e.g. `"fin_motor"`).
    pub fn new(p: &GearmotorParams, section: &str) -> Result<Self, MotorError> {
        p.validate(section)?;
        let m = Gearmotor { p: p.clone() };
        if p.coulomb_friction_nm >= m.stall_torque_nm() {
            return Err(MotorError::CannotTurn {
                section: section.to_owned(),
                friction_nm: p.coulomb_friction_nm,
                stall_nm: m.stall_torque_nm(),
            });
        }
        Ok(m)
    }

    /// The parameters.
    pub fn params(&self) -> &GearmotorParams {
        &self.p
    }

    fn clamp_duty(duty: f64) -> f64 {
        if duty.is_nan() {
            0.0
        } else {
            duty.clamp(-1.0, 1.0)
        }
    }

    /// Winding current (A) for a duty in [−1, 1] (clamped; NaN → 0) at output speed ω.
    pub fn current_a(&self, duty: f64, output_rate_rad_s: f64) -> f64 {
        let p = &self.p;
        let emf = p.torque_constant_nm_a * p.gear_ratio * output_rate_rad_s;
        (Self::clamp_duty(duty) * p.supply_voltage_v - emf) / p.winding_resistance_ohm
    }

    /// Output-shaft torque (N m) for a duty in [−1, 1] (clamped; NaN → 0, the caller logs) at
    /// output speed ω (rad/s): electromagnetic torque through the gearbox minus friction.
    pub fn output_torque_nm(&self, duty: f64, output_rate_rad_s: f64) -> f64 {
        let p = &self.p;
        p.gearbox_efficiency
            * p.gear_ratio
            * p.torque_constant_nm_a
            * self.current_a(duty, output_rate_rad_s)
            - p.coulomb_friction_nm * (output_rate_rad_s / COULOMB_SMOOTHING_RAD_S).tanh()
            - p.viscous_friction_nm_s_rad * output_rate_rad_s
    }

    /// Rotor inertia reflected to the output shaft, `J_rotor N²` (kg m²).
    pub fn reflected_inertia_kg_m2(&self) -> f64 {
        self.p.rotor_inertia_kg_m2 * self.p.gear_ratio * self.p.gear_ratio
    }

    /// Electrical power drawn from the battery (W), negative when regenerating.
    pub fn electrical_power_w(&self, duty: f64, output_rate_rad_s: f64) -> f64 {
        Self::clamp_duty(duty) * self.p.supply_voltage_v * self.current_a(duty, output_rate_rad_s)
    }

    /// Output torque at full duty and zero speed (N m): `η N kt V/R`.
    pub fn stall_torque_nm(&self) -> f64 {
        let p = &self.p;
        p.gearbox_efficiency * p.gear_ratio * p.torque_constant_nm_a * p.supply_voltage_v
            / p.winding_resistance_ohm
    }

    /// Output speed at full duty and no external load (rad/s):
    /// `(η N kt V/R − τ_c) / (η N² kt²/R + c_v)`.
    pub fn no_load_speed_rad_s(&self) -> f64 {
        let p = &self.p;
        let k = p.gear_ratio * p.torque_constant_nm_a;
        (self.stall_torque_nm() - p.coulomb_friction_nm)
            / (p.gearbox_efficiency * k * k / p.winding_resistance_ohm
                + p.viscous_friction_nm_s_rad)
    }

    /// Quadrature counts per output-shaft revolution: `counts_per_rev × N`.
    pub fn counts_per_output_rev(&self) -> f64 {
        f64::from(self.p.counts_per_rev) * self.p.gear_ratio
    }

    /// Encoder count (quadrature, counted on the motor shaft before the gearbox) for an output
    /// angle (rad): `floor(angle/2π × counts_per_rev × N)`. Saturates at the i64 range; NaN
    /// gives 0.
    pub fn encoder_count(&self, output_angle_rad: f64) -> i64 {
        (output_angle_rad / TAU * self.counts_per_output_rev()).floor() as i64
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The fin gearmotor of configs/vehicle.toml, as a fixture for the fin drive's tests too.
    pub(crate) fn fin_motor() -> GearmotorParams {
        GearmotorParams {
            supply_voltage_v: 12.0,
            winding_resistance_ohm: 2.2,
            torque_constant_nm_a: 0.0112,
            gear_ratio: 30.0,
            rotor_inertia_kg_m2: 6.0e-6,
            coulomb_friction_nm: 0.04,
            viscous_friction_nm_s_rad: 0.0005,
            gearbox_efficiency: 0.75,
            counts_per_rev: 64,
        }
    }

    #[test]
    fn stall_torque_and_no_load_speed_match_the_params() {
        let p = fin_motor();
        let m = Gearmotor::new(&p, "fin_motor").expect("builds");
        let stall = 0.75 * 30.0 * 0.0112 * 12.0 / 2.2;
        assert!((m.output_torque_nm(1.0, 0.0) - stall).abs() < 1e-12);
        assert!((m.stall_torque_nm() - stall).abs() < 1e-12);
        assert!((m.current_a(1.0, 0.0) - 12.0 / 2.2).abs() < 1e-12);
        // No load: spin the bare rotor up with RK4 and compare with the closed form.
        let j = m.reflected_inertia_kg_m2();
        assert!((j - 6.0e-6 * 900.0).abs() < 1e-15);
        let (mut w, dt) = (0.0_f64, 1e-4);
        for _ in 0..20_000 {
            let f = |w: f64| m.output_torque_nm(1.0, w) / j;
            let k1 = f(w);
            let k2 = f(w + 0.5 * dt * k1);
            let k3 = f(w + 0.5 * dt * k2);
            let k4 = f(w + dt * k3);
            w += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        let k = 30.0 * 0.0112;
        let closed = (stall - 0.04) / (0.75 * k * k / 2.2 + 0.0005);
        assert!((m.no_load_speed_rad_s() - closed).abs() < 1e-9);
        assert!(
            (w - closed).abs() < 1e-6 * closed,
            "spun up to {w}, expected {closed}"
        );
        assert!(m.output_torque_nm(1.0, closed).abs() < 1e-9);
        // Half duty: roughly half the speed (friction makes it a little less).
        assert!(m.output_torque_nm(0.5, 0.5 * closed) < 0.0);
    }

    #[test]
    fn duty_is_clamped_nan_is_zero_and_directions_are_symmetric() {
        let m = Gearmotor::new(&fin_motor(), "fin_motor").expect("builds");
        assert_eq!(m.output_torque_nm(3.0, 5.0), m.output_torque_nm(1.0, 5.0));
        assert_eq!(m.output_torque_nm(f64::NAN, 0.0), 0.0);
        assert_eq!(m.current_a(f64::NAN, 0.0), 0.0);
        assert!((m.output_torque_nm(-0.7, -4.0) + m.output_torque_nm(0.7, 4.0)).abs() < 1e-12);
        // Power: V·d·i, negative when the load drives the motor faster than the applied voltage.
        let p = m.electrical_power_w(0.5, 1.0);
        assert!((p - 0.5 * 12.0 * m.current_a(0.5, 1.0)).abs() < 1e-12 && p > 0.0);
        assert!(m.electrical_power_w(0.2, 30.0) < 0.0);
    }

    #[test]
    fn encoder_counts_64_times_gear_ratio_per_output_revolution() {
        let m = Gearmotor::new(&fin_motor(), "fin_motor").expect("builds");
        assert_eq!(m.encoder_count(TAU), 64 * 30);
        assert_eq!(m.encoder_count(-TAU), -64 * 30);
        assert_eq!(m.encoder_count(3.0 * TAU + 1e-9), 3 * 64 * 30);
        assert_eq!(m.encoder_count(TAU / 1920.0 * 0.999), 0);
        assert_eq!(m.encoder_count(TAU / 1920.0 * 1.001), 1);
        assert_eq!(m.encoder_count(f64::NAN), 0);
    }

    #[test]
    fn bad_motor_params_name_key_value_and_range() {
        let mut p = fin_motor();
        p.gearbox_efficiency = 1.5;
        let e = Gearmotor::new(&p, "fin_motor").unwrap_err().to_string();
        assert!(
            e.contains("fin_motor.gearbox_efficiency") && e.contains("1.5") && e.contains("(0, 1]"),
            "{e}"
        );
        let mut p = fin_motor();
        p.counts_per_rev = 0;
        let e = Gearmotor::new(&p, "tail_motor").unwrap_err().to_string();
        assert!(e.contains("tail_motor.counts_per_rev"), "{e}");
        let mut p = fin_motor();
        p.coulomb_friction_nm = 5.0;
        assert!(matches!(
            Gearmotor::new(&p, "fin_motor"),
            Err(MotorError::CannotTurn { .. })
        ));
    }
}
