//! IMU plausibility beyond "finite and flagged valid": is the sample physically possible for
//! this vehicle, do heading and gyro agree, and is the feed what one AHRS would send?
//!
//! - **Yaw rate**: above [`YAW_RATE_MARGIN`] × the manoeuvring map's top turn rate (the fastest
//!   steady turn the fins can drive, generated from the plant) plus the yaw-rate amplitude of
//!   the tail's body ripple at the top tail frequency (at most [`TAIL_RIPPLE_MAX_RAD`] of yaw:
//!   `2 pi f A`) no sample is believed. The margin (assumed) leaves room for fin-pulse
//!   transients and disturbances.
//! - **Heading against the integrated gyro**: between consecutive samples the heading must
//!   change by what the gyro integrates to (trapezoid rule), within
//!   [`HEADING_STEP_TOLERANCE_RAD`] per sample, and the mismatch summed over
//!   [`DRIFT_WINDOW_S`] must stay within [`DRIFT_TOLERANCE_RAD`] (a frozen heading with a turning
//!   gyro). A heading flipping by π between samples fails at once. Raised after
//!   [`INCONSISTENT_TO_RAISE`] bad samples (a leaky count), cleared when they stop.
//! - **Feed**: more than one publisher on the IMU service (two sources interleaved), or more
//!   samples per second than [`SAMPLE_RATE_MARGIN`] × `rates.imu_max_hz` over a window of at
//!   least [`FEED_WINDOW_S`].
//!
//! Pure: samples, counts and times in, flags out.

use super::config::ManoeuvringMap;
use super::navigation::ImuMeasurement;
use super::table::wrap_pi;

/// Believed yaw rate: at most this multiple of the map's top turn rate (assumed).
pub const YAW_RATE_MARGIN: f64 = 4.0;
/// Largest body yaw ripple amplitude from the tail beat, rad (assumed: 10°, above the 3-5°
/// of the paper's tail kinematics).
pub const TAIL_RIPPLE_MAX_RAD: f64 = 0.1745;
/// Heading change between two samples beyond what the gyro integrates to, rad (assumed: well
/// above AHRS noise, well below a π flip).
pub const HEADING_STEP_TOLERANCE_RAD: f64 = 0.15;
/// Window over which the heading-gyro mismatch is summed, s.
pub const DRIFT_WINDOW_S: f64 = 2.0;
/// Largest summed heading-gyro mismatch over the window, rad (0.35 rad in 2 s: a gyro bias of
/// 10 °/s, far beyond a working AHRS).
pub const DRIFT_TOLERANCE_RAD: f64 = 0.35;
/// Bad samples (leaky count) that raise the heading-gyro fault.
pub const INCONSISTENT_TO_RAISE: u32 = 3;
/// Sample rate allowed above `rates.imu_max_hz`.
pub const SAMPLE_RATE_MARGIN: f64 = 1.5;
/// Shortest window the sample rate is measured over, s.
pub const FEED_WINDOW_S: f64 = 1.0;

/// The top believable yaw rate for a map and the top tail-beat frequency `tail_max_hz`, rad/s.
pub fn yaw_rate_limit_rad_s(map: &ManoeuvringMap, tail_max_hz: f64) -> f64 {
    let top = map
        .turn_rate_rad_s
        .iter()
        .flatten()
        .copied()
        .filter(|r| r.is_finite())
        .fold(0.0f64, |a, r| a.max(r.abs()));
    YAW_RATE_MARGIN * top + std::f64::consts::TAU * tail_max_hz.abs() * TAIL_RIPPLE_MAX_RAD
}

/// What the checks found (each a named fault in the core).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ImuChecks {
    pub yaw_rate_implausible: bool,
    pub heading_inconsistent: bool,
    pub extra_publisher: bool,
    pub sample_rate_too_high: bool,
}

impl ImuChecks {
    /// Whether the IMU must not be used for heading.
    pub fn any(&self) -> bool {
        self.yaw_rate_implausible
            || self.heading_inconsistent
            || self.extra_publisher
            || self.sample_rate_too_high
    }
}

