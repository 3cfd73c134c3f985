//! The AHRS stream decoder: bytes in, [`Reading`]s out, whichever supported protocol the
//! sensor speaks (VectorNav `$VNYMR`, NMEA `HDT`/`HDG`/`ROT`, mixed on one line if need be).
//! Sans-IO: the shell feeds it what the port delivered; it never blocks, never panics, and
//! counts everything it drops.

use super::line::{LineError, LineFramer, LineStats, Sentence};
use super::reading::{FieldError, Reading};
use super::{nmea0183, vectornav};

/// Counters beyond the framer's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DecoderStats {
    pub line: LineStats,
    pub readings: u64,
    /// Good checksum, a sentence this driver does not use (`$VNRRG` of another register, GSV, ...).
    pub unsupported: u64,
    /// Good checksum, fields that do not make a reading.
    pub bad_fields: u64,
}

/// What one sentence-shaped run came to.
#[derive(Debug, Clone, PartialEq)]
pub enum Decoded {
    Reading(Reading),
    /// Dropped by the framer (checksum, truncated, too long, bad byte).
    Line(LineError),
    Fields(FieldError),
    Unsupported,
}

#[derive(Debug, Clone, Default)]
pub struct AhrsDecoder {
    framer: LineFramer,
    heading_offset_deg: f64,
    readings: u64,
    unsupported: u64,
    bad_fields: u64,
}

impl AhrsDecoder {
    /// `heading_offset_deg` is added to every heading (clockwise from north) before the frame
    /// conversion: magnetic declination (east positive) plus the sensor's mounting yaw.
    pub fn new(heading_offset_deg: f64) -> AhrsDecoder {
        AhrsDecoder {
            framer: LineFramer::new(),
            heading_offset_deg,
            ..AhrsDecoder::default()
        }
    }

    /// Feeds received bytes; `out` gets what each sentence came to, in order.
    pub fn push(&mut self, bytes: &[u8], mut out: impl FnMut(Decoded)) {
        for &b in bytes {
            let Some(framed) = self.framer.push_byte(b) else {
                continue;
            };
            let d = match framed {
                Err(e) => Decoded::Line(e),
                Ok(s) => match decode(&s, self.heading_offset_deg) {
                    Some(Ok(reading)) => {
                        self.readings += 1;
                        Decoded::Reading(reading)
                    }
                    Some(Err(e)) => {
                        self.bad_fields += 1;
                        Decoded::Fields(e)
                    }
                    None => {
                        self.unsupported += 1;
                        Decoded::Unsupported
                    }
                },
            };
            out(d);
        }
    }

    /// Drops a partial sentence (the port was reopened).
    pub fn reset(&mut self) {
        self.framer.reset();
    }

    /// Bytes held of a sentence not yet ended.
    pub fn pending(&self) -> usize {
        self.framer.pending()
    }

    pub fn stats(&self) -> DecoderStats {
        DecoderStats {
            line: self.framer.stats(),
            readings: self.readings,
            unsupported: self.unsupported,
            bad_fields: self.bad_fields,
        }
    }
}

fn decode(s: &Sentence, heading_offset_deg: f64) -> Option<Result<Reading, FieldError>> {
    if let Some(r) = vectornav::parse(s) {
        return Some(r.map(|ymr| ymr.reading(heading_offset_deg)));
    }
    nmea0183::parse(s, heading_offset_deg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ahrs::line::sentence;

    fn decode_all(bytes: &[u8]) -> (Vec<Decoded>, DecoderStats) {
        let mut d = AhrsDecoder::new(0.0);
        let mut out = Vec::new();
        d.push(bytes, |x| out.push(x));
        (out, d.stats())
    }

    #[test]
    fn a_recorded_mixed_stream_with_damage_decodes_what_is_whole() {
        let vnymr = "$VNYMR,+006.380,+000.023,-001.953,+1.0640,-0.2531,+3.0614,+00.005,+00.344,\
                     -09.758,-0.001222,-0.000450,-0.001218*67\r\n";
        let mut bytes = Vec::new();
        bytes.extend_from_slice(&vnymr.as_bytes()[40..]); // joined mid-sentence
        bytes.extend_from_slice(vnymr.as_bytes());
        bytes.extend_from_slice(sentence("HEHDT,341.8,T").as_bytes());
        bytes.extend_from_slice(sentence("HEROT,-12.0,A").as_bytes());
        bytes.extend_from_slice(sentence("GPGSV,1,1,00").as_bytes());
        bytes.extend_from_slice(sentence("HEROT,abc,A").as_bytes());
        bytes.extend_from_slice(b"$HEHDT,341.8,T*20\r\n"); // one bit flipped in the checksum
        bytes.extend_from_slice(&vnymr.as_bytes()[..60]); // the line went quiet mid-sentence
        let (out, stats) = decode_all(&bytes);
        assert!(matches!(
            out[0],
            Decoded::Reading(Reading::Attitude { valid: true, .. })
        ));
        assert!(matches!(
            out[1],
            Decoded::Reading(Reading::Heading { valid: true, .. })
        ));
        assert!(matches!(
            out[2],
            Decoded::Reading(Reading::TurnRate { valid: true, .. })
        ));
        assert_eq!(out[3], Decoded::Unsupported);
        assert!(matches!(out[4], Decoded::Fields(_)));
        assert!(matches!(out[5], Decoded::Line(LineError::Checksum { .. })));
        assert_eq!(out.len(), 6);
        assert_eq!(stats.readings, 3);
        assert_eq!(stats.unsupported, 1);
        assert_eq!(stats.bad_fields, 1);
        assert_eq!(stats.line.checksum_errors, 1);
        assert_eq!(stats.line.garbage_bytes, (vnymr.len() - 40 - 2) as u64);
    }

    #[test]
    fn every_byte_value_at_every_position_never_panics_and_stays_bounded() {
        let base = sentence("HEHDT,123.4,T");
        let mut d = AhrsDecoder::new(0.0);
        for pos in 0..base.len() {
            for b in 0..=255u8 {
                let mut bytes = base.clone().into_bytes();
                bytes[pos] = b;
                d.push(&bytes, |_| {});
                assert!(d.pending() <= crate::ahrs::line::MAX_SENTENCE_LEN);
            }
        }
        // Still in step afterwards.
        let mut out = Vec::new();
        d.push(b"\r\n", |_| {});
        d.push(base.as_bytes(), |x| out.push(x));
        assert!(
            matches!(out[..], [Decoded::Reading(Reading::Heading { .. })]),
            "{out:?}"
        );
    }
}
