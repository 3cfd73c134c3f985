//! Heading controller: heading error and yaw rate -> signed fin-drive frequency demand.
//!
//! Physics (paper §2.1-§3.2): the steering moment of the drag-based fin stroke grows with the
//! square of the blade velocity (eq. 4, 14), i.e. with the motor frequency squared; the body
//! resists yaw with quadratic damping `N_r|r| r|r|` (eq. 12, Table 2). Hence a steady turn rate
//! about proportional to the motor frequency, captured (with its speed dependence, paper
//! Table 3) by the manoeuvring map in config. Reversing the motor mirrors the stroke and the
//! moment (DESIGN.md).
//!
//! Control law, time-optimal-like ("bang-bang with a braking curve"):
//! 1. With the peak moment `I a_max` at `max_hz` and quadratic damping balancing it at the
//!    map's top turn rate `r_m`, reverse full thrust decelerates at `a_max (1 + r^2/r_m^2)`,
//!    so the stopping angle from rate `r` is
//!    `theta_s(r) = r_m^2 / (2 a) ln(1 + r^2/r_m^2) + |r| t_lead`
//!    (`a` = planned braking deceleration, `t_lead` = motor reversal time).
//! 2. The desired turn rate is the rate whose stopping angle equals the remaining error:
//!    `r_d = sign(e) min(k r_m, r_m sqrt(exp(2 a |e'| / r_m^2) - 1))`, `|e'| = |e| - |r| t_lead`.
//!    Far from the target this is the full rate; braking starts when the remaining angle
//!    equals the stopping angle. Close to the target the rate is further capped to
//!    `|e| / approach_time_s` (an exponential end game, no bang-bang chatter).
//! 3. Following a shaped reference ([`super::reference`]) that turns at `r_ref`, the desired
//!    rate is `r_ref` plus the correction of steps 1-2 for the error to the reference, within
//!    `±k r_m`.
//! 4. Frequency: feed-forward from the inverted manoeuvring map at `r_d`, plus feedback
//!    `k_r (r_d - r)`; a rate above `r_d` reverses the motor (braking an overshoot).
//!
//! `a`, `t_lead`, the approach time and `k_r` are scheduled with the speed ([`scheduled`]):
//! one value per row of the manoeuvring map, linear between rows. The fins' authority falls
//! with the speed (the map's top rate at 3 Hz: 0.48 rad/s at 0.125 BL/s, 0.18 at 1 BL/s, paper
//! Table 3's radii growing with the speed), and the heading estimate lags by about a tail beat,
//! which is 8x longer at 0.125 BL/s than at 1 BL/s: one constant cannot suit every speed.

use super::config::{HeadingControlConfig, ManoeuvringMap};
use super::table::interp;

/// The heading controller's speed-scheduled values at one speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scheduled {
    /// Yaw-rate feedback gain, Hz per rad/s.
    pub rate_gain_hz_per_rad_s: f64,
    /// Planned braking deceleration, rad/s².
    pub brake_decel_rad_s2: f64,
    /// Motor-reversal lead, s.
    pub brake_lead_s: f64,
    /// Time constant of the final approach, s.
    pub approach_time_s: f64,
}

/// The speed schedule at `speed_m_s` (linear between the manoeuvring map's rows, clamped
/// outside; NaN speed gives the first row).
pub fn scheduled(cfg: &HeadingControlConfig, speed_m_s: f64) -> Scheduled {
    let rows = &cfg.manoeuvring_map.speed_m_s;
    let at = |ys: &[f64]| interp(rows, ys, speed_m_s);
    Scheduled {
        rate_gain_hz_per_rad_s: at(&cfg.rate_gain_hz_per_rad_s),
        brake_decel_rad_s2: (cfg.yaw_accel_max_rad_s2 * at(&cfg.brake_accel_fraction)).max(1e-6),
        brake_lead_s: at(&cfg.brake_lead_s),
        approach_time_s: at(&cfg.approach_time_s).max(1e-3),
    }
}

