//! Incremental framing of NMEA 0183-style ASCII sentences, `$<address>,<fields>*HH<CR><LF>`,
//! as both VectorNav's ASCII output (VN-100 User Manual UM001, serial ASCII protocol) and
//! NMEA 0183 use them: `HH` is the 8-bit XOR of every byte between `$` and `*`, in hex.
//!
//! Bytes go in as the port delivers them; whole, checksum-verified sentences come out. A `$`
//! always starts a new sentence (a sentence cut short by it is dropped and counted), bytes
//! outside a sentence are counted as garbage, a non-printable byte or a sentence longer than
//! [`MAX_SENTENCE_LEN`] drops it. Memory is bounded by that length; nothing panics.

/// Longest sentence kept, bytes from `$` to the checksum (NMEA allows 82 with CR LF; a VN-100
/// `$VNYMR` is about 120).
pub const MAX_SENTENCE_LEN: usize = 200;

/// A sentence whose checksum matched.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Sentence {
    /// `$` through the two checksum digits, without CR LF (printable ASCII only).
    text: String,
    /// Index of the `*`.
    star: usize,
}

impl Sentence {
    /// The whole sentence, `$...*HH`.
    pub fn as_str(&self) -> &str {
        &self.text
    }

    /// The address field: `VNYMR`, `HEHDT`, `GPGGA`, ...
    pub fn address(&self) -> &str {
        self.body().split(',').next().unwrap_or("")
    }

    /// The data fields after the address.
    pub fn fields(&self) -> impl Iterator<Item = &str> {
        self.body().split(',').skip(1)
    }

    /// Between `$` and `*`.
    fn body(&self) -> &str {
        self.text.get(1..self.star).unwrap_or("")
    }
}

/// Why a sentence-shaped run was dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineError {
    /// The checksum digits do not match the XOR of the body.
    Checksum { expected: u8, received: u8 },
    /// No `*HH` at the end (truncated, or a 16-bit CRC `*HHHH`, which is not supported).
    NoChecksum,
    /// Longer than [`MAX_SENTENCE_LEN`].
    TooLong,
    /// A byte that no sentence contains (control character or non-ASCII).
    BadByte(u8),
    /// A new `$` arrived before the line ended.
    Cut,
}

/// Counters of what the framer has seen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LineStats {
    pub sentences: u64,
    pub checksum_errors: u64,
    /// Every other dropped sentence: no checksum, too long, bad byte, cut short.
    pub malformed: u64,
    /// Bytes outside any sentence (CR and LF not counted).
    pub garbage_bytes: u64,
}

/// The streaming framer.
#[derive(Debug, Clone, Default)]
pub struct LineFramer {
    buf: Vec<u8>,
    /// The current run is being skipped (too long or a bad byte) up to the next `$` or line end.
    skipping: bool,
    stats: LineStats,
}

impl LineFramer {
    pub fn new() -> LineFramer {
        LineFramer {
            buf: Vec::with_capacity(MAX_SENTENCE_LEN),
            ..LineFramer::default()
        }
    }

    /// Feeds received bytes; `out` gets every sentence or dropped run, in order.
    pub fn push(&mut self, bytes: &[u8], mut out: impl FnMut(Result<Sentence, LineError>)) {
        for &b in bytes {
            if let Some(r) = self.push_byte(b) {
                out(r);
            }
        }
    }

    /// Feeds one byte; a sentence or a dropped run when this byte ended one.
    pub fn push_byte(&mut self, b: u8) -> Option<Result<Sentence, LineError>> {
        match b {
            b'$' => {
                let cut = !self.buf.is_empty();
                self.skipping = false;
                self.buf.clear();
                self.buf.push(b);
                cut.then(|| self.fail(LineError::Cut))
            }
            b'\r' | b'\n' => {
                self.skipping = false;
                if self.buf.is_empty() {
                    return None;
                }
                let r = self.finish();
                self.buf.clear();
                Some(r)
            }
            _ if self.skipping => {
                self.stats.garbage_bytes += 1;
                None
            }
            _ if self.buf.is_empty() => {
                self.stats.garbage_bytes += 1;
                None
            }
            0x20..=0x7e if self.buf.len() < MAX_SENTENCE_LEN => {
                self.buf.push(b);
                None
            }
            0x20..=0x7e => Some(self.drop_run(LineError::TooLong)),
            _ => Some(self.drop_run(LineError::BadByte(b))),
        }
    }

    /// Drops the current run and skips to the next `$` or line end.
    fn drop_run(&mut self, e: LineError) -> Result<Sentence, LineError> {
        self.stats.garbage_bytes += self.buf.len() as u64 + 1;
        self.buf.clear();
        self.skipping = true;
        self.fail(e)
    }

    fn fail(&mut self, e: LineError) -> Result<Sentence, LineError> {
        match e {
            LineError::Checksum { .. } => self.stats.checksum_errors += 1,
            _ => self.stats.malformed += 1,
        }
        Err(e)
    }

    fn finish(&mut self) -> Result<Sentence, LineError> {
        let n = self.buf.len();
        let star = match self.buf.iter().rposition(|&c| c == b'*') {
            Some(i) if i + 3 == n => i,
            _ => return self.fail(LineError::NoChecksum),
        };
        let received = match (hex_digit(self.buf[n - 2]), hex_digit(self.buf[n - 1])) {
            (Some(hi), Some(lo)) => hi << 4 | lo,
            _ => return self.fail(LineError::NoChecksum),
        };
        let expected = checksum(&self.buf[1..star]);
        if expected != received {
            return self.fail(LineError::Checksum { expected, received });
        }
        // Printable ASCII only (checked byte by byte on the way in): valid UTF-8.
        match String::from_utf8(self.buf.clone()) {
            Ok(text) => {
                self.stats.sentences += 1;
                Ok(Sentence { text, star })
            }
            Err(_) => self.fail(LineError::BadByte(0)),
        }
    }

