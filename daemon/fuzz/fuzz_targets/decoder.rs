//! Fuzz the Sabertooth stream decoder: arbitrary bytes in arbitrary chunks must never panic,
//! never leave more than one partial frame buffered, and every frame decoded must re-encode
//! to bytes that decode to the same frame.
#![no_main]

use libfuzzer_sys::fuzz_target;
use scomber_daemon::sabertooth::frame::{MAX_FRAME_LEN, Parsed, parse};
use scomber_daemon::sabertooth::Decoder;

fuzz_target!(|data: &[u8]| {
    // First byte picks the chunk size, so split points are fuzzed too.
    let Some((&chunk, bytes)) = data.split_first() else {
        return;
    };
    let chunk = usize::from(chunk % 16) + 1;
    let mut d = Decoder::new();
    for c in bytes.chunks(chunk) {
        d.push(c);
        while let Some(item) = d.next() {
            if let Ok(frame) = item {
                let encoded = frame.to_bytes().expect("a decoded frame re-encodes");
                assert_eq!(parse(&encoded), Parsed::Frame(frame, encoded.len()));
            }
        }
        assert!(d.pending() < MAX_FRAME_LEN);
    }
});
