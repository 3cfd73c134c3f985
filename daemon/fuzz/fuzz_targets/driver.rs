//! Fuzz the emulated Sabertooth 2x32: arbitrary bytes at arbitrary times must never panic and
//! the output duty must stay in [-1, 1].
#![no_main]

use libfuzzer_sys::fuzz_target;
use scomber_daemon::sabertooth::{Channel, DriverConfig, EmulatedDriver};

fuzz_target!(|data: &[u8]| {
    let mut d = EmulatedDriver::new(DriverConfig::default());
    d.set_telemetry(24.0, [1.0, -1.0], [30.0, 30.0]);
    let mut now_s = 0.0;
    for c in data.chunks(7) {
        now_s += f64::from(c[0]) * 0.001;
        let _ = d.receive(&c[1..], now_s);
        d.tick(now_s);
        for ch in [Channel::One, Channel::Two] {
            let duty = d.duty(ch, now_s);
            assert!((-1.0..=1.0).contains(&duty), "duty {duty}");
        }
    }
});
