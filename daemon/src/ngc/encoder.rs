//! Motor encoder decoding: raw counter values -> crank angle and crank frequency.
//!
//! The fin motor carries a 64 counts/rev quadrature encoder before a gearbox of ratio N
//! (paper §3.3), so one crank revolution (one fin beat, paper §2.2) is `64 N` counts. The
//! Linux counter interface reports a raw count that wraps at a configured modulus; the
//! difference between two readings is unwrapped to the shortest signed step. A read error
//! or a count that stays still while the motor is driven is reported so the core can stop
//! that motor.

use super::config::EncoderConfig;
use super::table::wrap_2pi;
use std::f64::consts::TAU;

/// One reading of a counter file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EncoderReading {
    /// Raw counter value.
    Count(i64),
    /// The counter could not be read.
    ReadError,
}

/// Decoded state of one encoder channel.
#[derive(Debug, Clone)]
pub struct Encoder {
    cfg: EncoderConfig,
    /// Counts per crank revolution (`counts_per_rev * gear_ratio`).
    counts_per_crank: f64,
    /// Last good raw reading.
    last_raw: Option<i64>,
    /// The previous reading was an error: the next good one moves the position but sets no
    /// speed (the time since the last good reading is unknown).
    resync: bool,
    /// Unwrapped position since start, counts.
    position_counts: i64,
    speed_hz: f64,
    still_driven_s: f64,
    frozen: bool,
    read_error: bool,
}

impl Encoder {
    pub fn new(cfg: &EncoderConfig) -> Encoder {
        Encoder {
            cfg: cfg.clone(),
            counts_per_crank: f64::from(cfg.counts_per_rev) * cfg.gear_ratio,
            last_raw: None,
            resync: false,
            position_counts: 0,
            speed_hz: 0.0,
            still_driven_s: 0.0,
            frozen: false,
            read_error: false,
        }
    }

    /// Shortest signed difference `raw - last`, counts, honouring the counter modulus.
    fn delta(&self, raw: i64, last: i64) -> i64 {
        let m = self.cfg.counter_modulus;
        let d = raw.wrapping_sub(last);
        if m <= 0 {
            return d;
        }
        let mut d = d.rem_euclid(m);
        if d > m / 2 {
            d -= m;
        }
        d
    }

    /// Take one reading. `applied_duty` is the duty the motor was driven with since the last
    /// reading (for frozen detection); `dt_s > 0`.
    pub fn update(&mut self, reading: EncoderReading, applied_duty: f64, dt_s: f64) {
        match reading {
            EncoderReading::ReadError => {
                self.read_error = true;
                // The hardware counter keeps counting; the next good reading resyncs.
                self.resync = true;
                self.speed_hz = 0.0;
                self.still_driven_s = 0.0;
            }
            EncoderReading::Count(raw) => {
                self.read_error = false;
                let d = match self.last_raw {
                    Some(last) => self.delta(raw, last),
                    None => {
                        // First reading: the raw value is the absolute position (the
                        // counter is zeroed with the crank at its reference mark).
                        self.position_counts = raw;
                        self.last_raw = Some(raw);
                        return;
                    }
                };
                self.last_raw = Some(raw);
                self.position_counts = self.position_counts.wrapping_add(d);
                if self.resync {
                    self.resync = false;
                    self.still_driven_s = 0.0;
                    return;
                }
                let raw_hz = d as f64 / self.counts_per_crank / dt_s;
                let tau = self.cfg.speed_filter_s;
                let alpha = if tau > 0.0 { dt_s / (tau + dt_s) } else { 1.0 };
                self.speed_hz += alpha * (raw_hz - self.speed_hz);
                if d == 0 && applied_duty.abs() > self.cfg.frozen_duty {
                    self.still_driven_s += dt_s;
                    if self.still_driven_s >= self.cfg.frozen_s {
                        self.frozen = true;
                    }
                } else {
                    self.still_driven_s = 0.0;
                }
            }
        }
    }

    /// Crank angle in [0, 2 pi), rad; 0 at counter zero.
    pub fn crank_rad(&self) -> f64 {
        let c = (self.position_counts as f64).rem_euclid(self.counts_per_crank);
        wrap_2pi(c / self.counts_per_crank * TAU)
    }

