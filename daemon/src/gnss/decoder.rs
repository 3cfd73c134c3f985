//! The GNSS stream decoder: bytes in, world-frame fixes out. Sans-IO: the shell feeds it what
//! the port delivered; it never blocks, never panics, and counts everything it does not publish.
//!
//! A `GGA` position becomes a fix at [`LocalFrame::to_local`], with σ per axis
//! `uere_m × HDOP / √2` (HDOP scales the range error to the horizontal 2-D RMS error,
//! `σ_h = HDOP × UERE`, shared equally by the two axes). Not published, each counted: a `GGA`
//! without a fix, an HDOP above `max_hdop`, any position while the newest `RMC` says void, a
//! position farther than `max_range_m` from the origin (a wrong origin — the shipped one is a
//! placeholder — or beyond where the local plane holds, [`LocalFrame`]'s module doc).

use super::config::GnssConfig;
use super::local_frame::LocalFrame;
use super::nmea_fix::{GnssReading, parse};
use crate::ahrs::line::{LineError, LineFramer, LineStats};
use crate::ahrs::reading::FieldError;

/// A fix in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFix {
    pub x_m: f64,
    pub y_m: f64,
    /// 1σ per axis, m.
    pub sigma_m: f64,
}

/// What one sentence came to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GnssDecoded {
    Fix(LocalFix),
    /// `GGA` without a fix.
    NoFix,
    /// `GGA` with an HDOP above `max_hdop`.
    HdopTooHigh(f64),
    /// A `GGA` position withheld: the newest `RMC` says void.
    Void,
    /// A `GGA` position this far from the origin (m), beyond `max_range_m`.
    OutOfRange {
        distance_m: f64,
    },
    /// `RMC` status, valid or not.
    Status {
        valid: bool,
    },
    /// Dropped by the framer (checksum, truncated, too long, bad byte).
    Line(LineError),
    Fields(FieldError),
    /// Good checksum, another sentence (`GSV`, `VTG`, ...).
    Unsupported,
}

/// Counters since start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GnssStats {
    pub line: LineStats,
    pub fixes: u64,
    pub no_fix: u64,
    pub hdop_too_high: u64,
    pub void: u64,
    /// Positions beyond `max_range_m` from the origin.
    pub out_of_range: u64,
    /// `RMC` statuses read (valid or void).
    pub status: u64,
    pub bad_fields: u64,
    pub unsupported: u64,
}

#[derive(Debug, Clone)]
pub struct GnssDecoder {
    framer: LineFramer,
    frame: LocalFrame,
    uere_m: f64,
    max_hdop: f64,
    max_range_m: f64,
    /// The newest `RMC` said valid (or none was seen).
    receiver_valid: bool,
    stats: GnssStats,
}

impl GnssDecoder {
    pub fn new(frame: LocalFrame, uere_m: f64, max_hdop: f64, max_range_m: f64) -> GnssDecoder {
        GnssDecoder {
            framer: LineFramer::new(),
            frame,
            uere_m,
            max_hdop,
            max_range_m,
            receiver_valid: true,
            stats: GnssStats::default(),
        }
    }

    /// The decoder `[gnss]` describes (`None` if its origin makes no frame: validate first).
    pub fn from_config(cfg: &GnssConfig) -> Option<GnssDecoder> {
        Some(GnssDecoder::new(
            cfg.frame()?,
            cfg.uere_m,
            cfg.max_hdop,
            cfg.max_range_m,
        ))
    }

    /// Feeds received bytes; `out` gets what each sentence came to, in order.
    pub fn push(&mut self, bytes: &[u8], mut out: impl FnMut(GnssDecoded)) {
        for &b in bytes {
            if let Some(framed) = self.framer.push_byte(b) {
                let d = match framed {
                    Err(e) => GnssDecoded::Line(e),
                    Ok(s) => match parse(&s) {
                        Some(Ok(reading)) => self.reading(reading),
                        Some(Err(e)) => {
                            self.stats.bad_fields += 1;
                            GnssDecoded::Fields(e)
                        }
                        None => {
                            self.stats.unsupported += 1;
                            GnssDecoded::Unsupported
                        }
                    },
                };
                out(d);
            }
        }
    }