    /// Drops a partial sentence (the port was reopened).
    pub fn reset(&mut self) {
        self.buf.clear();
        self.skipping = false;
    }

    /// Bytes held of a sentence not yet ended.
    pub fn pending(&self) -> usize {
        self.buf.len()
    }

    pub fn stats(&self) -> LineStats {
        self.stats
    }
}

/// XOR of `body` (the bytes between `$` and `*`).
pub fn checksum(body: &[u8]) -> u8 {
    body.iter().fold(0, |c, b| c ^ b)
}

/// `$<body>*HH\r\n` with the checksum computed (sentences for the emulated sensor and tests).
pub fn sentence(body: &str) -> String {
    format!("${body}*{:02X}\r\n", checksum(body.as_bytes()))
}

fn hex_digit(c: u8) -> Option<u8> {
    match c {
        b'0'..=b'9' => Some(c - b'0'),
        b'A'..=b'F' => Some(c - b'A' + 10),
        b'a'..=b'f' => Some(c - b'a' + 10),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(bytes: &[u8]) -> (Vec<Result<Sentence, LineError>>, LineFramer) {
        let mut f = LineFramer::new();
        let mut out = Vec::new();
        f.push(bytes, |r| out.push(r));
        (out, f)
    }

    #[test]
    fn a_known_sentence_passes_its_published_checksum() {
        // gpsd's NMEA reference example (also the nmea crate's): $HEHDT,341.8,T*21.
        let (out, f) = frame(b"$HEHDT,341.8,T*21\r\n");
        let s = out[0].as_ref().unwrap();
        assert_eq!(s.address(), "HEHDT");
        assert_eq!(s.fields().collect::<Vec<_>>(), ["341.8", "T"]);
        assert_eq!(f.stats().sentences, 1);
        assert_eq!(sentence("HEHDT,341.8,T"), "$HEHDT,341.8,T*21\r\n");
    }

    #[test]
    fn a_wrong_checksum_is_counted_and_the_next_sentence_still_parses() {
        let (out, f) = frame(b"$HEHDT,341.8,T*22\r\n$HEHDT,341.8,T*21\r\n");
        assert_eq!(
            out[0],
            Err(LineError::Checksum {
                expected: 0x21,
                received: 0x22
            })
        );
        assert!(out[1].is_ok());
        assert_eq!(f.stats().checksum_errors, 1);
        assert_eq!(f.stats().sentences, 1);
    }

    #[test]
    fn garbage_truncation_and_bad_bytes_resynchronise_on_the_next_dollar() {
        let good = sentence("HEHDT,10.0,T");
        let mut bytes = b"noise\x00\xff".to_vec();
        bytes.extend_from_slice(b"$HEHDT,12"); // cut short by the next '$'
        bytes.extend_from_slice(good.as_bytes());
        bytes.extend_from_slice(b"$HEHDT,1\x072.0,T*00\r\n"); // control byte inside
        bytes.extend_from_slice(b"$HEHDT,12.0,T\r\n"); // no checksum
        bytes.extend_from_slice(good.as_bytes());
        let (out, f) = frame(&bytes);
        let kinds: Vec<_> = out
            .iter()
            .map(|r| r.as_ref().map(|s| s.address()))
            .collect();
        assert_eq!(
            kinds,
            [
                Err(&LineError::Cut),
                Ok("HEHDT"),
                Err(&LineError::BadByte(0x07)),
                Err(&LineError::NoChecksum),
                Ok("HEHDT"),
            ]
        );
        let s = f.stats();
        assert_eq!((s.sentences, s.malformed, s.checksum_errors), (2, 3, 0));
        assert!(s.garbage_bytes >= 7);
    }

    #[test]
    fn an_endless_line_is_dropped_and_memory_stays_bounded() {
        let mut bytes = b"$".to_vec();
        bytes.extend(std::iter::repeat_n(b'A', 10_000));
        let (out, f) = frame(&bytes);
        assert_eq!(out, [Err(LineError::TooLong)]);
        assert_eq!(f.pending(), 0);
        let (out, _) = frame(&[bytes.as_slice(), sentence("HEHDT,1.0,T").as_bytes()].concat());
        assert!(out[1].is_ok(), "{out:?}");
    }

    #[test]
    fn sentences_split_at_every_byte_boundary_come_out_whole() {
        let text = sentence("HEROT,-12.5,A");
        for cut in 0..text.len() {
            let mut f = LineFramer::new();
            let mut out = Vec::new();
            f.push(&text.as_bytes()[..cut], |r| out.push(r));
            f.push(&text.as_bytes()[cut..], |r| out.push(r));
            assert_eq!(out.len(), 1, "cut at {cut}");
            assert_eq!(out[0].as_ref().unwrap().as_str(), text.trim_end());
        }
    }

    #[test]
    fn lower_case_checksum_digits_and_bare_line_feeds_are_accepted() {
        // The VN-100 manual's read-register example for register 8 (UM001).
        let (out, _) = frame(b"$VNRRG,8,+006.271,+000.031,-002.000*66\n");
        assert!(out[0].is_ok(), "{out:?}");
        let (out, _) = frame(b"$VNYPR,+006.271,+000.031,-002.000*6e\r\n");
        assert!(out[0].is_ok(), "{out:?}");
    }
}
