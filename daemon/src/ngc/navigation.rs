//! Navigation: heading and yaw-rate estimate, IMU checks, speed estimate, dead reckoning.
//!
//! **Heading filter.** The tail makes the forebody yaw-oscillate at the tail-beat frequency
//! (paper eq. 13: the caudal-fin lateral force and moment go as `sin(2 pi f t + phi)`), so the
//! measured heading and yaw rate carry a periodic ripple that the controller must not chase.
//! A plain moving average over one tail period nulls it but lags a turn by half a period
//! (0.5 s at 1 Hz), which makes braking late and the loop limit-cycle. Two low-lag filters,
//! both tuned to the measured tail frequency, selected by `navigation.heading_filter`:
//! - `kalman` (default, [`super::heading_kf`]): mean heading and rate plus a harmonic
//!   oscillator at the tail frequency, updated with heading and gyro; a notch at the tail
//!   frequency that passes steering with little lag, robust to fin-pulse jerks and noise.
//! - `fit`: over a sliding window of one tail period `T` (clamped to
//!   `[filter_min_window_s, filter_max_window_s]`) a least-squares fit of
//!   `psi(t) = a + b tau + c tau^2 + d sin(w dt) + e cos(w dt)` (`dt = t - now`, `tau = dt/T`,
//!   `w = 2 pi f_tail`) to the heading and (weighted) gyro samples; reports `a` and `b/T`.
//!   Exact for constant angular acceleration, but less robust to the fin's pulsed moment at
//!   slow tail beats (long windows).
//!
//! Both run at the tail's **mean** beat frequency: the crank of the undulating tail speeds up
//! and slows down within each beat under its varying load (±17 % at 0.25 BL/s on the
//! simulated plant), but the body's yaw ripple, the response of the body to the tail's moment,
//! is a steady sinusoid at the mean frequency. Tuned to the crank's instantaneous frequency the
//! Kalman filter's notch slips in phase within every beat and lets ~10 % of the ripple into the
//! yaw rate (in a 0.25 BL/s hold 1.0°/s RMS against 0.6°/s at the mean frequency, example
//! `hold_trace`); the measured frequency is therefore averaged over `BEAT_AVERAGE_PERIODS`
//! beats (first order) before it tunes a filter.
//!
//! Samples live in a ring buffer sized once at construction (no allocation when stepping).
//!
//! **Speed.** There is no speed sensor: the speed estimate is the cruise map evaluated at the
//! measured tail frequency, through a first-order lag for the body's surge inertia. Limits:
//! steady straight swimming only; no water current; the drag of engaged fins and the speed
//! lost in a tight turn are ignored; the map itself is an assumption until calibrated.
//!
//! **Position** ([`super::position_fix`]). Dead reckoning `x' = k V cos psi`, `y' = k V sin psi`
//! from the filtered heading and this speed estimate, starting at (0, 0) or the set start pose.
//! No side-slip, no current: without fixes the error grows without bound with distance (a few
//! % of distance travelled at best); position fixes, fused by a Kalman filter that also
//! estimates the map's speed scale `k`, bound it.

use super::config::{HeadingFilterKind, ManoeuvringMap, NavigationConfig};
use super::heading_kf::{HeadingKf, KfTuning};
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
    /// Bus sequence number of the sample (0 where there is no bus, e.g. the lockstep).
    pub sequence: u64,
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

/// Weight of a gyro sample against a heading sample in the fit, s (rad/s -> rad).
const GYRO_WEIGHT_S: f64 = 1.0;

/// Time constant of the tail's mean beat frequency, in beats: long enough to smooth the
/// crank's within-beat speed changes (a first-order average over 2 beats leaves ~8 % of
/// them), short enough to follow a speed change in a few seconds.
const BEAT_AVERAGE_PERIODS: f64 = 2.0;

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
    kf: Option<HeadingKf>,
    /// The tail's mean beat frequency, Hz (None until the first finite sample).
    beat_hz: Option<f64>,
}