/// Steady turn rate of column `j` of the map at `speed_m_s`, rad/s.
fn column_rate(m: &ManoeuvringMap, j: usize, speed_m_s: f64) -> f64 {
    let n = m.speed_m_s.len();
    let s = speed_m_s;
    if n == 0 {
        return 0.0;
    }
    if s.is_nan() || s <= m.speed_m_s[0] {
        return m.turn_rate_rad_s[0][j];
    }
    if s >= m.speed_m_s[n - 1] {
        return m.turn_rate_rad_s[n - 1][j];
    }
    let mut i = 1;
    while i < n - 1 && m.speed_m_s[i] < s {
        i += 1;
    }
    let (s0, s1) = (m.speed_m_s[i - 1], m.speed_m_s[i]);
    let (r0, r1) = (m.turn_rate_rad_s[i - 1][j], m.turn_rate_rad_s[i][j]);
    r0 + (r1 - r0) * (s - s0) / (s1 - s0)
}

/// Steady turn rate at motor frequency `motor_hz >= 0` and speed, rad/s. Below the first
/// column the rate falls linearly to 0 at 0 Hz; above the last it is clamped.
pub fn turn_rate(m: &ManoeuvringMap, motor_hz: f64, speed_m_s: f64) -> f64 {
    let f = motor_hz.abs();
    let cols = m.motor_hz.len();
    if cols == 0 || !f.is_finite() {
        return 0.0;
    }
    if f <= m.motor_hz[0] {
        return column_rate(m, 0, speed_m_s) * f / m.motor_hz[0];
    }
    for j in 1..cols {
        if f <= m.motor_hz[j] {
            let (f0, f1) = (m.motor_hz[j - 1], m.motor_hz[j]);
            let (r0, r1) = (
                column_rate(m, j - 1, speed_m_s),
                column_rate(m, j, speed_m_s),
            );
            return r0 + (r1 - r0) * (f - f0) / (f1 - f0);
        }
    }
    column_rate(m, cols - 1, speed_m_s)
}

/// Motor frequency giving the steady turn rate `|rate_rad_s|` at this speed, Hz (the map
/// inverted; clamped to the last column).
pub fn motor_hz_for_rate(m: &ManoeuvringMap, rate_rad_s: f64, speed_m_s: f64) -> f64 {
    let r = rate_rad_s.abs();
    let cols = m.motor_hz.len();
    if cols == 0 || !r.is_finite() {
        return 0.0;
    }
    let r0 = column_rate(m, 0, speed_m_s);
    if r <= r0 {
        return m.motor_hz[0] * r / r0;
    }
    for j in 1..cols {
        let r1 = column_rate(m, j, speed_m_s);
        let rp = column_rate(m, j - 1, speed_m_s);
        if r <= r1 {
            let (f0, f1) = (m.motor_hz[j - 1], m.motor_hz[j]);
            return f0 + (f1 - f0) * (r - rp) / (r1 - rp);
        }
    }
    m.motor_hz[cols - 1]
}

/// Stopping angle from yaw rate `rate_rad_s` with full reverse thrust, rad (step 1 above),
/// with the braking of schedule `s`.
pub fn stopping_angle_rad(s: &Scheduled, r_max_rad_s: f64, rate_rad_s: f64) -> f64 {
    let rm2 = r_max_rad_s * r_max_rad_s;
    let r = rate_rad_s.abs();
    rm2 / (2.0 * s.brake_decel_rad_s2) * (r * r / rm2).ln_1p() + r * s.brake_lead_s
}

/// Signed fin-frequency demand and the desired yaw rate of one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnDemand {
    /// Signed motor frequency, Hz, clamped to `[-max_hz, max_hz]` (positive: port turn).
    pub fin_hz_signed: f64,
    /// Desired yaw rate, rad/s.
    pub rate_des_rad_s: f64,
}

