//! Navigation: heading and yaw-rate estimate, IMU checks, speed estimate, dead reckoning.
//!
//! **Heading filter.** The tail makes the forebody yaw-oscillate at the tail-beat frequency
//! (paper eq. 13: the caudal-fin lateral force and moment go as `sin(2 pi f t + phi)`), so the
//! measured heading and yaw rate carry a zero-mean periodic ripple that the controller must
//! not chase. A moving average over exactly one tail-beat period `T = 1/f_tail` nulls that
//! fundamental and all its harmonics. It lags a ramp by `T/2`, so the estimate adds back the
//! (equally averaged) yaw rate times `T/2`:
//! `psi_hat = mean_T(psi) + (T/2) mean_T(r)`, `r_hat = mean_T(r)`,
//! which is exact for a steady turn and leaves only an acceleration-dependent error during
//! spin-up and braking. The window follows the measured tail frequency (commanded while
//! the encoder is unusable), clamped to `[filter_min_window_s, filter_max_window_s]`.
//! Samples live in a ring buffer sized once at construction (no allocation when stepping).
//!
//! **Speed.** There is no speed sensor: the speed estimate is the cruise map evaluated at the
//! measured tail frequency, through a first-order lag for the body's surge inertia. Limits:
//! steady straight swimming only; no water current; the drag of engaged fins and the speed
//! lost in a tight turn are ignored; the map itself is an assumption until calibrated.
//!
//! **Position.** Dead reckoning `x' = V cos psi`, `y' = V sin psi` from the filtered heading
//! and speed estimate, starting at (0, 0). No side-slip, no current: the error grows without
//! bound with distance (a few % of distance travelled at best); good for short missions and
//! relative patterns, not for absolute navigation.

use super::config::NavigationConfig;
use super::table::{interp, wrap_pi};

/// One IMU/AHRS sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuMeasurement {
    /// Monotonic timestamp of the sample, s (same clock as `CoreInput::now_s`).
    pub stamp_s: f64,
    /// Heading, rad, counter-clockwise from +x (z up).
    pub heading_rad: f64,
    /// Yaw rate, rad/s, counter-clockwise positive.
    pub yaw_rate_rad_s: f64,
    /// The sensor's own validity flag.
    pub valid: bool,
}

/// Result of checking the latest IMU sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ImuStatus {
    /// No sample, or the newest is older than `imu_stale_s` (or from the future by more).
    pub stale: bool,
    /// Flagged invalid by the sensor, or a value not finite / out of range.
    pub invalid: bool,
}

/// Largest yaw rate an IMU sample may report before it is called invalid, rad/s.
pub const MAX_PLAUSIBLE_YAW_RATE_RAD_S: f64 = 20.0;

/// Check staleness and validity of `imu` at time `now_s`.
pub fn check_imu(cfg: &NavigationConfig, imu: Option<&ImuMeasurement>, now_s: f64) -> ImuStatus {
    let Some(m) = imu else {
        return ImuStatus {
            stale: true,
            invalid: false,
        };
    };
    let age = now_s - m.stamp_s;
    let stale = !(age.is_finite() && age <= cfg.imu_stale_s && age >= -cfg.imu_stale_s);
    let invalid = !m.valid
        || !m.heading_rad.is_finite()
        || !m.yaw_rate_rad_s.is_finite()
        || m.heading_rad.abs() > 100.0
        || m.yaw_rate_rad_s.abs() > MAX_PLAUSIBLE_YAW_RATE_RAD_S;
    ImuStatus { stale, invalid }
}

#[derive(Debug, Clone, Copy, Default)]
struct Sample {
    stamp_s: f64,
    heading_unwrapped_rad: f64,
    yaw_rate_rad_s: f64,
}

/// Tail-beat-synchronous moving-average heading filter (see module docs).
#[derive(Debug, Clone)]
pub struct HeadingFilter {
    buf: Vec<Sample>,
    head: usize,
    len: usize,
    last_stamp_s: f64,
    last_wrapped_rad: f64,
    unwrapped_rad: f64,
    heading_rad: f64,
    yaw_rate_rad_s: f64,
    initialised: bool,
}

impl HeadingFilter {
    /// Buffer for `max_window_s` of samples at `imu_max_hz` (allocated here, once).
    pub fn new(max_window_s: f64, imu_max_hz: f64) -> HeadingFilter {
        let cap = ((max_window_s * imu_max_hz).ceil() as usize).clamp(1, 1 << 20) + 2;
        HeadingFilter {
            buf: vec![Sample::default(); cap],
            head: 0,
            len: 0,
            last_stamp_s: f64::NEG_INFINITY,
            last_wrapped_rad: 0.0,
            unwrapped_rad: 0.0,
            heading_rad: 0.0,
            yaw_rate_rad_s: 0.0,
            initialised: false,
        }
    }

