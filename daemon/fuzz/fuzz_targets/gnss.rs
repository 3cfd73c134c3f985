//! Fuzz the GNSS stream decoder (NMEA `GGA`/`RMC` to world fixes): arbitrary bytes in arbitrary
//! chunks must never panic, never hold more than one sentence's bytes, decode the same whatever
//! the chunking, count every sentence once, and give only fixes with finite coordinates and a
//! finite, positive σ.
#![no_main]

use libfuzzer_sys::fuzz_target;
use scomber_daemon::ahrs::line::MAX_SENTENCE_LEN;
use scomber_daemon::gnss::{GnssDecoded, GnssDecoder, LocalFrame};

fn decoder() -> GnssDecoder {
    let frame = LocalFrame::new(48.1173, 11.5167).expect("a valid origin");
    GnssDecoder::new(frame, 4.0, 5.0, 5000.0)
}

fuzz_target!(|data: &[u8]| {
    // First byte picks the chunk size, so split points are fuzzed too.
    let Some((&chunk, bytes)) = data.split_first() else {
        return;
    };
    let chunk = usize::from(chunk % 32) + 1;
    let mut whole = Vec::new();
    let mut d = decoder();
    d.push(bytes, |x| whole.push(x));
    let mut chunked = Vec::new();
    let mut c = decoder();
    for part in bytes.chunks(chunk) {
        c.push(part, |x| chunked.push(x));
        assert!(c.pending() <= MAX_SENTENCE_LEN);
    }
    assert_eq!(format!("{whole:?}"), format!("{chunked:?}"));
    for x in &whole {
        if let GnssDecoded::Fix(f) = x {
            assert!(f.x_m.is_finite() && f.y_m.is_finite(), "{f:?}");
            assert!(f.sigma_m.is_finite() && f.sigma_m > 0.0, "{f:?}");
        }
    }
    let s = d.stats();
    assert_eq!(
        s.fixes + s.no_fix + s.hdop_too_high + s.void + s.status + s.unsupported + s.bad_fields,
        s.line.sentences
    );
    assert_eq!(s, c.stats());
});
