//! NMEA 0183 heading and rate-of-turn sentences of compass and gyro units (any talker: `HE`
//! gyro, `HC` magnetic compass, `GP`/`GN` satellite compass, ...).
//!
//! - `HDT` (heading, true; `$--HDT,x.x,T*hh`): through the `nmea` crate.
//! - `ROT` (rate of turn; `$--ROT,x.x,A*hh`, deg/min, negative when the bow turns to port,
//!   status `A` valid / `V` invalid): parsed here, the `nmea` crate (0.8) has no ROT.
//! - `HDG` (heading, deviation and variation; `$--HDG,x.x,x.x,a,x.x,a*hh`: magnetic sensor
//!   heading, deviation and variation in degrees with `E`/`W`; true heading = sensor +
//!   deviation + variation, east positive, an empty field counting as 0): parsed here, the
//!   `nmea` crate has no HDG either.

use super::frames::{bus_heading_rad, bus_yaw_rate_rad_s};
use super::line::Sentence;
use super::reading::{FieldError, Reading, number};

/// The sentence type (the last three letters of a five-letter NMEA address).
fn kind(s: &Sentence) -> Option<&str> {
    let a = s.address();
    (a.len() == 5 && a.is_ascii()).then(|| &a[2..])
}

/// Parses `HDT`, `HDG` or `ROT`; `None` for any other sentence. `heading_offset_deg` is added
/// to a heading (clockwise from north) before the frame conversion.
pub fn parse(s: &Sentence, heading_offset_deg: f64) -> Option<Result<Reading, FieldError>> {
    let heading = |deg: f64| Reading::Heading {
        heading_rad: bus_heading_rad(deg + heading_offset_deg),
        valid: (0.0..=360.0).contains(&deg),
    };
    match kind(s)? {
        "HDT" => Some(match nmea::parse_str(s.as_str()) {
            Ok(nmea::ParseResult::HDT(h)) => match h.heading {
                Some(deg) if deg.is_finite() => Ok(heading(f64::from(deg))),
                _ => Err(FieldError("HDT without a heading")),
            },
            _ => Err(FieldError("HDT fields do not parse")),
        }),
        "HDG" => Some(parse_hdg(s).map(heading)),
        "ROT" => Some(parse_rot(s)),
        _ => None,
    }
}

fn parse_rot(s: &Sentence) -> Result<Reading, FieldError> {
    let mut f = s.fields();
    let rate_deg_min = number(f.next().unwrap_or("")).ok_or(FieldError("ROT rate not a number"))?;
    let valid = match f.next() {
        Some("A") => true,
        Some("V") => false,
        _ => return Err(FieldError("ROT status is not A or V")),
    };
    Ok(Reading::TurnRate {
        yaw_rate_rad_s: bus_yaw_rate_rad_s((rate_deg_min / 60.0).to_radians()),
        valid,
    })
}

/// True heading, deg clockwise from north.
fn parse_hdg(s: &Sentence) -> Result<f64, FieldError> {
    let f: Vec<&str> = s.fields().collect();
    if f.len() != 5 {
        return Err(FieldError("HDG needs 5 fields"));
    }
    let sensor = number(f[0]).ok_or(FieldError("HDG heading not a number"))?;
    let signed = |value: &str, dir: &str| -> Result<f64, FieldError> {
        match (value, dir) {
            ("", "") => Ok(0.0),
            (v, "E") => number(v).ok_or(FieldError("HDG correction not a number")),
            (v, "W") => number(v)
                .map(|x| -x)
                .ok_or(FieldError("HDG correction not a number")),
            _ => Err(FieldError("HDG correction direction is not E or W")),
        }
    };
    Ok(sensor + signed(f[1], f[2])? + signed(f[3], f[4])?)
}

/// An `HDT` sentence (CR LF ended, checksum computed) for the emulated sensor and tests.
pub fn encode_hdt(heading_true_deg: f64) -> String {
    super::line::sentence(&format!(
        "HEHDT,{:.1},T",
        heading_true_deg.rem_euclid(360.0)
    ))
}