#[derive(Debug, Clone, Copy)]
struct Last {
    stamp_s: f64,
    heading_rad: f64,
    rate_rad_s: f64,
}

/// The plausibility state of one IMU feed.
#[derive(Debug, Clone)]
pub struct ImuPlausibility {
    rate_limit_rad_s: f64,
    max_sample_hz: f64,
    last: Option<Last>,
    bad_count: u32,
    drift_rad: f64,
    drift_since_s: Option<f64>,
    drift_bad: bool,
    feed_window: Option<(f64, u64)>,
    checks: ImuChecks,
}

impl ImuPlausibility {
    pub fn new(map: &ManoeuvringMap, tail_max_hz: f64, imu_max_hz: f64) -> ImuPlausibility {
        ImuPlausibility {
            rate_limit_rad_s: yaw_rate_limit_rad_s(map, tail_max_hz),
            max_sample_hz: SAMPLE_RATE_MARGIN * imu_max_hz,
            last: None,
            bad_count: 0,
            drift_rad: 0.0,
            drift_since_s: None,
            drift_bad: false,
            feed_window: None,
            checks: ImuChecks::default(),
        }
    }

    /// The current findings.
    pub fn checks(&self) -> ImuChecks {
        self.checks
    }

    /// The yaw-rate limit in force, rad/s.
    pub fn rate_limit_rad_s(&self) -> f64 {
        self.rate_limit_rad_s
    }

    /// Check a fresh, finite, valid sample (a repeated stamp is ignored). Returns the findings.
    pub fn check_sample(&mut self, m: &ImuMeasurement) -> ImuChecks {
        if self.last.is_some_and(|l| m.stamp_s <= l.stamp_s) {
            return self.checks;
        }
        self.checks.yaw_rate_implausible = m.yaw_rate_rad_s.abs() > self.rate_limit_rad_s;
        if let Some(last) = self.last {
            let dt = m.stamp_s - last.stamp_s;
            // After a gap the heading may have moved any way: start again from this sample.
            if dt <= DRIFT_WINDOW_S {
                let integrated = 0.5 * (last.rate_rad_s + m.yaw_rate_rad_s) * dt;
                let mismatch = wrap_pi(m.heading_rad - last.heading_rad - integrated);
                if mismatch.abs() > HEADING_STEP_TOLERANCE_RAD {
                    self.bad_count = (self.bad_count + 2).min(2 * INCONSISTENT_TO_RAISE);
                } else {
                    self.bad_count = self.bad_count.saturating_sub(1);
                }
                self.drift_rad += mismatch;
                let since = *self.drift_since_s.get_or_insert(last.stamp_s);
                if m.stamp_s - since >= DRIFT_WINDOW_S {
                    self.drift_bad = self.drift_rad.abs() > DRIFT_TOLERANCE_RAD;
                    self.drift_rad = 0.0;
                    self.drift_since_s = Some(m.stamp_s);
                }
            } else {
                self.drift_rad = 0.0;
                self.drift_since_s = None;
            }
        }
        self.last = Some(Last {
            stamp_s: m.stamp_s,
            heading_rad: m.heading_rad,
            rate_rad_s: m.yaw_rate_rad_s,
        });
        let raised = self.checks.heading_inconsistent;
        self.checks.heading_inconsistent = self.drift_bad
            || self.bad_count >= 2 * INCONSISTENT_TO_RAISE
            || (raised && self.bad_count > 0);
        self.checks
    }

    /// The feed as the shell sees it at `now_s`: publishers attached to the IMU service and
    /// samples received since start.
    pub fn observe_feed(&mut self, now_s: f64, publishers: usize, samples_received: u64) {
        self.checks.extra_publisher = publishers > 1;
        match self.feed_window {
            Some((t0, n0)) if now_s - t0 >= FEED_WINDOW_S => {
                let hz = samples_received.saturating_sub(n0) as f64 / (now_s - t0);
                self.checks.sample_rate_too_high = hz > self.max_sample_hz;
                self.feed_window = Some((now_s, samples_received));
            }
            Some(_) => {}
            None => self.feed_window = Some((now_s, samples_received)),
        }
    }

