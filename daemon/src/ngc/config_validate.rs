//! Validation of [`NgcConfig`]: every value against its allowed range, and the cross-field
//! constraints (hysteresis below engagement, maps covering the fin range, counter modulus
//! above a few crank revolutions). Errors name the key, the value and the allowed range.

use super::config::{ConfigError, NgcConfig};

fn range_err(key: &str, value: impl std::fmt::Display, allowed: impl Into<String>) -> ConfigError {
    ConfigError::OutOfRange {
        key: key.to_string(),
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

/// `lo <= v <= hi` and finite.
fn check(key: &str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(range_err(key, v, format!("[{lo}, {hi}]")))
    }
}

/// Strictly increasing finite values within [lo, hi], at least two.
fn check_increasing(key: &str, xs: &[f64], lo: f64, hi: f64) -> Result<(), ConfigError> {
    if xs.len() < 2 {
        return Err(range_err(
            key,
            format!("{xs:?}"),
            "at least 2 strictly increasing values",
        ));
    }
    for (i, x) in xs.iter().enumerate() {
        check(&format!("{key}[{i}]"), *x, lo, hi)?;
        if i > 0 && *x <= xs[i - 1] {
            return Err(range_err(
                &format!("{key}[{i}]"),
                x,
                format!("> {} (strictly increasing)", xs[i - 1]),
            ));
        }
    }
    Ok(())
}

fn check_same_len(key: &str, a: usize, b: usize) -> Result<(), ConfigError> {
    if a == b {
        Ok(())
    } else {
        Err(range_err(
            key,
            format!("{b} entries"),
            format!("{a} entries"),
        ))
    }
}

impl NgcConfig {
    /// Check every value against its allowed range and the cross-field constraints.
    pub fn validate(&self) -> Result<(), ConfigError> {
        use std::f64::consts::TAU;
        let r = &self.rates;
        check("rates.control_hz", r.control_hz, 100.0, 10_000.0)?;
        check("rates.imu_max_hz", r.imu_max_hz, 1.0, 10_000.0)?;
        check("rates.max_step_s", r.max_step_s, 1e-4, 1.0)?;

        let n = &self.navigation;
        check("navigation.imu_stale_s", n.imu_stale_s, 1e-3, 10.0)?;
        check(
            "navigation.filter_min_window_s",
            n.filter_min_window_s,
            0.0,
            10.0,
        )?;
        check(
            "navigation.filter_max_window_s",
            n.filter_max_window_s,
            n.filter_min_window_s.max(1e-3),
            10.0,
        )?;
        check("navigation.speed_lag_s", n.speed_lag_s, 0.0, 60.0)?;
        check(
            "navigation.heading_noise_deg",
            n.heading_noise_deg,
            1e-3,
            30.0,
        )?;
        check(
            "navigation.gyro_noise_deg_s",
            n.gyro_noise_deg_s,
            1e-3,
            100.0,
        )?;
        check("navigation.accel_psd", n.accel_psd, 1e-9, 1e3)?;
        check("navigation.ripple_psd", n.ripple_psd, 1e-12, 1.0)?;
        check_increasing(
            "navigation.cruise_map.tail_hz",
            &n.cruise_map.tail_hz,
            0.0,
            50.0,
        )?;
        check_increasing(
            "navigation.cruise_map.speed_m_s",
            &n.cruise_map.speed_m_s,
            0.0,
            10.0,
        )?;
        check_same_len(
            "navigation.cruise_map.speed_m_s",
            n.cruise_map.tail_hz.len(),
            n.cruise_map.speed_m_s.len(),
        )?;

        let g = &self.guidance;
        check("guidance.lookahead_m", g.lookahead_m, 0.05, 1000.0)?;
        check(
            "guidance.acceptance_radius_m",
            g.acceptance_radius_m,
            0.01,
            1000.0,
        )?;
        if g.max_waypoints == 0 || g.max_waypoints > 100_000 {
            return Err(range_err(
                "guidance.max_waypoints",
                g.max_waypoints,
                "[1, 100000]",
            ));
        }
        check("guidance.max_abs_coord_m", g.max_abs_coord_m, 1.0, 1e7)?;

        let f = &self.fin_drive;
        check("fin_drive.min_hz", f.min_hz, 0.05, 20.0)?;
        check("fin_drive.max_hz", f.max_hz, f.min_hz, 20.0)?;
        check("fin_drive.park_crank_rad", f.park_crank_rad, 0.0, TAU)?;
        check(
            "fin_drive.park_tolerance_rad",
            f.park_tolerance_rad,
            1e-3,
            1.0,
        )?;
        check("fin_drive.park_max_hz", f.park_max_hz, 0.01, f.max_hz)?;
        check(
            "fin_drive.park_gain_hz_per_rad",
            f.park_gain_hz_per_rad,
            0.01,
            100.0,
        )?;

        let h = &self.heading_control;
        check("heading_control.engage_deg", h.engage_deg, 0.1, 90.0)?;
        check(
            "heading_control.release_deg",
            h.release_deg,
            0.0,
            h.engage_deg,
        )?;
        check(
            "heading_control.release_rate_deg_s",
            h.release_rate_deg_s,
            0.0,
            90.0,
        )?;
        check("heading_control.min_dwell_s", h.min_dwell_s, 0.0, 60.0)?;
        check(
            "heading_control.rate_gain_hz_per_rad_s",
            h.rate_gain_hz_per_rad_s,
            0.0,
            1000.0,
        )?;
        check(
            "heading_control.yaw_accel_max_rad_s2",
            h.yaw_accel_max_rad_s2,
            1e-3,
            100.0,
        )?;
        check(
            "heading_control.brake_accel_fraction",
            h.brake_accel_fraction,
            0.05,
            1.0,
        )?;
        check("heading_control.brake_lead_s", h.brake_lead_s, 0.0, 10.0)?;
        check(
            "heading_control.turn_rate_fraction",
            h.turn_rate_fraction,
            0.05,
            1.0,
        )?;
        check(
            "heading_control.approach_time_s",
            h.approach_time_s,
            1e-3,
            60.0,
        )?;
        let m = &h.manoeuvring_map;
        check_increasing(
            "heading_control.manoeuvring_map.motor_hz",
            &m.motor_hz,
            0.01,
            50.0,
        )?;
        check_increasing(
            "heading_control.manoeuvring_map.speed_m_s",
            &m.speed_m_s,
            0.0,
            10.0,
        )?;
        if m.motor_hz[0] > f.min_hz || m.motor_hz[m.motor_hz.len() - 1] < f.max_hz {
            return Err(range_err(
                "heading_control.manoeuvring_map.motor_hz",
                format!("{:?}", m.motor_hz),
                format!("covering fin_drive [{}, {}] Hz", f.min_hz, f.max_hz),
            ));
        }
        check_same_len(
            "heading_control.manoeuvring_map.turn_rate_rad_s",
            m.speed_m_s.len(),
            m.turn_rate_rad_s.len(),
        )?;
        for (i, row) in m.turn_rate_rad_s.iter().enumerate() {
            let key = format!("heading_control.manoeuvring_map.turn_rate_rad_s[{i}]");
            check_same_len(&key, m.motor_hz.len(), row.len())?;
            check_increasing(&key, row, 1e-6, 20.0)?;
        }
        check_same_len(
            "heading_control.manoeuvring_map.turn_speed_factor",
            m.speed_m_s.len(),
            m.turn_speed_factor.len(),
        )?;
        for (i, row) in m.turn_speed_factor.iter().enumerate() {
            let key = format!("heading_control.manoeuvring_map.turn_speed_factor[{i}]");
            check_same_len(&key, m.motor_hz.len(), row.len())?;
            for (j, v) in row.iter().enumerate() {
                check(&format!("{key}[{j}]"), *v, 0.01, 1.0)?;
            }
        }

        let t = &self.tail;
        check("tail.max_hz", t.max_hz, 0.1, 50.0)?;
        check_increasing("tail.speed_m_s", &t.speed_m_s, 0.0, 10.0)?;
        check_increasing("tail.tail_hz", &t.tail_hz, 0.0, t.max_hz)?;
        check_same_len("tail.tail_hz", t.speed_m_s.len(), t.tail_hz.len())?;

        for (name, l) in [
            ("fin", &self.speed_loops.fin),
            ("tail", &self.speed_loops.tail),
        ] {
            let k = |s: &str| format!("speed_loops.{name}.{s}");
            check(&k("hz_per_duty"), l.hz_per_duty, 0.1, 1000.0)?;
            check(&k("kp_duty_per_hz"), l.kp_duty_per_hz, 0.0, 100.0)?;
            check(&k("ki_duty_per_hz_s"), l.ki_duty_per_hz_s, 0.0, 1000.0)?;
            check(&k("integral_limit_duty"), l.integral_limit_duty, 0.0, 1.0)?;
            check(&k("setpoint_rate_hz_s"), l.setpoint_rate_hz_s, 0.01, 1e4)?;
        }

        for (name, e) in [("fin", &self.encoders.fin), ("tail", &self.encoders.tail)] {
            let k = |s: &str| format!("encoders.{name}.{s}");
            if e.counts_per_rev == 0 || e.counts_per_rev > 1_000_000 {
                return Err(range_err(
                    &k("counts_per_rev"),
                    e.counts_per_rev,
                    "[1, 1000000]",
                ));
            }
            check(&k("gear_ratio"), e.gear_ratio, 0.01, 10_000.0)?;
            let per_crank = f64::from(e.counts_per_rev) * e.gear_ratio;
            if e.counter_modulus < 0
                || (e.counter_modulus > 0 && (e.counter_modulus as f64) < 4.0 * per_crank)
            {
                return Err(range_err(
                    &k("counter_modulus"),
                    e.counter_modulus,
                    format!(
                        "0 (no wrap) or >= 4 crank revolutions = {}",
                        4.0 * per_crank
                    ),
                ));
            }
            check(&k("speed_filter_s"), e.speed_filter_s, 0.0, 5.0)?;
            check(&k("frozen_duty"), e.frozen_duty, 0.0, 1.0)?;
            check(&k("frozen_s"), e.frozen_s, 0.01, 60.0)?;
        }

        let s = &self.failsafe;
        check("failsafe.battery_low_v", s.battery_low_v, 0.0, 100.0)?;
        check(
            "failsafe.battery_hysteresis_v",
            s.battery_hysteresis_v,
            0.0,
            10.0,
        )?;
        check(
            "failsafe.loop_overrun_hold_s",
            s.loop_overrun_hold_s,
            0.0,
            60.0,
        )?;
        check(
            "failsafe.driver_temperature_max_c",
            s.driver_temperature_max_c,
            0.0,
            150.0,
        )?;
        check(
            "failsafe.driver_temperature_hysteresis_c",
            s.driver_temperature_hysteresis_c,
            0.0,
            50.0,
        )?;
        Ok(())
    }
}