/// Compute the demand from heading error (setpoint - estimate, wrapped, rad), estimated yaw
/// rate (rad/s), speed (m/s) and the setpoint's own rate (rad/s, 0 for a fixed heading), with
/// `max_hz` the mechanism's top frequency.
pub fn turn_demand(
    cfg: &HeadingControlConfig,
    max_hz: f64,
    err_rad: f64,
    rate_rad_s: f64,
    speed_m_s: f64,
    setpoint_rate_rad_s: f64,
) -> TurnDemand {
    if !err_rad.is_finite() || !rate_rad_s.is_finite() || !setpoint_rate_rad_s.is_finite() {
        return TurnDemand {
            fin_hz_signed: 0.0,
            rate_des_rad_s: 0.0,
        };
    }
    let map = &cfg.manoeuvring_map;
    let r_m = turn_rate(map, max_hz, speed_m_s).max(1e-6);
    let s = scheduled(cfg, speed_m_s);
    let a = s.brake_decel_rad_s2;
    let cap = cfg.turn_rate_fraction * r_m;
    let e_eff = (err_rad.abs() - rate_rad_s.abs() * s.brake_lead_s).max(0.0);
    let arg = 2.0 * a * e_eff / (r_m * r_m);
    let profile = if arg > 50.0 {
        f64::INFINITY
    } else {
        r_m * arg.exp_m1().sqrt()
    };
    // Near the target, an exponential approach (`|e| / approach_time_s`) instead of the
    // braking curve's infinite slope at zero error: no bang-bang chatter in the end game.
    let linear = err_rad.abs() / s.approach_time_s;
    let rate_des =
        (setpoint_rate_rad_s + err_rad.signum() * profile.min(cap).min(linear)).clamp(-cap, cap);
    let ff = rate_des.signum() * motor_hz_for_rate(map, rate_des, speed_m_s);
    let fb = s.rate_gain_hz_per_rad_s * (rate_des - rate_rad_s);
    TurnDemand {
        fin_hz_signed: (ff + fb).clamp(-max_hz, max_hz),
        rate_des_rad_s: rate_des,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn map() -> ManoeuvringMap {
        ManoeuvringMap {
            motor_hz: vec![0.5, 1.0, 3.0],
            speed_m_s: vec![0.1, 0.8],
            turn_rate_rad_s: vec![vec![0.04, 0.08, 0.24], vec![0.02, 0.04, 0.12]],
            turn_speed_factor: vec![vec![1.0; 3], vec![1.0; 3]],
        }
    }

    fn cfg() -> HeadingControlConfig {
        HeadingControlConfig {
            engage_deg: 3.0,
            release_deg: 1.0,
            release_rate_deg_s: 1.0,
            min_dwell_s: 1.0,
            trim_fraction: 0.0,
            trim_wait_s: 0.0,
            rate_gain_hz_per_rad_s: vec![20.0; 2],
            yaw_accel_max_rad_s2: 0.3,
            brake_accel_fraction: vec![0.8; 2],
            brake_lead_s: vec![0.2; 2],
            turn_rate_fraction: 1.0,
            approach_time_s: vec![1e-3; 2],
            manoeuvring_map: map(),
        }
    }

    #[test]
    fn map_interpolates_and_inverts() {
        let m = map();
        assert!((turn_rate(&m, 1.0, 0.1) - 0.08).abs() < 1e-12);
        assert!((turn_rate(&m, 2.0, 0.1) - 0.16).abs() < 1e-12);
        assert!((turn_rate(&m, 1.0, 0.45) - 0.06).abs() < 1e-12);
        assert!((turn_rate(&m, 0.25, 0.1) - 0.02).abs() < 1e-12);
        for f in [0.1, 0.5, 0.7, 1.3, 2.9] {
            for v in [0.05, 0.3, 0.9] {
                let r = turn_rate(&m, f, v);
                assert!(
                    (motor_hz_for_rate(&m, r, v) - f).abs() < 1e-9,
                    "f {f} v {v}"
                );
            }
        }
        assert_eq!(motor_hz_for_rate(&m, 10.0, 0.1), 3.0);
    }

    #[test]
    fn far_from_target_full_rate_near_target_brakes() {
        let c = cfg();
        let far = turn_demand(&c, 3.0, 1.5, 0.0, 0.1, 0.0);
        assert_eq!(far.fin_hz_signed, 3.0);
        assert!((far.rate_des_rad_s - 0.24).abs() < 1e-9);
        let far_neg = turn_demand(&c, 3.0, -1.5, 0.0, 0.1, 0.0);
        assert_eq!(far_neg.fin_hz_signed, -3.0);
        // Turning at full rate, inside the stopping angle: reverse the motor.
        let theta = stopping_angle_rad(&scheduled(&c, 0.1), 0.24, 0.24);
        let brake = turn_demand(&c, 3.0, 0.5 * theta, 0.24, 0.1, 0.0);
        assert!(brake.fin_hz_signed < -1.0, "{brake:?}");
        // Overshot (error negative, still turning positive): full reverse.
        let over = turn_demand(&c, 3.0, -0.02, 0.2, 0.1, 0.0);
        assert_eq!(over.fin_hz_signed, -3.0);
        // NaN gives no demand.
        assert_eq!(
            turn_demand(&c, 3.0, f64::NAN, 0.0, 0.1, 0.0).fin_hz_signed,
            0.0
        );
    }

    #[test]
    fn a_turning_setpoint_adds_its_rate_within_the_cap() {
        let c = cfg();
        // On the reference, turning with it: the demand is the map's frequency for its rate.
        let d = turn_demand(&c, 3.0, 0.0, 0.08, 0.1, 0.08);
        assert!((d.rate_des_rad_s - 0.08).abs() < 1e-12, "{d:?}");
        assert!((d.fin_hz_signed - 1.0).abs() < 1e-9, "{d:?}");
        let d = turn_demand(&c, 3.0, 0.0, -0.08, 0.1, -0.08);
        assert!((d.fin_hz_signed + 1.0).abs() < 1e-9, "{d:?}");
        // Behind a reference already at the top rate: no more than the top rate.
        let d = turn_demand(&c, 3.0, 0.3, 0.24, 0.1, 0.24);
        assert!((d.rate_des_rad_s - 0.24).abs() < 1e-12, "{d:?}");
        assert_eq!(
            turn_demand(&c, 3.0, 0.0, 0.0, 0.1, f64::NAN).fin_hz_signed,
            0.0
        );
    }

    #[test]
    fn desired_rate_profile_matches_stopping_angle() {
        let mut c = cfg();
        c.brake_lead_s = vec![0.0; 2];
        let d = turn_demand(&c, 3.0, 0.05, 0.0, 0.1, 0.0);
        let theta = stopping_angle_rad(&scheduled(&c, 0.1), 0.24, d.rate_des_rad_s);
        assert!((theta - 0.05).abs() < 1e-9, "theta {theta}");
    }

    #[test]
    fn the_schedule_interpolates_between_the_map_rows_and_clamps_outside() {
        let mut c = cfg();
        c.rate_gain_hz_per_rad_s = vec![10.0, 24.0];
        c.brake_accel_fraction = vec![1.0, 2.0];
        c.brake_lead_s = vec![0.1, 0.3];
        c.approach_time_s = vec![0.4, 0.8];
        // Rows at 0.1 and 0.8 m/s: halfway at 0.45 m/s.
        let mid = scheduled(&c, 0.45);
        assert!((mid.rate_gain_hz_per_rad_s - 17.0).abs() < 1e-12, "{mid:?}");
        assert!((mid.brake_decel_rad_s2 - 0.45).abs() < 1e-12, "{mid:?}");
        assert!((mid.brake_lead_s - 0.2).abs() < 1e-12, "{mid:?}");
        assert!((mid.approach_time_s - 0.6).abs() < 1e-12, "{mid:?}");
        assert_eq!(scheduled(&c, 0.0), scheduled(&c, 0.1));
        assert_eq!(scheduled(&c, 2.0).rate_gain_hz_per_rad_s, 24.0);
        assert_eq!(scheduled(&c, f64::NAN), scheduled(&c, 0.1));
        // The feedback acts with the speed's gain: the same 0.01 rad/s rate error gives
        // 0.1 Hz at the slow row (10 Hz per rad/s) and 0.24 Hz at the fast one (24).
        let slow = turn_demand(&c, 3.0, 0.0, 0.0, 0.1, 0.01);
        let fast = turn_demand(&c, 3.0, 0.0, 0.0, 0.8, 0.01);
        let ff = |v: f64| motor_hz_for_rate(&c.manoeuvring_map, 0.01, v);
        assert!(
            (slow.fin_hz_signed - ff(0.1) - 0.1).abs() < 1e-9,
            "{slow:?}"
        );
        assert!(
            (fast.fin_hz_signed - ff(0.8) - 0.24).abs() < 1e-9,
            "{fast:?}"
        );
    }
}