    /// After an IMU outage: forget the previous sample (the next one starts afresh).
    pub fn reset_sample_history(&mut self) {
        self.last = None;
        self.bad_count = 0;
        self.drift_rad = 0.0;
        self.drift_since_s = None;
        self.drift_bad = false;
        self.checks.heading_inconsistent = false;
        self.checks.yaw_rate_implausible = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> ManoeuvringMap {
        ManoeuvringMap {
            speed_m_s: vec![0.1, 0.2],
            motor_hz: vec![0.5, 3.0],
            turn_rate_rad_s: vec![vec![0.1, 0.5], vec![0.05, 0.3]],
            turn_speed_factor: vec![vec![1.0, 1.0], vec![1.0, 1.0]],
        }
    }

    fn m(t: f64, h: f64, r: f64) -> ImuMeasurement {
        ImuMeasurement {
            stamp_s: t,
            heading_rad: wrap_pi(h),
            yaw_rate_rad_s: r,
            valid: true,
            sequence: 0,
        }
    }

    #[test]
    fn the_limit_comes_from_the_map() {
        assert!((yaw_rate_limit_rad_s(&map(), 0.0) - 2.0).abs() < 1e-12);
        let with_tail = 2.0 + std::f64::consts::TAU * 2.0 * TAIL_RIPPLE_MAX_RAD;
        assert!((yaw_rate_limit_rad_s(&map(), 2.0) - with_tail).abs() < 1e-12);
    }

    #[test]
    fn a_consistent_turn_with_tail_ripple_passes() {
        let mut p = ImuPlausibility::new(&map(), 1.0, 200.0);
        for k in 0..2000 {
            let t = f64::from(k) * 0.01;
            let w = std::f64::consts::TAU;
            let amp = 3f64.to_radians();
            let h = 0.3 * t + amp * (w * t).sin();
            let r = 0.3 + amp * w * (w * t).cos();
            let c = p.check_sample(&m(t, h, r));
            assert!(!c.any(), "t = {t}: {c:?}");
        }
    }

    #[test]
    fn a_yaw_rate_beyond_the_vehicle_is_refused() {
        let mut p = ImuPlausibility::new(&map(), 1.0, 200.0);
        assert!(p.check_sample(&m(0.0, 0.0, 19.0)).yaw_rate_implausible);
        assert!(!p.check_sample(&m(0.01, 0.0, 0.0)).yaw_rate_implausible);
    }

    #[test]
    fn a_heading_flipping_by_pi_is_inconsistent_with_the_gyro() {
        let mut p = ImuPlausibility::new(&map(), 1.0, 200.0);
        let mut raised_at = None;
        for k in 0..20 {
            let h = if k % 2 == 0 {
                0.0
            } else {
                std::f64::consts::PI
            };
            if p.check_sample(&m(f64::from(k) * 0.01, h, 0.0))
                .heading_inconsistent
            {
                raised_at.get_or_insert(k);
            }
        }
        assert!(raised_at.is_some_and(|k| k <= 5), "{raised_at:?}");
    }

    #[test]
    fn a_frozen_heading_with_a_turning_gyro_is_inconsistent() {
        let mut p = ImuPlausibility::new(&map(), 1.0, 200.0);
        let mut seen = false;
        for k in 0..600 {
            seen |= p
                .check_sample(&m(f64::from(k) * 0.01, 1.0, 0.4))
                .heading_inconsistent;
        }
        assert!(seen);
    }

    #[test]
    fn two_publishers_and_a_flood_are_named() {
        let mut p = ImuPlausibility::new(&map(), 1.0, 200.0);
        p.observe_feed(0.0, 1, 0);
        p.observe_feed(1.0, 1, 200);
        assert_eq!(p.checks(), ImuChecks::default());
        p.observe_feed(2.0, 2, 10_200);
        assert!(p.checks().extra_publisher);
        assert!(p.checks().sample_rate_too_high);
        p.observe_feed(3.0, 1, 10_300);
        assert!(!p.checks().any());
    }
}