    /// Filtered crank frequency, Hz (signed: positive = motor forward).
    pub fn speed_hz(&self) -> f64 {
        self.speed_hz
    }

    /// True once the motor was driven with no count change for `frozen_s`. Latched until
    /// [`Encoder::clear_frozen`].
    pub fn frozen(&self) -> bool {
        self.frozen
    }

    /// True while the last reading was an error.
    pub fn read_error(&self) -> bool {
        self.read_error
    }

    /// True when angle and speed are usable (a good reading has been taken, no error).
    pub fn valid(&self) -> bool {
        !self.read_error && self.last_raw.is_some()
    }

    pub fn clear_frozen(&mut self) {
        self.frozen = false;
        self.still_driven_s = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(modulus: i64) -> EncoderConfig {
        EncoderConfig {
            counts_per_rev: 64,
            gear_ratio: 10.0,
            counter_modulus: modulus,
            speed_filter_s: 0.0,
            frozen_duty: 0.1,
            frozen_s: 0.2,
        }
    }

    #[test]
    fn counts_to_angle_and_speed() {
        let mut e = Encoder::new(&cfg(0));
        e.update(EncoderReading::Count(0), 0.0, 0.01);
        // 640 counts per crank revolution; 160 counts in 0.1 s = 2.5 Hz, quarter turn.
        e.update(EncoderReading::Count(160), 0.5, 0.1);
        assert!((e.speed_hz() - 2.5).abs() < 1e-9);
        assert!((e.crank_rad() - TAU / 4.0).abs() < 1e-9);
        e.update(EncoderReading::Count(-160), 0.5, 0.1);
        assert!((e.speed_hz() + 5.0).abs() < 1e-9);
        assert!((e.crank_rad() - 0.75 * TAU).abs() < 1e-9);
    }

    #[test]
    fn wrap_around_at_modulus_is_a_small_step() {
        let m = 4096;
        let mut e = Encoder::new(&cfg(m));
        e.update(EncoderReading::Count(m - 10), 0.0, 0.01);
        e.update(EncoderReading::Count(20), 0.5, 0.01);
        // +30 counts, not -4066.
        assert!((e.speed_hz() - 30.0 / 640.0 / 0.01).abs() < 1e-9);
        e.update(EncoderReading::Count(m - 5), 0.5, 0.01);
        assert!((e.speed_hz() + 25.0 / 640.0 / 0.01).abs() < 1e-9);
    }

    #[test]
    fn frozen_only_when_driven_and_latched() {
        let mut e = Encoder::new(&cfg(0));
        e.update(EncoderReading::Count(5), 0.0, 0.01);
        for _ in 0..100 {
            e.update(EncoderReading::Count(5), 0.05, 0.01); // below frozen_duty
        }
        assert!(!e.frozen());
        for _ in 0..19 {
            e.update(EncoderReading::Count(5), -0.5, 0.01);
        }
        assert!(!e.frozen());
        for _ in 0..2 {
            e.update(EncoderReading::Count(5), -0.5, 0.01);
        }
        assert!(e.frozen());
        e.update(EncoderReading::Count(50), 0.5, 0.01);
        assert!(e.frozen(), "latched");
        e.clear_frozen();
        assert!(!e.frozen());
    }

    #[test]
    fn read_error_invalidates_then_recovers_without_a_jump() {
        let mut e = Encoder::new(&cfg(0));
        e.update(EncoderReading::Count(0), 0.0, 0.01);
        e.update(EncoderReading::Count(64), 0.3, 0.01);
        e.update(EncoderReading::ReadError, 0.3, 0.01);
        assert!(e.read_error() && !e.valid());
        assert_eq!(e.speed_hz(), 0.0);
        // The counter kept counting during the error: 64 -> 224 is +160 counts.
        e.update(EncoderReading::Count(224), 0.3, 0.01);
        assert!(e.valid());
        assert_eq!(
            e.speed_hz(),
            0.0,
            "first reading after an error sets no speed"
        );
        assert!((e.crank_rad() - 224.0 / 640.0 * TAU).abs() < 1e-9);
        e.update(EncoderReading::Count(288), 0.3, 0.01);
        assert!((e.speed_hz() - 10.0).abs() < 1e-9);
    }
}
