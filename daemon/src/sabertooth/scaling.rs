//! Conversions between physical quantities and Sabertooth wire values.
//!
//! - Motor duty in [-1, 1] (sign = direction) <-> 2x32 motor value -2047..=2047 and legacy
//!   speed 0..=127 (project convention, `briefs/common.md`; fact sheet section 2).
//! - Ramping setting (legacy command 16) -> ramp time from full forward to full reverse:
//!   `256 / (1000 * v)` s for fast ramps 1..=10, `256 / (15.25 * (v - 10))` s for slow and
//!   intermediate ramps 11..=80 (Sabertooth 2x12 user guide, "16: Ramping").
//! - Read-back: battery = value / 10 V, temperature = value degrees C, current = value *
//!   configurable A per unit (sources disagree: 0.1 or 1).

use super::packet::MOTOR_MAX;

/// 2x32 motor value for a duty in [-1, 1] (clamped; NaN gives 0 = stop).
pub fn duty_to_motor_value(duty: f64) -> i16 {
    if duty.is_nan() {
        return 0;
    }
    (duty.clamp(-1.0, 1.0) * f64::from(MOTOR_MAX)).round() as i16
}

/// Duty in [-1, 1] for a 2x32 motor value (clamped to -2047..=2047).
pub fn motor_value_to_duty(value: i16) -> f64 {
    f64::from(value.clamp(-MOTOR_MAX, MOTOR_MAX)) / f64::from(MOTOR_MAX)
}

/// `(forward, speed 0..=127)` of a legacy motor command for a duty in [-1, 1] (clamped;
/// NaN gives stop).
pub fn duty_to_legacy(duty: f64) -> (bool, u8) {
    if duty.is_nan() {
        return (true, 0);
    }
    let d = duty.clamp(-1.0, 1.0);
    (d >= 0.0, (d.abs() * 127.0).round() as u8)
}

/// Duty for a legacy speed 0..=127 (clamped) and direction.
pub fn legacy_to_duty(forward: bool, speed: u8) -> f64 {
    let mag = f64::from(speed.min(127)) / 127.0;
    if forward { mag } else { -mag }
}

/// Duty for a legacy 7-bit signed value -64..=63 (64 on the wire is stop).
pub fn legacy_signed_to_duty(value: i8) -> f64 {
    if value >= 0 {
        f64::from(value.min(63)) / 63.0
    } else {
        f64::from(value.max(-64)) / 64.0
    }
}

/// Ramp time in seconds from full forward to full reverse for a ramping setting 1..=80;
/// `None` outside that range.
pub fn ramp_time_s(setting: u8) -> Option<f64> {
    match setting {
        1..=10 => Some(256.0 / (1000.0 * f64::from(setting))),
        11..=80 => Some(256.0 / (15.25 * f64::from(setting - 10))),
        _ => None,
    }
}

/// Battery voltage in volts for a Get-battery reply value.
pub fn battery_v(value: i16) -> f64 {
    f64::from(value) / 10.0
}

/// Temperature in degrees C for a Get-temperature reply value.
pub fn temperature_c(value: i16) -> f64 {
    f64::from(value)
}

/// Current in amperes for a Get-current reply value at `a_per_unit` amperes per unit.
pub fn current_a(value: i16, a_per_unit: f64) -> f64 {
    f64::from(value) * a_per_unit
}

/// Wire value for a physical reading at `units_per_value` (e.g. battery at 0.1 V per unit),
/// saturated to the 14-bit range; NaN gives 0.
pub fn to_wire(reading: f64, units_per_value: f64) -> i16 {
    let v = reading / units_per_value;
    if !v.is_finite() {
        return if v.is_nan() {
            0
        } else if v > 0.0 {
            16383
        } else {
            -16383
        };
    }
    v.round().clamp(-16383.0, 16383.0) as i16
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duty_extremes_and_stop() {
        assert_eq!(duty_to_motor_value(1.0), 2047);
        assert_eq!(duty_to_motor_value(-1.0), -2047);
        assert_eq!(duty_to_motor_value(0.0), 0);
        assert_eq!(duty_to_motor_value(f64::NAN), 0);
        assert_eq!(duty_to_motor_value(7.0), 2047);
        assert_eq!(duty_to_legacy(-1.0), (false, 127));
        assert_eq!(duty_to_legacy(0.5), (true, 64));
        assert_eq!(legacy_to_duty(false, 127), -1.0);
        assert_eq!(legacy_signed_to_duty(-64), -1.0);
        assert_eq!(legacy_signed_to_duty(63), 1.0);
    }

    #[test]
    fn ramp_times_match_the_manual() {
        // Default setting 1 is "1/4 second"; 2 is 1/8; 3 is 1/12.
        assert!((ramp_time_s(1).unwrap_or(0.0) - 0.256).abs() < 1e-9);
        assert!((ramp_time_s(2).unwrap_or(0.0) - 0.128).abs() < 1e-9);
        assert!((ramp_time_s(11).unwrap_or(0.0) - 256.0 / 15.25).abs() < 1e-9);
        assert_eq!(ramp_time_s(0), None);
        assert_eq!(ramp_time_s(81), None);
    }

    #[test]
    fn wire_scaling_saturates() {
        assert_eq!(to_wire(24.0, 0.1), 240);
        assert_eq!(to_wire(f64::INFINITY, 1.0), 16383);
        assert_eq!(to_wire(-1e9, 1.0), -16383);
        assert_eq!(to_wire(f64::NAN, 1.0), 0);
        assert!((battery_v(240) - 24.0).abs() < 1e-12);
    }
}