/// A `ROT` sentence for the emulated sensor and tests: rate in deg/min, positive to starboard.
pub fn encode_rot(rate_deg_min: f64) -> String {
    super::line::sentence(&format!("HEROT,{rate_deg_min:.2},A"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ahrs::line::{LineFramer, sentence};
    use std::f64::consts::{FRAC_PI_2, PI};

    fn one(text: &str) -> Sentence {
        let mut f = LineFramer::new();
        let mut out = Vec::new();
        f.push(text.as_bytes(), |r| out.push(r));
        out.remove(0).unwrap()
    }

    fn read(text: &str) -> Reading {
        parse(&one(text), 0.0).unwrap().unwrap()
    }

    #[test]
    fn hdt_through_the_nmea_crate_converts_to_the_bus_heading() {
        // gpsd's example sentence, checksum as published.
        let Reading::Heading { heading_rad, valid } = read("$HEHDT,341.8,T*21\r\n") else {
            panic!()
        };
        assert!(valid);
        assert!((heading_rad - (FRAC_PI_2 - 341.8_f64.to_radians() + 2.0 * PI)).abs() < 1e-6);
        // Due east, any talker.
        let Reading::Heading { heading_rad, .. } = read(&sentence("GPHDT,90.0,T")) else {
            panic!()
        };
        assert!(heading_rad.abs() < 1e-9);
    }

    #[test]
    fn rot_in_degrees_per_minute_converts_to_a_counter_clockwise_rate() {
        // 600 deg/min to port = 10 deg/s counter-clockwise.
        let Reading::TurnRate {
            yaw_rate_rad_s,
            valid,
        } = read(&sentence("HEROT,-600.0,A"))
        else {
            panic!()
        };
        assert!(valid);
        assert!((yaw_rate_rad_s - 10.0_f64.to_radians()).abs() < 1e-12);
        let Reading::TurnRate {
            yaw_rate_rad_s,
            valid,
        } = read(&sentence("TIROT,35.6,V"))
        else {
            panic!()
        };
        assert!(!valid);
        assert!((yaw_rate_rad_s + (35.6_f64 / 60.0).to_radians()).abs() < 1e-12);
        assert_eq!(encode_rot(35.6), sentence("HEROT,35.60,A"));
    }

    #[test]
    fn hdg_applies_deviation_and_variation_east_positive() {
        // 100 magnetic, deviation 2 W, variation 10 E: 108 true.
        let Reading::Heading { heading_rad, .. } = read(&sentence("HCHDG,100.0,2.0,W,10.0,E"))
        else {
            panic!()
        };
        assert!((heading_rad - bus_heading_rad(108.0)).abs() < 1e-12);
        let Reading::Heading { heading_rad, .. } = read(&sentence("HCHDG,45.0,,,,")) else {
            panic!()
        };
        assert!((heading_rad - bus_heading_rad(45.0)).abs() < 1e-12);
    }

    #[test]
    fn bad_fields_are_errors_and_other_sentences_are_not_ours() {
        for body in [
            "HEHDT,,T",
            "HEHDT,abc,T",
            "HEHDT,10.0,M",
            "HEROT,,A",
            "HEROT,12.0,X",
            "HEROT,12.0",
            "HCHDG,100.0,2.0,N,10.0,E",
            "HCHDG,100.0",
        ] {
            assert!(
                parse(&one(&sentence(body)), 0.0).unwrap().is_err(),
                "{body}"
            );
        }
        assert!(parse(&one(&sentence("GPGSA,A,3")), 0.0).is_none());
        assert!(parse(&one(&sentence("VNYMR,1")), 0.0).is_none());
        // Out of the compass range: decoded but not vouched for.
        assert!(matches!(
            read(&sentence("HEHDT,400.0,T")),
            Reading::Heading { valid: false, .. }
        ));
    }

    #[test]
    fn encoded_hdt_decodes_to_the_same_heading() {
        let Reading::Heading { heading_rad, .. } = read(&encode_hdt(-12.3)) else {
            panic!()
        };
        assert!((heading_rad - bus_heading_rad(347.7)).abs() < 1e-6);
    }
}
