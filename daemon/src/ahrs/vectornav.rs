//! VectorNav VN-100 ASCII output: `$VNYMR` (register 27, "Yaw, Pitch, Roll, Magnetic,
//! Acceleration, and Angular Rates", VN-100 User Manual UM001 §7.2.3), as the sensor sends it
//! asynchronously or as the reply `$VNRRG,27,...` to a read-register command.
//!
//! Fields, in order: yaw, pitch, roll (deg; a 3-2-1 Euler sequence from North-East-Down to the
//! sensor's body frame x forward, y right, z down), magnetic x, y, z (gauss), acceleration
//! x, y, z (m/s²), angular rate x, y, z (rad/s, body frame, bias-compensated).
//!
//! The bus wants the rate of the heading, not the body z rate: with pitch θ and roll φ the
//! Euler kinematics of the 3-2-1 sequence give ψ̇_NED = (q sin φ + r cos φ) / cos θ, which
//! [`super::frames`] turns into the bus's counter-clockwise rate. Near θ = ±90° the yaw angle is
//! undefined (gimbal lock): past [`MAX_PITCH_DEG`] the reading is marked invalid.

use super::line::Sentence;
use super::reading::{FieldError, Reading, number};

/// Largest |pitch| at which yaw and its rate are trusted, deg (a swimming fish is far from it).
pub const MAX_PITCH_DEG: f64 = 80.0;

/// One `$VNYMR` measurement, in the sensor's units and frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ymr {
    pub yaw_deg: f64,
    pub pitch_deg: f64,
    pub roll_deg: f64,
    pub mag_gauss: [f64; 3],
    pub accel_m_s2: [f64; 3],
    /// Body angular rate p, q, r, rad/s.
    pub gyro_rad_s: [f64; 3],
}

impl Ymr {
    /// Rate of the NED yaw angle (clockwise seen from above), rad/s.
    pub fn yaw_rate_ned_rad_s(&self) -> f64 {
        let (phi, theta) = (self.roll_deg.to_radians(), self.pitch_deg.to_radians());
        let [_, q, r] = self.gyro_rad_s;
        (q * phi.sin() + r * phi.cos()) / theta.cos()
    }

    /// The attitude reading (bus frames), `heading_offset_deg` added to the yaw first.
    pub fn reading(&self, heading_offset_deg: f64) -> Reading {
        Reading::Attitude {
            heading_rad: super::frames::bus_heading_rad(self.yaw_deg + heading_offset_deg),
            yaw_rate_rad_s: super::frames::bus_yaw_rate_rad_s(self.yaw_rate_ned_rad_s()),
            valid: self.pitch_deg.abs() <= MAX_PITCH_DEG,
        }
    }
}

/// Parses a `$VNYMR` or `$VNRRG,27` sentence; `None` for any other sentence.
pub fn parse(s: &Sentence) -> Option<Result<Ymr, FieldError>> {
    let mut fields = s.fields();
    match s.address() {
        "VNYMR" => {}
        "VNRRG" => {
            let register = fields.next()?;
            if register.trim_start_matches('0') != "27" {
                return None;
            }
        }
        _ => return None,
    }
    let mut v = [0.0; 12];
    let mut n = 0;
    for f in fields {
        if n == v.len() {
            return Some(Err(FieldError("VNYMR has more than 12 fields")));
        }
        v[n] = match number(f) {
            Some(x) => x,
            None => return Some(Err(FieldError("VNYMR field is not a finite number"))),
        };
        n += 1;
    }
    if n != v.len() {
        return Some(Err(FieldError("VNYMR has fewer than 12 fields")));
    }
    let ymr = Ymr {
        yaw_deg: v[0],
        pitch_deg: v[1],
        roll_deg: v[2],
        mag_gauss: [v[3], v[4], v[5]],
        accel_m_s2: [v[6], v[7], v[8]],
        gyro_rad_s: [v[9], v[10], v[11]],
    };
    if ymr.yaw_deg.abs() > 180.0 || ymr.pitch_deg.abs() > 90.0 || ymr.roll_deg.abs() > 180.0 {
        return Some(Err(FieldError("VNYMR attitude out of range")));
    }
    Some(Ok(ymr))
}

