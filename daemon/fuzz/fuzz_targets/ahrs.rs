//! Fuzz the AHRS stream decoder (VectorNav `$VNYMR`, NMEA `HDT`/`HDG`/`ROT`): arbitrary bytes
//! in arbitrary chunks must never panic, never hold more than one sentence's bytes, decode the
//! same whatever the chunking, count every sentence once, and vouch (valid) only for finite
//! values with the heading in (−π, π].
#![no_main]

use libfuzzer_sys::fuzz_target;
use scomber_daemon::ahrs::line::MAX_SENTENCE_LEN;
use scomber_daemon::ahrs::{AhrsDecoder, Decoded, Reading};

fn vouched_values_are_sane(d: &Decoded) {
    let pi = std::f64::consts::PI;
    let heading_ok = |h: f64| h.is_finite() && h > -pi && h <= pi;
    match *d {
        Decoded::Reading(Reading::Attitude { heading_rad, yaw_rate_rad_s, valid: true }) => {
            assert!(heading_ok(heading_rad) && yaw_rate_rad_s.is_finite());
        }
        Decoded::Reading(Reading::Heading { heading_rad, valid: true }) => {
            assert!(heading_ok(heading_rad));
        }
        Decoded::Reading(Reading::TurnRate { yaw_rate_rad_s, valid: true }) => {
            assert!(yaw_rate_rad_s.is_finite());
        }
        _ => {}
    }
}

fuzz_target!(|data: &[u8]| {
    // First byte picks the chunk size, so split points are fuzzed too.
    let Some((&chunk, bytes)) = data.split_first() else {
        return;
    };
    let chunk = usize::from(chunk % 32) + 1;
    let mut whole = Vec::new();
    let mut d = AhrsDecoder::new(0.0);
    d.push(bytes, |x| whole.push(x));
    let mut chunked = Vec::new();
    let mut c = AhrsDecoder::new(0.0);
    for part in bytes.chunks(chunk) {
        c.push(part, |x| chunked.push(x));
        assert!(c.pending() <= MAX_SENTENCE_LEN);
    }
    // NaN never compares equal: compare the debug text.
    assert_eq!(format!("{whole:?}"), format!("{chunked:?}"));
    whole.iter().for_each(vouched_values_are_sane);
    let s = d.stats();
    assert_eq!(s.readings + s.unsupported + s.bad_fields, s.line.sentences);
    assert_eq!(s, c.stats());
});
