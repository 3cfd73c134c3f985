//! NMEA 0183 position sentences of a GNSS receiver (any talker: `GP`, `GN`, `GL`, ...), through
//! the `nmea` crate:
//!
//! - `GGA` (fix data; `$--GGA,hhmmss.ss,llll.ll,a,yyyyy.yy,a,q,nn,h.h,x.x,M,x.x,M,x.x,xxxx*hh`):
//!   latitude and longitude (degrees and decimal minutes, `N`/`S`, `E`/`W`), the fix quality
//!   `q` (0 none, 1 GPS, 2 DGPS, 3 PPS, 4 RTK fixed, 5 RTK float, 6 estimated (dead
//!   reckoning), 7 manual, 8 simulation) and the HDOP. A position: quality 1..=5 with a latitude,
//!   a longitude and an HDOP; anything else is no fix (an estimated, manual or simulated position
//!   is not a measurement).
//! - `RMC` (recommended minimum;
//!   `$--RMC,hhmmss.ss,A,llll.ll,a,yyyyy.yy,a,x.x,x.x,ddmmyy,x.x,a*hh`): only its status is
//!   used (`A` autonomous / `D` differential: valid, `V`: void). It carries no HDOP, and a
//!   receiver sending both would give the same epoch twice, so its position is not published;
//!   a void `RMC` withholds the `GGA` positions until a valid one ([`super::decoder`]).

use crate::ahrs::line::Sentence;
use crate::ahrs::reading::{FieldError, number};

/// What one GNSS sentence said.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GnssReading {
    /// `GGA` with a position fix: latitude and longitude, deg (north, east positive), and the
    /// horizontal dilution of precision.
    Position {
        lat_deg: f64,
        lon_deg: f64,
        hdop: f64,
    },
    /// `GGA` without a usable fix (quality 0, 6, 7, 8; no position or no HDOP).
    NoFix,
    /// `RMC`'s status: `true` valid (`A`, `D`), `false` void (`V`).
    Status { valid: bool },
}

/// The sentence type (the last three letters of a five-letter NMEA address).
fn kind(s: &Sentence) -> Option<&str> {
    let a = s.address();
    (a.len() == 5 && a.is_ascii()).then(|| &a[2..])
}

/// Parses `GGA` or `RMC`; `None` for any other sentence.
pub fn parse(s: &Sentence) -> Option<Result<GnssReading, FieldError>> {
    match kind(s)? {
        "GGA" => Some(match nmea::parse_str(s.as_str()) {
            Ok(nmea::ParseResult::GGA(g)) => gga(s, &g),
            _ => Err(FieldError("GGA fields do not parse")),
        }),
        "RMC" => Some(match nmea::parse_str(s.as_str()) {
            Ok(nmea::ParseResult::RMC(r)) => Ok(GnssReading::Status {
                valid: r.status_of_fix != nmea::sentences::rmc::RmcStatusOfFix::Invalid,
            }),
            _ => Err(FieldError("RMC fields do not parse")),
        }),
        _ => None,
    }
}

fn gga(s: &Sentence, g: &nmea::sentences::GgaData) -> Result<GnssReading, FieldError> {
    // The crate does not check the minutes (`ddmm.mmm`): at most 59.999...
    let minutes_ok = |field: Option<&str>| match field {
        None | Some("") => true,
        Some(f) => number(f).is_some_and(|v| v >= 0.0 && v % 100.0 < 60.0),
    };
    let mut fields = s.fields();
    let (lat_field, lon_field) = (fields.nth(1), fields.nth(1));
    if !(minutes_ok(lat_field) && minutes_ok(lon_field)) {
        return Err(FieldError("GGA minutes out of range"));
    }
    if !g.fix_type.is_some_and(|q| q.is_valid()) {
        return Ok(GnssReading::NoFix);
    }
    let (Some(lat_deg), Some(lon_deg), Some(hdop)) = (g.latitude, g.longitude, g.hdop) else {
        return Ok(GnssReading::NoFix);
    };
    let hdop = f64::from(hdop);
    if !(lat_deg.abs() <= 90.0 && lon_deg.abs() <= 180.0 && hdop.is_finite() && hdop > 0.0) {
        return Err(FieldError("GGA position or HDOP out of range"));
    }
    Ok(GnssReading::Position {
        lat_deg,
        lon_deg,
        hdop,
    })
}

/// Degrees and decimal minutes as NMEA writes them: `(ddmm.mmmm, N|S)` or `(dddmm.mmmm, E|W)`.
fn nmea_angle(deg: f64, digits: usize, pos: char, neg: char) -> (String, char) {
    let a = deg.abs();
    let whole = a.trunc();
    let minutes = (a - whole) * 60.0;
    (
        format!("{:0digits$}{:07.4}", whole as u32, minutes),
        if deg < 0.0 { neg } else { pos },
    )
}