/// A `$VNYMR` sentence (CR LF ended, checksum computed) in the sensor's fixed-width format,
/// for the emulated sensor and tests.
pub fn encode(ymr: &Ymr) -> String {
    let [mx, my, mz] = ymr.mag_gauss;
    let [ax, ay, az] = ymr.accel_m_s2;
    let [p, q, r] = ymr.gyro_rad_s;
    super::line::sentence(&format!(
        "VNYMR,{:+08.3},{:+08.3},{:+08.3},{mx:+07.4},{my:+07.4},{mz:+07.4},\
         {ax:+07.3},{ay:+07.3},{az:+07.3},{p:+09.6},{q:+09.6},{r:+09.6}",
        ymr.yaw_deg, ymr.pitch_deg, ymr.roll_deg
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ahrs::line::{LineFramer, sentence};
    use std::f64::consts::FRAC_PI_2;

    fn one(text: &str) -> Sentence {
        let mut f = LineFramer::new();
        let mut out = Vec::new();
        f.push(text.as_bytes(), |r| out.push(r));
        assert_eq!(out.len(), 1, "{text:?}");
        out.remove(0).unwrap()
    }

    #[test]
    fn the_manuals_register_27_example_parses_with_its_published_checksum() {
        // UM001 §7.2.3, example response, checksum 4F as printed.
        let s = one(
            "$VNRRG,27,+006.380,+000.023,-001.953,+1.0640,-0.2531,+3.0614,+00.005,+00.344,\
             -09.758,-0.001222,-0.000450,-0.001218*4F\r\n",
        );
        let y = parse(&s).unwrap().unwrap();
        assert_eq!((y.yaw_deg, y.pitch_deg, y.roll_deg), (6.38, 0.023, -1.953));
        assert_eq!(y.mag_gauss, [1.064, -0.2531, 3.0614]);
        assert_eq!(y.accel_m_s2, [0.005, 0.344, -9.758]);
        assert_eq!(y.gyro_rad_s, [-0.001222, -0.00045, -0.001218]);
    }

    #[test]
    fn the_async_vnymr_of_the_same_data_parses_and_converts() {
        let s = one(
            "$VNYMR,+006.380,+000.023,-001.953,+1.0640,-0.2531,+3.0614,+00.005,+00.344,\
             -09.758,-0.001222,-0.000450,-0.001218*67\r\n",
        );
        let y = parse(&s).unwrap().unwrap();
        let Reading::Attitude {
            heading_rad,
            yaw_rate_rad_s,
            valid,
        } = y.reading(0.0)
        else {
            panic!("not an attitude")
        };
        assert!(valid);
        assert!((heading_rad - (FRAC_PI_2 - 6.38_f64.to_radians())).abs() < 1e-12);
        // Level enough that the heading rate is nearly −r (r = −0.001218 rad/s clockwise).
        assert!((yaw_rate_rad_s - 0.001218).abs() < 2e-5, "{yaw_rate_rad_s}");
    }

    #[test]
    fn a_rolled_sensor_turning_level_reports_the_heading_rate_not_the_body_rate() {
        // Rolled 30°, turning 0.2 rad/s clockwise (NED) at level pitch: the body sees
        // q = 0.2 sin 30°, r = 0.2 cos 30°.
        let phi = 30.0_f64.to_radians();
        let y = Ymr {
            yaw_deg: 90.0,
            pitch_deg: 0.0,
            roll_deg: 30.0,
            mag_gauss: [0.0; 3],
            accel_m_s2: [0.0, 0.0, -9.81],
            gyro_rad_s: [0.0, 0.2 * phi.sin(), 0.2 * phi.cos()],
        };
        assert!((y.yaw_rate_ned_rad_s() - 0.2).abs() < 1e-12);
        let Reading::Attitude {
            yaw_rate_rad_s,
            heading_rad,
            ..
        } = y.reading(0.0)
        else {
            panic!()
        };
        assert!((yaw_rate_rad_s + 0.2).abs() < 1e-12);
        assert!(heading_rad.abs() < 1e-12, "east is ψ = 0");
        // A configured offset (declination, mounting) turns the heading, not the rate.
        let Reading::Attitude { heading_rad, .. } = y.reading(-90.0) else {
            panic!()
        };
        assert!((heading_rad - FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn encode_round_trips_through_the_framer_and_parser() {
        let y = Ymr {
            yaw_deg: -123.456,
            pitch_deg: 4.5,
            roll_deg: -0.25,
            mag_gauss: [0.25, -0.5, 0.125],
            accel_m_s2: [0.1, -0.2, -9.806],
            gyro_rad_s: [0.001, -0.002, 0.345678],
        };
        let text = encode(&y);
        let back = parse(&one(&text)).unwrap().unwrap();
        assert_eq!(back, y, "{text}");
    }

    #[test]
    fn bad_field_counts_and_values_are_errors_and_other_registers_are_not_vnymr() {
        for body in [
            "VNYMR,+006.380,+000.023",
            "VNYMR,+006.380,+000.023,-001.953,+1.0640,-0.2531,+3.0614,+00.005,+00.344,-09.758,-0.001222,-0.000450,-0.001218,1",
            "VNYMR,+006.380,+000.023,-001.953,+1.0640,-0.2531,+3.0614,+00.005,+00.344,-09.758,-0.001222,-0.000450,NaN",
            "VNYMR,+006.380,+000.023,-001.953,+1.0640,-0.2531,+3.0614,+00.005,+00.344,-09.758,-0.001222,-0.000450,",
            "VNYMR,+406.380,+000.023,-001.953,+1.0640,-0.2531,+3.0614,+00.005,+00.344,-09.758,-0.001222,-0.000450,0",
        ] {
            assert!(parse(&one(&sentence(body))).unwrap().is_err(), "{body}");
        }
        assert!(parse(&one("$VNRRG,8,+006.271,+000.031,-002.000*66\r\n")).is_none());
        assert!(parse(&one(&sentence("HEHDT,1.0,T"))).is_none());
    }

    #[test]
    fn a_sensor_near_gimbal_lock_is_invalid() {
        let y = Ymr {
            yaw_deg: 0.0,
            pitch_deg: 85.0,
            roll_deg: 0.0,
            mag_gauss: [0.0; 3],
            accel_m_s2: [0.0; 3],
            gyro_rad_s: [0.0; 3],
        };
        assert!(matches!(
            y.reading(0.0),
            Reading::Attitude { valid: false, .. }
        ));
    }
}
