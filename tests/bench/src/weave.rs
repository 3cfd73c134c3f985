//! A plausible IMU for the bench's plant: the vehicle weaving about heading 0, the heading a
//! sine and the gyro its exact derivative, so the daemon's IMU plausibility checks
//! (`daemon/src/ngc/imu_plausibility.rs`: heading against the integrated gyro, drift, yaw-rate
//! limit) accept every sample — as they must accept a real AHRS on a turning fish. The weave
//! is slow enough for the yaw-rate limit and fast enough that the heading controller's demand,
//! hence the motor duties, change every control period.

use std::f64::consts::TAU;

/// Weave amplitude, rad.
pub const AMPLITUDE_RAD: f64 = 0.5;
/// Weave period, s (peak yaw rate `2 pi A / T` = 0.52 rad/s, a quarter of the daemon's
/// yaw-rate limit with the shipped manoeuvring map).
pub const PERIOD_S: f64 = 6.0;

/// (heading rad, yaw rate rad/s) at `t_s` seconds into the weave.
pub fn at(t_s: f64) -> (f64, f64) {
    let w = TAU / PERIOD_S;
    (
        AMPLITUDE_RAD * (w * t_s).sin(),
        AMPLITUDE_RAD * w * (w * t_s).cos(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use scomber_daemon::ngc::ImuMeasurement;
    use scomber_daemon::ngc::imu_plausibility::ImuPlausibility;
    use scomber_daemon::service::config::DaemonConfig;
    use scomber_rig::procs::TempDir;

    #[test]
    fn the_daemons_plausibility_checks_accept_the_weave_and_refuse_a_step() {
        let dir = TempDir::new("weave-test").unwrap();
        let paths = crate::daemon::write_config(dir.path(), "weave", |_| {}).unwrap();
        let ngc = DaemonConfig::load(&paths.config).unwrap().ngc;
        let map = &ngc.heading_control.manoeuvring_map;
        let mut p = ImuPlausibility::new(map, ngc.tail.max_hz, ngc.rates.imu_max_hz);
        let sample = |t: f64, (h, r): (f64, f64)| ImuMeasurement {
            stamp_s: t,
            heading_rad: h,
            yaw_rate_rad_s: r,
            valid: true,
            sequence: 0,
        };
        // 20 s at 100 Hz, a phase jitter of a few ms per sample.
        for k in 0..2000 {
            let t = k as f64 * 0.01 + 0.003 * ((k * 7) % 3) as f64;
            let checks = p.check_sample(&sample(t, at(t)));
            assert!(!checks.any(), "sample {k} at {t} s: {checks:?}");
        }
        // The old stimulus (heading flipped by 1 rad in one sample, gyro 0) is refused.
        let mut bad = false;
        for k in 0..10 {
            let t = 20.0 + k as f64 * 0.01;
            let h = if k % 2 == 0 { 0.5 } else { -0.5 };
            bad |= p.check_sample(&sample(t, (h, 0.0))).any();
        }
        assert!(bad, "a 1 rad step with gyro 0 must be refused");
    }
}