/// A `GGA` sentence (CR LF ended, checksum computed) for the emulated receiver and tests:
/// quality 1 (GPS), 8 satellites, at `hdop`.
pub fn encode_gga(utc_s: f64, lat_deg: f64, lon_deg: f64, hdop: f64) -> String {
    let (lat, ns) = nmea_angle(lat_deg, 2, 'N', 'S');
    let (lon, ew) = nmea_angle(lon_deg, 3, 'E', 'W');
    let t = utc_s.rem_euclid(86_400.0);
    let (h, m, s) = ((t / 3600.0) as u32, ((t % 3600.0) / 60.0) as u32, t % 60.0);
    crate::ahrs::line::sentence(&format!(
        "GPGGA,{h:02}{m:02}{s:05.2},{lat},{ns},{lon},{ew},1,08,{hdop:.1},0.0,M,0.0,M,,"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ahrs::line::{LineFramer, sentence};

    fn one(text: &str) -> Sentence {
        let mut f = LineFramer::new();
        let mut out = Vec::new();
        f.push(text.as_bytes(), |r| out.push(r));
        out.remove(0).unwrap()
    }

    fn read(text: &str) -> GnssReading {
        parse(&one(text)).unwrap().unwrap()
    }

    #[test]
    fn gga_from_the_nmea_documentation_gives_the_position_and_hdop() {
        // The NMEA 0183 GGA example (gpsd's "NMEA Revealed", checksum as published):
        // 48 deg 07.038' N, 11 deg 31.000' E, GPS fix, 8 satellites, HDOP 0.9.
        let GnssReading::Position {
            lat_deg,
            lon_deg,
            hdop,
        } = read("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n")
        else {
            panic!()
        };
        assert!((lat_deg - (48.0 + 7.038 / 60.0)).abs() < 1e-9);
        assert!((lon_deg - (11.0 + 31.0 / 60.0)).abs() < 1e-9);
        assert!((hdop - 0.9).abs() < 1e-6);
        // South and west are negative; any talker.
        let GnssReading::Position {
            lat_deg, lon_deg, ..
        } = read(&sentence(
            "GNGGA,000000.00,3351.5000,S,15112.6000,W,2,10,1.2,10.0,M,0.0,M,,",
        ))
        else {
            panic!()
        };
        assert!((lat_deg + (33.0 + 51.5 / 60.0)).abs() < 1e-9);
        assert!((lon_deg + (151.0 + 12.6 / 60.0)).abs() < 1e-9);
    }

    #[test]
    fn gga_without_a_fix_is_no_fix() {
        for body in [
            // Quality 0: a receiver still searching (empty position).
            "GPGGA,123519,,,,,0,00,,,M,,M,,",
            // Quality 0 with a stale position.
            "GPGGA,123519,4807.038,N,01131.000,E,0,08,0.9,545.4,M,46.9,M,,",
            // Estimated (dead reckoning), manual and simulated: not measurements.
            "GPGGA,123519,4807.038,N,01131.000,E,6,08,0.9,545.4,M,46.9,M,,",
            "GPGGA,123519,4807.038,N,01131.000,E,7,08,0.9,545.4,M,46.9,M,,",
            "GPGGA,123519,4807.038,N,01131.000,E,8,08,0.9,545.4,M,46.9,M,,",
            // A fix without an HDOP cannot be given a sigma.
            "GPGGA,123519,4807.038,N,01131.000,E,1,08,,545.4,M,46.9,M,,",
        ] {
            assert_eq!(read(&sentence(body)), GnssReading::NoFix, "{body}");
        }
    }

    #[test]
    fn rmc_status_from_the_nmea_documentation() {
        // The NMEA 0183 RMC example (checksum as published): status A.
        assert_eq!(
            read("$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A\r\n"),
            GnssReading::Status { valid: true }
        );
        assert_eq!(
            read(&sentence("GPRMC,123519,V,,,,,,,230394,,,N")),
            GnssReading::Status { valid: false }
        );
        assert_eq!(
            read(&sentence(
                "GNRMC,123519,D,4807.038,N,01131.000,E,0.0,0.0,230394,,,D"
            )),
            GnssReading::Status { valid: true }
        );
    }

    #[test]
    fn bad_fields_are_errors_and_other_sentences_are_not_ours() {
        for body in [
            "GPGGA,123519,4807.038,X,01131.000,E,1,08,0.9,545.4,M,46.9,M,,",
            "GPGGA,123519,4807.038,N,01131.000,E,9,08,0.9,545.4,M,46.9,M,,",
            "GPGGA,123519,4807.038",
            "GPGGA,123519,4899.000,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,",
            "GPRMC,123519,X,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W",
        ] {
            assert!(parse(&one(&sentence(body))).unwrap().is_err(), "{body}");
        }
        assert!(parse(&one(&sentence("GPGSV,1,1,00"))).is_none());
        assert!(parse(&one(&sentence("HEHDT,10.0,T"))).is_none());
    }

    #[test]
    fn encoded_gga_decodes_to_the_same_position() {
        let text = encode_gga(45_296.5, -12.345678, 130.987654, 1.3);
        assert!(
            text.starts_with("$GPGGA,123456.50,1220.7407,S,13059.2592,E,1,08,1.3,"),
            "{text}"
        );
        let GnssReading::Position {
            lat_deg,
            lon_deg,
            hdop,
        } = read(&text)
        else {
            panic!()
        };
        // 4 decimals of a minute: 0.2 mm of latitude.
        assert!((lat_deg + 12.345678).abs() < 2e-6 / 60.0 * 60.0);
        assert!((lon_deg - 130.987654).abs() < 2e-6);
        assert!((hdop - 1.3).abs() < 1e-6);
    }
}
