//! The emulated serial AHRS: `scomber-plant hil` can present its IMU readings (rate, noise and
//! bias from `[plant.imu]`) as the sentences a serial AHRS sends — VectorNav VN-100 `$VNYMR` or
//! NMEA 0183 `ROT` + `HDT` — on a pty at `ahrs.device_path`, for `scomber-ahrs` to read,
//! instead of publishing `ImuSample`s on the bus itself (`plant.imu_output`).
//!
//! The sensor's frames come from the driver's own inverse conversion
//! (`scomber_daemon::ahrs::frames`); the plant is planar, so the VN-100 is level (pitch and roll
//! 0, gravity on −z, the magnetic field along the sensor's north).

use serde::Deserialize;

use scomber_daemon::ahrs::frames::{sensor_heading_deg, sensor_turn_rate_cw_rad_s};
use scomber_daemon::ahrs::nmea0183::{encode_hdt, encode_rot};
use scomber_daemon::ahrs::vectornav::{Ymr, encode};

use crate::physics::imu::ImuReading;

/// Where the plant's IMU readings go (`plant.imu_output`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ImuOutput {
    /// `ImuSample`s on `<prefix>/imu`, published by the plant.
    Bus,
    /// `$VNYMR` on a pty at `ahrs.device_path`.
    Vectornav,
    /// `$HEROT` then `$HEHDT` on a pty at `ahrs.device_path`.
    Nmea,
}

impl ImuOutput {
    /// The word in the config file.
    pub fn name(self) -> &'static str {
        match self {
            ImuOutput::Bus => "bus",
            ImuOutput::Vectornav => "vectornav",
            ImuOutput::Nmea => "nmea",
        }
    }
}

/// Standard gravity, m/s² (the level sensor's accelerometer reading on −z).
const G_M_S2: f64 = 9.80665;
/// Horizontal magnetic field the emulated VN-100 reports, gauss (assumed: mid-latitude
/// horizontal intensity, about 0.2 G).
const MAG_HORIZONTAL_GAUSS: f64 = 0.2;

/// The sentences one reading is sent as; `None` for [`ImuOutput::Bus`].
pub fn sentences(output: ImuOutput, r: &ImuReading) -> Option<String> {
    let heading_deg = sensor_heading_deg(r.heading_rad);
    let rate_cw_rad_s = sensor_turn_rate_cw_rad_s(r.yaw_rate_rad_s);
    match output {
        ImuOutput::Bus => None,
        ImuOutput::Vectornav => {
            // Yaw in (−180, 180] as the VN-100 reports it; the field of north seen in the
            // body frame.
            let yaw_deg = if heading_deg > 180.0 {
                heading_deg - 360.0
            } else {
                heading_deg
            };
            let (s, c) = yaw_deg.to_radians().sin_cos();
            Some(encode(&Ymr {
                yaw_deg,
                pitch_deg: 0.0,
                roll_deg: 0.0,
                mag_gauss: [MAG_HORIZONTAL_GAUSS * c, -MAG_HORIZONTAL_GAUSS * s, 0.0],
                accel_m_s2: [0.0, 0.0, -G_M_S2],
                gyro_rad_s: [0.0, 0.0, rate_cw_rad_s],
            }))
        }
        ImuOutput::Nmea => Some(format!(
            "{}{}",
            encode_rot(rate_cw_rad_s.to_degrees() * 60.0),
            encode_hdt(heading_deg)
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scomber_daemon::ahrs::{AhrsDecoder, Decoded, SampleAssembler};
    use scomber_daemon::ngc::table::wrap_pi;

    /// What scomber-ahrs makes of the emulated sentences.
    fn through_the_driver(output: ImuOutput, r: &ImuReading) -> (f64, f64) {
        let text = sentences(output, r).unwrap();
        let mut d = AhrsDecoder::new(0.0);
        let mut a = SampleAssembler::new(1_000_000);
        let mut samples = Vec::new();
        d.push(text.as_bytes(), |x| {
            if let Decoded::Reading(reading) = x
                && let Some(s) = a.on_reading(reading, 0)
            {
                samples.push(s);
            }
        });
        assert_eq!(samples.len(), 1, "{text}");
        assert!(samples[0].is_usable(), "{text}");
        (samples[0].heading_rad, samples[0].yaw_rate_rad_s)
    }

    #[test]
    fn each_protocol_round_trips_through_the_driver_to_the_reading() {
        for (output, heading_tol, rate_tol) in [
            // $VNYMR: 0.001 deg, 1e-6 rad/s.
            (ImuOutput::Vectornav, 2e-5, 1e-6),
            // HDT 0.1 deg, ROT 0.01 deg/min.
            (ImuOutput::Nmea, 1e-3, 1e-5),
        ] {
            for k in -31..=31 {
                let r = ImuReading {
                    heading_rad: f64::from(k) * 0.1,
                    yaw_rate_rad_s: f64::from(k) * 0.01,
                };
                let (h, w) = through_the_driver(output, &r);
                assert!(
                    wrap_pi(h - r.heading_rad).abs() < heading_tol,
                    "{output:?} {r:?}: {h}"
                );
                assert!(
                    (w - r.yaw_rate_rad_s).abs() < rate_tol,
                    "{output:?} {r:?}: {w}"
                );
            }
        }
        assert!(
            sentences(
                ImuOutput::Bus,
                &ImuReading {
                    heading_rad: 0.0,
                    yaw_rate_rad_s: 0.0
                }
            )
            .is_none()
        );
    }
}
