//! The simulated IMU/AHRS: true heading and yaw rate plus a constant bias and white noise,
//! sampled at the IMU rate, from a seeded random source so a run is reproducible.

use serde::Deserialize;

use crate::rng::SplitMix64;
pub use scomber_daemon::ngc::table::wrap_pi;
use scomber_daemon::params::{Allowed, Bound, Get, Param, check};

/// IMU error model (`[imu]` of sim.toml).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImuModel {
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Heading white-noise standard deviation, degrees.
    pub heading_noise_deg: f64,
    /// Constant heading bias, degrees.
    pub heading_bias_deg: f64,
    /// Yaw-rate white-noise standard deviation, degrees per second.
    pub yaw_rate_noise_deg_s: f64,
    /// Constant yaw-rate bias, degrees per second.
    pub yaw_rate_bias_deg_s: f64,
    /// Seed of the noise.
    pub seed: u64,
}

const fn n(v: f64) -> Bound {
    Bound::Num(v)
}

/// Every key of `[plant.imu]`: unit, allowed values, meaning. [`ImuModel::validate`] checks
/// these and the README's reference is generated from them.
pub const IMU_PARAMS: &[Param<ImuModel>] = &[
    Param {
        key: "rate_hz",
        unit: "Hz",
        allowed: &[
            Allowed::Closed(n(1.0), n(1000.0)),
            Allowed::Rule("at most 1 / `plant.step_s` (one sample per physics tick)"),
        ],
        meaning: "IMU sample rate",
        get: Get::Num(|m| m.rate_hz),
    },
    Param {
        key: "heading_noise_deg",
        unit: "deg",
        allowed: &[Allowed::Closed(n(0.0), n(20.0))],
        meaning: "heading white noise, 1σ",
        get: Get::Num(|m| m.heading_noise_deg),
    },
    Param {
        key: "heading_bias_deg",
        unit: "deg",
        allowed: &[Allowed::Closed(n(-30.0), n(30.0))],
        meaning: "constant heading bias",
        get: Get::Num(|m| m.heading_bias_deg),
    },
    Param {
        key: "yaw_rate_noise_deg_s",
        unit: "deg/s",
        allowed: &[Allowed::Closed(n(0.0), n(50.0))],
        meaning: "yaw-rate white noise, 1σ",
        get: Get::Num(|m| m.yaw_rate_noise_deg_s),
    },
    Param {
        key: "yaw_rate_bias_deg_s",
        unit: "deg/s",
        allowed: &[Allowed::Closed(n(-10.0), n(10.0))],
        meaning: "constant yaw-rate bias",
        get: Get::Num(|m| m.yaw_rate_bias_deg_s),
    },
    Param {
        key: "seed",
        unit: "",
        allowed: &[Allowed::Rule("an unsigned 64-bit integer")],
        meaning: "seed of the noise (`sim --seed` overrides it)",
        get: Get::Other,
    },
];

impl ImuModel {
    /// Checks every value against [`IMU_PARAMS`]; the error names `plant.imu.<key>`, the value
    /// and the allowed range.
    pub fn validate(&self) -> Result<(), String> {
        check(IMU_PARAMS, self).map_err(|v| v.message("plant.imu."))
    }
}

/// One IMU reading (radians, CCW positive, heading wrapped to (-π, π]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuReading {
    pub heading_rad: f64,
    pub yaw_rate_rad_s: f64,
}

/// A sampling IMU.
#[derive(Debug, Clone)]
pub struct Imu {
    model: ImuModel,
    rng: SplitMix64,
    next_sample_s: f64,
}

impl Imu {
    pub fn new(model: ImuModel) -> Imu {
        Imu {
            model,
            rng: SplitMix64::new(model.seed),
            next_sample_s: 0.0,
        }
    }

    pub fn period_s(&self) -> f64 {
        1.0 / self.model.rate_hz
    }

    /// A sample if one is due at `time_s` (at most one per call), from the true state.
    pub fn sample(
        &mut self,
        time_s: f64,
        true_heading_rad: f64,
        true_yaw_rate_rad_s: f64,
    ) -> Option<ImuReading> {
        if time_s + 1e-12 < self.next_sample_s {
            return None;
        }
        self.next_sample_s += self.period_s();
        if self.next_sample_s < time_s {
            // Fell behind (a paused process): resynchronise instead of bursting.
            self.next_sample_s = time_s + self.period_s();
        }
        let m = &self.model;
        let heading = true_heading_rad
            + m.heading_bias_deg.to_radians()
            + m.heading_noise_deg.to_radians() * self.rng.normal();
        let yaw_rate = true_yaw_rate_rad_s
            + m.yaw_rate_bias_deg_s.to_radians()
            + m.yaw_rate_noise_deg_s.to_radians() * self.rng.normal();
        Some(ImuReading {
            heading_rad: wrap_pi(heading),
            yaw_rate_rad_s: yaw_rate,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> ImuModel {
        ImuModel {
            rate_hz: 50.0,
            heading_noise_deg: 0.5,
            heading_bias_deg: 1.0,
            yaw_rate_noise_deg_s: 0.2,
            yaw_rate_bias_deg_s: 0.0,
            seed: 3,
        }
    }

    #[test]
    fn samples_at_its_rate_with_bias_and_noise() {
        let mut imu = Imu::new(model());
        let mut count = 0;
        let mut mean_error = 0.0;
        for k in 0..10_000 {
            let t = k as f64 * 0.001; // 10 s at 1 kHz
            if let Some(r) = imu.sample(t, 0.3, 0.0) {
                count += 1;
                mean_error += r.heading_rad - 0.3;
            }
        }
        assert!(
            (499..=501).contains(&count),
            "{count} samples in 10 s at 50 Hz"
        );
        let mean_error_deg = (mean_error / count as f64).to_degrees();
        assert!((mean_error_deg - 1.0).abs() < 0.1, "bias {mean_error_deg}");
    }

    #[test]
    fn same_seed_same_samples_and_validation_names_key() {
        let mut a = Imu::new(model());
        let mut b = Imu::new(model());
        assert_eq!(a.sample(0.0, 1.0, 0.1), b.sample(0.0, 1.0, 0.1));
        let bad = ImuModel {
            rate_hz: f64::NAN,
            ..model()
        };
        assert!(bad.validate().unwrap_err().contains("imu.rate_hz = NaN"));
    }
}