    fn reading(&mut self, r: GnssReading) -> GnssDecoded {
        match r {
            GnssReading::Status { valid } => {
                self.stats.status += 1;
                self.receiver_valid = valid;
                GnssDecoded::Status { valid }
            }
            GnssReading::NoFix => {
                self.stats.no_fix += 1;
                GnssDecoded::NoFix
            }
            GnssReading::Position { .. } if !self.receiver_valid => {
                self.stats.void += 1;
                GnssDecoded::Void
            }
            GnssReading::Position { hdop, .. } if hdop > self.max_hdop => {
                self.stats.hdop_too_high += 1;
                GnssDecoded::HdopTooHigh(hdop)
            }
            GnssReading::Position {
                lat_deg,
                lon_deg,
                hdop,
            } => {
                let (x_m, y_m) = self.frame.to_local(lat_deg, lon_deg);
                let distance_m = x_m.hypot(y_m);
                if distance_m.is_nan() || distance_m > self.max_range_m {
                    self.stats.out_of_range += 1;
                    return GnssDecoded::OutOfRange { distance_m };
                }
                self.stats.fixes += 1;
                GnssDecoded::Fix(LocalFix {
                    x_m,
                    y_m,
                    sigma_m: self.uere_m * hdop / std::f64::consts::SQRT_2,
                })
            }
        }
    }

    /// Drops a partial sentence and forgets the receiver's status (the port was reopened).
    pub fn reset(&mut self) {
        self.framer.reset();
        self.receiver_valid = true;
    }

    /// Bytes held of a sentence not yet ended.
    pub fn pending(&self) -> usize {
        self.framer.pending()
    }