    /// Forget all samples (after an IMU outage: restart from the next sample).
    pub fn reset(&mut self) {
        self.len = 0;
        self.initialised = false;
        self.last_stamp_s = f64::NEG_INFINITY;
    }

    pub fn initialised(&self) -> bool {
        self.initialised
    }

    /// Filtered heading, rad in (-pi, pi].
    pub fn heading_rad(&self) -> f64 {
        wrap_pi(self.heading_rad)
    }

    /// Filtered yaw rate, rad/s.
    pub fn yaw_rate_rad_s(&self) -> f64 {
        self.yaw_rate_rad_s
    }

    /// Add a sample if it is newer than the last one, then re-average over `window_s`.
    /// The caller passes only checked (fresh, valid) samples.
    pub fn push(&mut self, m: &ImuMeasurement, window_s: f64) {
        if m.stamp_s <= self.last_stamp_s {
            return; // repeated sample
        }
        if self.initialised {
            self.unwrapped_rad += wrap_pi(m.heading_rad - self.last_wrapped_rad);
        } else {
            self.unwrapped_rad = wrap_pi(m.heading_rad);
            self.initialised = true;
        }
        self.last_wrapped_rad = m.heading_rad;
        self.last_stamp_s = m.stamp_s;
        let cap = self.buf.len();
        let idx = (self.head + self.len) % cap;
        self.buf[idx] = Sample {
            stamp_s: m.stamp_s,
            heading_unwrapped_rad: self.unwrapped_rad,
            yaw_rate_rad_s: m.yaw_rate_rad_s,
        };
        if self.len < cap {
            self.len += 1;
        } else {
            self.head = (self.head + 1) % cap;
        }
        // Drop samples older than the window (keep at least the newest).
        while self.len > 1 && self.buf[self.head].stamp_s <= m.stamp_s - window_s {
            self.head = (self.head + 1) % cap;
            self.len -= 1;
        }
        let (mut sum_h, mut sum_r) = (0.0, 0.0);
        // Average relative to the newest heading to keep the sum well conditioned.
        for k in 0..self.len {
            let s = &self.buf[(self.head + k) % cap];
            sum_h += s.heading_unwrapped_rad - self.unwrapped_rad;
            sum_r += s.yaw_rate_rad_s;
        }
        let n = self.len as f64;
        let mean_h = self.unwrapped_rad + sum_h / n;
        let mean_r = sum_r / n;
        // Lag of the average: half the time span actually covered.
        let oldest = self.buf[self.head].stamp_s;
        let half_span = 0.5 * (m.stamp_s - oldest);
        self.yaw_rate_rad_s = mean_r;
        self.heading_rad = mean_h + half_span * mean_r;
        // Re-base the unwrapped accumulator if it ever grows large (many turns).
        if self.unwrapped_rad.abs() > 1e6 {
            self.reset();
        }
    }
}

/// Averaging window for a tail-beat frequency, s.
pub fn window_for_tail_hz(cfg: &NavigationConfig, tail_hz: f64) -> f64 {
    let t = if tail_hz.is_finite() && tail_hz.abs() > 1e-6 {
        1.0 / tail_hz.abs()
    } else {
        cfg.filter_min_window_s
    };
    t.clamp(cfg.filter_min_window_s, cfg.filter_max_window_s)
}

/// Speed estimate from the tail frequency through the cruise map, with a first-order lag.
#[derive(Debug, Clone, Default)]
pub struct SpeedEstimator {
    speed_m_s: f64,
}

impl SpeedEstimator {
    pub fn speed_m_s(&self) -> f64 {
        self.speed_m_s
    }

    pub fn update(&mut self, cfg: &NavigationConfig, tail_hz: f64, dt_s: f64) -> f64 {
        let m = &cfg.cruise_map;
        let target = interp(&m.tail_hz, &m.speed_m_s, tail_hz.abs());
        let alpha = if cfg.speed_lag_s > 0.0 {
            dt_s / (cfg.speed_lag_s + dt_s)
        } else {
            1.0
        };
        self.speed_m_s += alpha * (target - self.speed_m_s);
        self.speed_m_s
    }
}

/// Dead-reckoned plane position, m.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DeadReckoning {
    pub x_m: f64,
    pub y_m: f64,
}

