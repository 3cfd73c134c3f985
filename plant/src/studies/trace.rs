//! A time series of one simulated run, for the report's metrics and the plot.

/// One control period's truth and telemetry.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TraceSample {
    pub time_s: f64,
    /// True centre of mass, world frame, m.
    pub x_m: f64,
    pub y_m: f64,
    /// True forebody heading, rad (unwrapped).
    pub heading_rad: f64,
    /// The core's heading setpoint, rad (NaN outside heading-controlled modes).
    pub heading_setpoint_rad: f64,
    /// The core's heading estimate, rad (wrapped).
    pub heading_estimate_rad: f64,
    /// True yaw rate of the forebody, rad/s.
    pub yaw_rate_rad_s: f64,
    /// The core's yaw-rate estimate, rad/s.
    pub yaw_rate_estimate_rad_s: f64,
    pub fin_engaged: bool,
    /// The core's parked flag: drive released and the crank at the feathered angle.
    pub fin_parked: bool,
    /// True fin crank angle (the plant's), rad in [0, 2 pi) (0 = start of the power stroke).
    pub fin_crank_rad: f64,
    /// Measured fin crank frequency, signed, Hz.
    pub fin_hz: f64,
    /// Measured tail-beat frequency, Hz.
    pub tail_hz: f64,
    /// True tail-beat frequency (the plant's tail crank), Hz.
    pub true_tail_hz: f64,
}

impl TraceSample {
    /// The sample of one control period `time_s` into the run: the plant's truth and the
    /// core's telemetry.
    pub fn record(
        time_s: f64,
        plant: &crate::physics::vehicle::PlantState,
        tel: &scomber_daemon::ngc::Telemetry,
    ) -> TraceSample {
        TraceSample {
            time_s,
            x_m: plant.com_x_m,
            y_m: plant.com_y_m,
            heading_rad: plant.heading_rad,
            heading_setpoint_rad: tel.heading_setpoint_rad,
            heading_estimate_rad: tel.heading_est_rad,
            yaw_rate_rad_s: plant.yaw_rate_rad_s,
            yaw_rate_estimate_rad_s: tel.yaw_rate_est_rad_s,
            fin_engaged: tel.fin_engaged,
            fin_parked: tel.fin_parked,
            fin_crank_rad: plant.fin_crank_rad.rem_euclid(std::f64::consts::TAU),
            fin_hz: tel.fin_hz_measured,
            tail_hz: tel.tail_hz_measured,
            true_tail_hz: plant.tail_crank_rate_rad_s / std::f64::consts::TAU,
        }
    }
}

/// The recorded run.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    pub samples: Vec<TraceSample>,
    /// Waypoints of the mission, if any (for the plot).
    pub waypoints: Vec<(f64, f64)>,
    /// The fin crank's park (feathered) angle, rad (`[ngc.fin_drive] park_crank_rad`).
    pub park_crank_rad: f64,
    /// Every write of the link to the driver (when the set-up asked to record it).
    pub wire: Vec<crate::lockstep::WireWrite>,
}

/// Centred moving average of `series` over `window` samples (shrinking at the ends): the
/// tail-beat average of a heading. The body yaws back and forth at the tail-beat frequency
/// (the paper's caudal moment, Eq. 13); that ripple is not a heading error, and the controller
/// must not chase it, so headings are judged on their average over one tail beat.
pub fn beat_average(series: &[f64], window: usize) -> Vec<f64> {
    let n = series.len();
    let half = window.max(1) / 2;
    let mut prefix = Vec::with_capacity(n + 1);
    prefix.push(0.0);
    for v in series {
        prefix.push(prefix[prefix.len() - 1] + v);
    }
    (0..n)
        .map(|i| {
            let lo = i.saturating_sub(half);
            let hi = (i + half + 1).min(n);
            (prefix[hi] - prefix[lo]) / (hi - lo) as f64
        })
        .collect()
}

/// Samples in one tail beat at `tail_hz`, for control period `dt_s` (1 if the tail is stopped).
pub fn beat_window(tail_hz: f64, dt_s: f64) -> usize {
    if tail_hz.is_finite() && tail_hz > 0.05 {
        ((1.0 / tail_hz) / dt_s).round().max(1.0) as usize
    } else {
        1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beat_average_removes_a_ripple_of_its_period_and_keeps_a_ramp() {
        let dt = 0.01;
        let f = 1.25;
        let series: Vec<f64> = (0..2000)
            .map(|k| {
                let t = k as f64 * dt;
                0.1 * t + 0.05 * (std::f64::consts::TAU * f * t).sin()
            })
            .collect();
        let avg = beat_average(&series, beat_window(f, dt));
        for (k, a) in avg.iter().enumerate().take(1900).skip(100) {
            let t = k as f64 * dt;
            assert!((a - 0.1 * t).abs() < 2e-3, "k={k}: {a} vs {}", 0.1 * t);
        }
        assert_eq!(beat_window(0.0, dt), 1);
        assert_eq!(beat_average(&[1.0, 2.0], 1), vec![1.0, 2.0]);
    }
}