impl HeadingFilter {
    /// The filter the navigation config asks for.
    pub fn from_config(cfg: &NavigationConfig, imu_max_hz: f64) -> HeadingFilter {
        let mut f = HeadingFilter::new(cfg.filter_max_window_s, imu_max_hz);
        if cfg.heading_filter == HeadingFilterKind::Kalman {
            f.kf = Some(HeadingKf::new(KfTuning {
                heading_noise_rad: cfg.heading_noise_deg.to_radians(),
                gyro_noise_rad_s: cfg.gyro_noise_deg_s.to_radians(),
                accel_psd: cfg.accel_psd,
                ripple_psd: cfg.ripple_psd,
            }));
        }
        f
    }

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
            kf: None,
            beat_hz: None,
        }
    }

    /// Forget all samples (after an IMU outage: restart from the next sample).
    pub fn reset(&mut self) {
        self.len = 0;
        self.initialised = false;
        self.last_stamp_s = f64::NEG_INFINITY;
        self.beat_hz = None;
        if let Some(kf) = self.kf.as_mut() {
            kf.reset();
        }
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

    /// Least-squares fit over the buffered window of
    /// `psi(t) = a + b tau + c tau^2 + d sin(w dt) + e cos(w dt)`, `tau = (t - now)/T`,
    /// `dt = t - now`; returns the ripple-free heading `a` and rate `b / T` at `now`.
    /// The sinusoid is left out when the window holds less than half a ripple period.
    fn fit(&self, now_s: f64, window_s: f64, ripple_hz: f64) -> Option<(f64, f64)> {
        let cap = self.buf.len();
        let span = (now_s - self.buf[self.head].stamp_s).max(1e-6);
        let w = std::f64::consts::TAU * ripple_hz.abs();
        let with_ripple = ripple_hz.is_finite() && ripple_hz.abs() * span >= 0.5;
        let n = if with_ripple { 5 } else { 3 };
        if self.len < n + 2 {
            return None;
        }
        let scale = span.max(window_s.min(span * 2.0));
        let mut ata = [[0.0f64; 5]; 5];
        let mut atb = [0.0f64; 5];
        for k in 0..self.len {
            let s = &self.buf[(self.head + k) % cap];
            let dt = s.stamp_s - now_s;
            let tau = dt / scale;
            let phi = [1.0, tau, tau * tau, (w * dt).sin(), (w * dt).cos()];
            let y = s.heading_unwrapped_rad - self.unwrapped_rad;
            // The gyro row: the model's time derivative, weighted by GYRO_WEIGHT_S.
            let g = GYRO_WEIGHT_S;
            let psi_dot = [
                0.0,
                g / scale,
                g * 2.0 * dt / (scale * scale),
                g * w * (w * dt).cos(),
                -g * w * (w * dt).sin(),
            ];
            let yr = g * s.yaw_rate_rad_s;
            for i in 0..n {
                atb[i] += phi[i] * y + psi_dot[i] * yr;
                for j in 0..n {
                    ata[i][j] += phi[i] * phi[j] + psi_dot[i] * psi_dot[j];
                }
            }
        }
        let x = solve(&mut ata, &mut atb, n)?;
        Some((self.unwrapped_rad + x[0], x[1] / scale))
    }

    /// The tail's mean beat frequency, Hz: `tail_hz` averaged over `BEAT_AVERAGE_PERIODS`
    /// beats (first order), advanced by `dt_s`. A non-finite `tail_hz` passes through.
    fn mean_beat_hz(&mut self, tail_hz: f64, dt_s: f64) -> f64 {
        if !tail_hz.is_finite() {
            return tail_hz;
        }
        let mean = match self.beat_hz {
            // Within a beat the crank speed varies far less than 2:1; a measurement that far
            // from the mean is a tail starting, stopping or changing speed: start over there.
            Some(m) if (tail_hz - m).abs() <= 0.5 * m.abs().max(tail_hz.abs()) => {
                let tau_s = BEAT_AVERAGE_PERIODS / m.abs().max(0.05);
                m + (dt_s / tau_s).clamp(0.0, 1.0) * (tail_hz - m)
            }
            _ => tail_hz,
        };
        self.beat_hz = Some(mean);
        mean
    }

    /// Add a sample if it is newer than the last one, then re-fit over `window_s` with the
    /// ripple at the mean of `ripple_hz` (the measured tail-beat frequency, see the module
    /// docs). The caller passes only checked (fresh, valid) samples.
    pub fn push(&mut self, m: &ImuMeasurement, window_s: f64, ripple_hz: f64) {
        if m.stamp_s <= self.last_stamp_s {
            return; // repeated sample
        }
        let dt = if self.initialised {
            m.stamp_s - self.last_stamp_s
        } else {
            0.0
        };
        let ripple_hz = self.mean_beat_hz(ripple_hz, dt);
        if let Some(kf) = self.kf.as_mut() {
            kf.update(m.heading_rad, m.yaw_rate_rad_s, ripple_hz, dt);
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
        if let Some(kf) = &self.kf {
            self.heading_rad = kf.heading_rad();
            self.yaw_rate_rad_s = kf.yaw_rate_rad_s();
        } else {
            self.fit_now(m, window_s, ripple_hz);
        }
        // Re-base the unwrapped accumulator if it ever grows large (many turns).
        if self.unwrapped_rad.abs() > 1e6 {
            self.reset();
        }
    }

    fn fit_now(&mut self, m: &ImuMeasurement, window_s: f64, ripple_hz: f64) {
        match self.fit(m.stamp_s, window_s, ripple_hz) {
            Some((h, r)) => {
                self.heading_rad = h;
                self.yaw_rate_rad_s = r;
            }
            None => {
                self.heading_rad = self.unwrapped_rad;
                self.yaw_rate_rad_s = m.yaw_rate_rad_s;
            }
        }
    }
}

/// Solve the `n x n` (n <= 5) normal equations by Gaussian elimination with partial
/// pivoting; `None` when singular.
fn solve(a: &mut [[f64; 5]; 5], b: &mut [f64; 5], n: usize) -> Option<[f64; 5]> {
    let trace: f64 = (0..n).map(|i| a[i][i].abs()).sum();
    let eps = 1e-12 * trace.max(1e-300);
    for col in 0..n {
        let piv = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() <= eps {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        let pivot_row = a[col];
        for row in col + 1..n {
            let f = a[row][col] / pivot_row[col];
            for (x, p) in a[row][col..n].iter_mut().zip(&pivot_row[col..n]) {
                *x -= f * p;
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 5];
    for i in (0..n).rev() {
        let mut acc = b[i];
        for k in i + 1..n {
            acc -= a[i][k] * x[k];
        }
        x[i] = acc / a[i][i];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Fit window for a tail-beat frequency (one ripple period, clamped), s.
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

    /// Advances the estimate: the cruise map's speed at `tail_hz`, slowed by the turn the fins
    /// are driving at `fin_hz` (the manoeuvring map's speed factor), through a first-order lag.
    pub fn update(
        &mut self,
        cfg: &NavigationConfig,
        map: &ManoeuvringMap,
        tail_hz: f64,
        fin_hz: f64,
        dt_s: f64,
    ) -> f64 {
        let m = &cfg.cruise_map;
        let cruise = interp(&m.tail_hz, &m.speed_m_s, tail_hz.abs());
        let target = cruise * turn_speed_factor(map, fin_hz.abs(), cruise);
        let alpha = if cfg.speed_lag_s > 0.0 {
            dt_s / (cfg.speed_lag_s + dt_s)
        } else {
            1.0
        };
        self.speed_m_s += alpha * (target - self.speed_m_s);
        self.speed_m_s
    }
}

/// Surge speed in a steady turn at fin frequency `fin_hz` over the cruise speed `speed_m_s`,
/// from the manoeuvring map: 1 with the fins at rest, linear up to the map's first column, then
/// bilinear over (speed, frequency), clamped at the map's edges.
pub fn turn_speed_factor(map: &ManoeuvringMap, fin_hz: f64, speed_m_s: f64) -> f64 {
    if !(fin_hz.is_finite() && fin_hz > 0.0) || map.speed_m_s.is_empty() {
        return 1.0;
    }
    let row_factor = |row: &[f64]| {
        if fin_hz <= map.motor_hz[0] {
            1.0 + (row[0] - 1.0) * fin_hz / map.motor_hz[0]
        } else {
            interp(&map.motor_hz, row, fin_hz)
        }
    };
    let speeds = &map.speed_m_s;
    let k = speeds.partition_point(|s| *s <= speed_m_s);
    if k == 0 {
        return row_factor(&map.turn_speed_factor[0]);
    }
    if k >= speeds.len() {
        return row_factor(&map.turn_speed_factor[speeds.len() - 1]);
    }
    let (lo, hi) = (
        row_factor(&map.turn_speed_factor[k - 1]),
        row_factor(&map.turn_speed_factor[k]),
    );
    let w = (speed_m_s - speeds[k - 1]) / (speeds[k] - speeds[k - 1]);
    lo + w * (hi - lo)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ngc::heading_kf::{HeadingKf, KfTuning};
    use std::f64::consts::{PI, TAU};

    fn sample(t: f64, h: f64, r: f64) -> ImuMeasurement {
        ImuMeasurement {
            stamp_s: t,
            heading_rad: wrap_pi(h),
            yaw_rate_rad_s: r,
            valid: true,
            sequence: 0,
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
            let (h0, r0) = if t < 5.0 {
                (1.0, 0.0)
            } else {
                (1.0 + turn * (t - 5.0), turn)
            };
            let w = TAU * f_tail;
            let h = h0 + amp * (w * t).sin();
            let r = r0 + amp * w * (w * t).cos();
            filt.push(&sample(t, h, r), 1.0 / f_tail, f_tail);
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
        assert!(
            worst_hold < 0.2_f64.to_radians(),
            "hold {}",
            worst_hold.to_degrees()
        );
        assert!(
            worst_turn < 0.3_f64.to_radians(),
            "turn {}",
            worst_turn.to_degrees()
        );
    }

    /// The tail crank speeds up and slows down within each beat (here ±17 %, as on the
    /// simulated plant at 0.25 BL/s); the body's ripple is a sinusoid at the mean frequency.
    /// Tuned to the beat mean, the Kalman filter keeps it out of the yaw rate.
    #[test]
    fn the_ripple_filter_runs_at_the_tail_s_mean_beat_frequency() {
        let mut filt = HeadingFilter::new(2.5, 100.0);
        filt.kf = Some(HeadingKf::new(KfTuning {
            heading_noise_rad: 0.5_f64.to_radians(),
            gyro_noise_rad_s: 0.5_f64.to_radians(),
            accel_psd: 0.1,
            ripple_psd: 1e-3,
        }));
        let (f0, amp) = (0.65, 3.0_f64.to_radians());
        let w = TAU * f0;
        let (mut sq, mut n) = (0.0, 0);
        for k in 0..6000 {
            let t = f64::from(k) * 0.01;
            let tail_hz = f0 * (1.0 + 0.17 * (w * t + 1.0).sin());
            let m = sample(t, amp * (w * t).sin(), amp * w * (w * t).cos());
            // Stopped at first: the mean starts over when the tail starts.
            let measured = if t < 1.0 { 0.0 } else { tail_hz };
            filt.push(&m, 1.0 / f0, measured);
            if t > 10.0 {
                sq += filt.yaw_rate_rad_s().powi(2);
                n += 1;
            }
        }
        let rms_deg_s = (sq / f64::from(n)).sqrt().to_degrees();
        assert!(
            rms_deg_s < 0.2,
            "ripple left in the rate: {rms_deg_s} deg/s"
        );
        assert!(
            (filt.beat_hz.unwrap() - f0).abs() < 0.02 * f0,
            "{:?}",
            filt.beat_hz
        );
        filt.reset();
        assert_eq!(filt.beat_hz, None);
    }

    #[test]
    fn unwraps_across_pi() {
        let mut filt = HeadingFilter::new(1.0, 100.0);
        for k in 0..200 {
            let t = f64::from(k) * 0.01;
            filt.push(&sample(t, PI - 0.5 + 0.5 * t, 0.5), 0.5, 0.0);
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
            heading_filter: HeadingFilterKind::Fit,
            heading_noise_deg: 0.5,
            gyro_noise_deg_s: 0.5,
            accel_psd: 0.1,
            ripple_psd: 1e-3,
            cruise_map: super::super::config::CruiseMap {
                tail_hz: vec![0.0, 4.0],
                speed_m_s: vec![0.0, 0.8],
            },
            position_fix: super::super::config::PositionFixConfig {
                initial_sigma_m: 0.1,
                initial_speed_scale_sigma: 0.1,
                position_psd_m2_s: 1e-3,
                speed_scale_psd_1_s: 1e-6,
                gate_chi2: 13.8,
                max_age_s: 2.0,
                max_future_s: 0.05,
                min_sigma_m: 0.05,
                reinit_after_outliers: 3,
            },
        };
        let ok = sample(1.0, 0.0, 0.0);
        assert_eq!(
            check_imu(&cfg, Some(&ok), 1.05),
            ImuStatus {
                stale: false,
                invalid: false
            }
        );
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
        let map = ManoeuvringMap {
            motor_hz: vec![1.0, 3.0],
            speed_m_s: vec![0.2, 0.4],
            turn_rate_rad_s: vec![vec![0.1, 0.3], vec![0.05, 0.15]],
            turn_speed_factor: vec![vec![0.5, 0.25], vec![0.75, 0.5]],
        };
        let mut sp = SpeedEstimator::default();
        for _ in 0..2000 {
            sp.update(&cfg, &map, 2.0, 0.0, 0.01);
        }
        assert!((sp.speed_m_s() - 0.4).abs() < 1e-6);
        // Turning with the fins at 3 Hz at 0.4 m/s cruise: half the speed.
        for _ in 0..2000 {
            sp.update(&cfg, &map, 2.0, -3.0, 0.01);
        }
        assert!((sp.speed_m_s() - 0.2).abs() < 1e-6, "{}", sp.speed_m_s());
    }

    #[test]
    fn turn_speed_factor_interpolates_from_rest_through_the_map() {
        let map = ManoeuvringMap {
            motor_hz: vec![1.0, 3.0],
            speed_m_s: vec![0.2, 0.4],
            turn_rate_rad_s: vec![vec![0.1, 0.3], vec![0.05, 0.15]],
            turn_speed_factor: vec![vec![0.5, 0.25], vec![0.75, 0.5]],
        };
        assert_eq!(turn_speed_factor(&map, 0.0, 0.2), 1.0);
        assert!((turn_speed_factor(&map, 0.5, 0.2) - 0.75).abs() < 1e-12);
        assert!((turn_speed_factor(&map, 2.0, 0.2) - 0.375).abs() < 1e-12);
        assert!((turn_speed_factor(&map, 3.0, 0.3) - 0.375).abs() < 1e-12);
        assert!((turn_speed_factor(&map, 9.0, 9.0) - 0.5).abs() < 1e-12);
        assert_eq!(turn_speed_factor(&map, f64::NAN, 0.2), 1.0);
    }
}
#[cfg(test)]
mod fit_tests {
    use super::*;
    use std::f64::consts::TAU;

    /// Under a 3 deg tail ripple, a turn at constant angular acceleration and a decaying
    /// coast (peak rate 0.25 rad/s, the top turn rate) are tracked with no lag (a moving
    /// average would lag by half a period).
    #[test]
    fn tracks_acceleration_and_coast_without_lag() {
        for (f, accel) in [(0.5_f64, 0.05), (1.0, 0.05), (4.0, -0.05)] {
            let amp = 3.0_f64.to_radians();
            let win = (1.0 / f).clamp(0.5, 2.5);
            let mut filt = HeadingFilter::new(2.5, 200.0);
            let (mut worst_h, mut worst_r): (f64, f64) = (0.0, 0.0);
            for k in 0..1000 {
                let t = f64::from(k) * 0.01;
                let w = TAU * f;
                // Accelerate for 5 s, then coast with the rate decaying (time constant 8 s: I/(c V)).
                let (h0, r0) = if t < 5.0 {
                    (0.5 * accel * t * t, accel * t)
                } else {
                    let r5 = accel * 5.0;
                    let tc = t - 5.0;
                    (
                        12.5 * accel + r5 * 8.0 * (1.0 - (-tc / 8.0).exp()),
                        r5 * (-tc / 8.0).exp(),
                    )
                };
                let m = ImuMeasurement {
                    stamp_s: t,
                    heading_rad: wrap_pi(h0 + amp * (w * t).sin()),
                    yaw_rate_rad_s: r0 + amp * w * (w * t).cos(),
                    valid: true,
                    sequence: 0,
                };
                filt.push(&m, win, f);
                let settled = t > win + 0.1 && !(5.0..5.0 + win + 0.1).contains(&t);
                if settled {
                    worst_h = worst_h.max(wrap_pi(filt.heading_rad() - h0).abs());
                    worst_r = worst_r.max((filt.yaw_rate_rad_s() - r0).abs());
                }
            }
            assert!(
                worst_h.to_degrees() < 0.05,
                "f {f}: heading {}",
                worst_h.to_degrees()
            );
            assert!(worst_r < 2e-3, "f {f}: rate {worst_r}");
        }
    }
}