impl DeadReckoning {
    pub fn update(&mut self, heading_rad: f64, speed_m_s: f64, dt_s: f64) {
        if heading_rad.is_finite() && speed_m_s.is_finite() {
            self.x_m += speed_m_s * heading_rad.cos() * dt_s;
            self.y_m += speed_m_s * heading_rad.sin() * dt_s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{PI, TAU};

    fn sample(t: f64, h: f64, r: f64) -> ImuMeasurement {
        ImuMeasurement {
            stamp_s: t,
            heading_rad: wrap_pi(h),
            yaw_rate_rad_s: r,
            valid: true,
        }
    }

    #[test]
    fn rejects_tail_oscillation_and_tracks_a_steady_turn() {
        let f_tail = 1.0;
        let amp = 3.0_f64.to_radians();
        let turn = 0.2; // rad/s
        let mut filt = HeadingFilter::new(2.5, 100.0);
        let mut worst_hold: f64 = 0.0;
        let mut worst_turn: f64 = 0.0;
        for k in 0..1000 {
            let t = f64::from(k) * 0.01;
            // First 5 s straight at heading 1 rad, then a steady turn.
            let (h0, r0) = if t < 5.0 { (1.0, 0.0) } else { (1.0 + turn * (t - 5.0), turn) };
            let w = TAU * f_tail;
            let h = h0 + amp * (w * t).sin();
            let r = r0 + amp * w * (w * t).cos();
            filt.push(&sample(t, h, r), 1.0 / f_tail);
            let e = wrap_pi(filt.heading_rad() - h0).abs();
            if (1.5..5.0).contains(&t) {
                worst_hold = worst_hold.max(e);
            }
            if t > 6.5 {
                worst_turn = worst_turn.max(e);
                assert!((filt.yaw_rate_rad_s() - turn).abs() < 0.01);
            }
        }
        // Raw ripple is 3 deg; the estimate is within a small fraction of it.
        assert!(worst_hold < 0.2_f64.to_radians(), "hold {}", worst_hold.to_degrees());
        assert!(worst_turn < 0.3_f64.to_radians(), "turn {}", worst_turn.to_degrees());
    }

    #[test]
    fn unwraps_across_pi() {
        let mut filt = HeadingFilter::new(1.0, 100.0);
        for k in 0..200 {
            let t = f64::from(k) * 0.01;
            filt.push(&sample(t, PI - 0.5 + 0.5 * t, 0.5), 0.5);
        }
        // True heading at t=1.99 is pi + 0.495 -> wrapped -pi + 0.495.
        assert!(wrap_pi(filt.heading_rad() - (PI + 0.495)).abs() < 1e-6);
    }

    #[test]
    fn imu_checks() {
        let cfg = NavigationConfig {
            imu_stale_s: 0.1,
            filter_min_window_s: 0.05,
            filter_max_window_s: 2.0,
            speed_lag_s: 1.0,
            cruise_map: super::super::config::CruiseMap {
                tail_hz: vec![0.0, 4.0],
                speed_m_s: vec![0.0, 0.8],
            },
        };
        let ok = sample(1.0, 0.0, 0.0);
        assert_eq!(check_imu(&cfg, Some(&ok), 1.05), ImuStatus { stale: false, invalid: false });
        assert!(check_imu(&cfg, Some(&ok), 1.2).stale);
        assert!(check_imu(&cfg, None, 1.0).stale);
        assert!(check_imu(&cfg, Some(&ok), f64::NAN).stale);
        let mut bad = ok;
        bad.valid = false;
        assert!(check_imu(&cfg, Some(&bad), 1.0).invalid);
        bad = ok;
        bad.yaw_rate_rad_s = f64::INFINITY;
        assert!(check_imu(&cfg, Some(&bad), 1.0).invalid);
        assert!((window_for_tail_hz(&cfg, 1.0) - 1.0).abs() < 1e-12);
        assert!((window_for_tail_hz(&cfg, 0.0) - 0.05).abs() < 1e-12);
        assert!((window_for_tail_hz(&cfg, 0.1) - 2.0).abs() < 1e-12);
        let mut sp = SpeedEstimator::default();
        for _ in 0..2000 {
            sp.update(&cfg, 2.0, 0.01);
        }
        assert!((sp.speed_m_s() - 0.4).abs() < 1e-6);
    }

    #[test]
    fn dead_reckoning_integrates_heading_and_speed() {
        let mut dr = DeadReckoning::default();
        for _ in 0..100 {
            dr.update(PI / 2.0, 0.5, 0.01);
        }
        assert!(dr.x_m.abs() < 1e-9 && (dr.y_m - 0.5).abs() < 1e-9);
    }
}