    pub fn stats(&self) -> GnssStats {
        GnssStats {
            line: self.framer.stats(),
            ..self.stats
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ahrs::line::sentence;
    use crate::gnss::nmea_fix::encode_gga;

    fn decoder() -> GnssDecoder {
        GnssDecoder::new(LocalFrame::new(48.1173, 11.5167).unwrap(), 0.7, 5.0, 5000.0)
    }

    fn decode_all(d: &mut GnssDecoder, bytes: &[u8]) -> Vec<GnssDecoded> {
        let mut out = Vec::new();
        d.push(bytes, |x| out.push(x));
        out
    }

    #[test]
    fn a_stream_with_damage_gives_world_fixes_and_counts_the_rest() {
        let mut d = decoder();
        let frame = LocalFrame::new(48.1173, 11.5167).unwrap();
        let (lat, lon) = frame.to_geodetic(12.0, -7.5);
        let good = encode_gga(100.0, lat, lon, 1.4);
        let mut bytes = Vec::new();
        bytes.extend_from_slice(&good.as_bytes()[30..]); // joined mid-sentence
        bytes.extend_from_slice(good.as_bytes());
        bytes.extend_from_slice(sentence("GPGGA,123519,,,,,0,00,,,M,,M,,").as_bytes());
        bytes.extend_from_slice(encode_gga(101.0, lat, lon, 9.0).as_bytes());
        bytes.extend_from_slice(sentence("GPGSV,1,1,00").as_bytes());
        bytes.extend_from_slice(sentence("GPGGA,12,x").as_bytes());
        let mut flipped = good.clone().into_bytes();
        flipped[20] ^= 0x01; // one bit of a digit: the checksum no longer matches
        bytes.extend_from_slice(&flipped);
        bytes.extend_from_slice(&good.as_bytes()[..40]); // truncated: the line went quiet
        let out = decode_all(&mut d, &bytes);
        let GnssDecoded::Fix(f) = out[0] else {
            panic!("{out:?}")
        };
        // 4 decimals of a minute: 0.19 m of latitude, 0.12 m of longitude here.
        assert!(
            (f.x_m - 12.0).abs() < 0.1 && (f.y_m + 7.5).abs() < 0.1,
            "{f:?}"
        );
        // The HDOP goes through the crate's f32.
        assert!((f.sigma_m - 0.7 * 1.4 / 2f64.sqrt()).abs() < 1e-6);
        assert_eq!(out[1], GnssDecoded::NoFix);
        assert_eq!(out[2], GnssDecoded::HdopTooHigh(9.0));
        assert_eq!(out[3], GnssDecoded::Unsupported);
        assert!(matches!(out[4], GnssDecoded::Fields(_)));
        assert!(
            matches!(out[5], GnssDecoded::Line(LineError::Checksum { .. })),
            "{:?}",
            out[5]
        );
        assert_eq!(out.len(), 6);
        let s = d.stats();
        assert_eq!(
            (
                s.fixes,
                s.no_fix,
                s.hdop_too_high,
                s.unsupported,
                s.bad_fields
            ),
            (1, 1, 1, 1, 1)
        );
        assert_eq!(s.line.checksum_errors, 1);
        assert!(d.pending() > 0);
    }

    #[test]
    fn a_void_rmc_withholds_positions_until_a_valid_one() {
        let mut d = decoder();
        let gga = encode_gga(0.0, 48.1173, 11.5167, 1.0);
        let void = sentence("GPRMC,000000,V,,,,,,,010125,,,N");
        let valid = sentence("GPRMC,000000,A,4807.038,N,01131.000,E,0.0,0.0,010125,,,A");
        let out = decode_all(&mut d, format!("{void}{gga}{valid}{gga}").as_bytes());
        assert_eq!(out[0], GnssDecoded::Status { valid: false });
        assert_eq!(out[1], GnssDecoded::Void);
        assert_eq!(out[2], GnssDecoded::Status { valid: true });
        let GnssDecoded::Fix(f) = out[3] else {
            panic!("{out:?}")
        };
        assert!(f.x_m.abs() < 0.2 && f.y_m.abs() < 0.2, "{f:?}");
        assert_eq!(
            (d.stats().void, d.stats().fixes, d.stats().status),
            (1, 1, 2)
        );
    }

    #[test]
    fn positions_beyond_the_range_are_withheld_and_counted() {
        let mut d = decoder();
        let frame = LocalFrame::new(48.1173, 11.5167).unwrap();
        let (lat_in, lon_in) = frame.to_geodetic(3000.0, 3900.0); // 4.92 km
        let (lat_out, lon_out) = frame.to_geodetic(3000.0, 4100.0); // 5.08 km
        let text = format!(
            "{}{}",
            encode_gga(0.0, lat_in, lon_in, 1.0),
            encode_gga(1.0, lat_out, lon_out, 1.0)
        );
        let out = decode_all(&mut d, text.as_bytes());
        assert!(matches!(out[0], GnssDecoded::Fix(_)), "{out:?}");
        let GnssDecoded::OutOfRange { distance_m } = out[1] else {
            panic!("{out:?}")
        };
        assert!((distance_m - 5080.4).abs() < 1.0, "{distance_m}");
        assert_eq!((d.stats().fixes, d.stats().out_of_range), (1, 1));

        // The shipped placeholder origin (0, 0) against a fix in Kiel: every position refused.
        let mut wrong = GnssDecoder::new(LocalFrame::new(0.0, 0.0).unwrap(), 0.7, 5.0, 5000.0);
        let out = decode_all(
            &mut wrong,
            encode_gga(0.0, 54.3233, 10.1394, 1.0).as_bytes(),
        );
        let GnssDecoded::OutOfRange { distance_m } = out[0] else {
            panic!("{out:?}")
        };
        assert!(distance_m > 5.0e6, "{distance_m}");
    }

    #[test]
    fn every_byte_value_at_every_position_never_panics_and_stays_bounded() {
        let base = encode_gga(1.0, 48.1, 11.5, 1.0);
        let mut d = decoder();
        for pos in 0..base.len() {
            for b in 0..=255u8 {
                let mut bytes = base.clone().into_bytes();
                bytes[pos] = b;
                d.push(&bytes, |_| {});
                assert!(d.pending() <= crate::ahrs::line::MAX_SENTENCE_LEN);
            }
        }
        let mut out = Vec::new();
        d.push(b"\r\n", |_| {});
        d.push(base.as_bytes(), |x| out.push(x));
        assert!(matches!(out[..], [GnssDecoded::Fix(_)]), "{out:?}");
    }
}
