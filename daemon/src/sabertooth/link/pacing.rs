//! Pacing, sans-IO: the host writes no faster than the line carries.
//!
//! A serial port accepts bytes into kernel buffers far faster than the line sends them; a host
//! that writes whenever it has something builds a backlog there that no "latest wins" can
//! replace, and a command (stop included) then reaches the driver seconds late. So the shell
//! models the line: every byte written occupies it for `10 / baud` s (8N1), and a frame is
//! written only while what is still on its way is at most [`MAX_BACKLOG_BYTES`]. Frames not yet
//! written stay in [`super::LinkCore`]'s queue, where a newer motor command replaces an older one.

use std::time::Duration;

use crate::time::Mono;

use super::budget::BITS_PER_BYTE;
use crate::sabertooth::frame::MAX_FRAME_LEN;

/// Bytes that may be written ahead of the line: two of the longest frames.
pub const MAX_BACKLOG_BYTES: f64 = 2.0 * MAX_FRAME_LEN as f64;

/// A model of the line's transmitter.
#[derive(Debug, Clone, Copy)]
pub struct LineClock {
    bytes_per_s: f64,
    /// When the line will have sent everything written so far.
    busy_until: Option<Mono>,
}

impl LineClock {
    pub fn new(baud: u32) -> LineClock {
        LineClock {
            bytes_per_s: f64::from(baud.max(1)) / BITS_PER_BYTE,
            busy_until: None,
        }
    }

    /// Bytes written but, by the line's rate, not yet sent at `now`.
    pub fn backlog_bytes(&self, now: Mono) -> f64 {
        self.busy_until.map_or(0.0, |t| {
            t.saturating_duration_since(now).as_secs_f64() * self.bytes_per_s
        })
    }

    /// Whether a frame may be written at `now`.
    pub fn may_write(&self, now: Mono) -> bool {
        self.backlog_bytes(now) <= MAX_BACKLOG_BYTES
    }

    /// When a frame may be written next (`now` if it may already).
    pub fn next_write(&self, now: Mono) -> Mono {
        let excess = self.backlog_bytes(now) - MAX_BACKLOG_BYTES;
        if excess <= 0.0 {
            now
        } else {
            now + Duration::from_secs_f64(excess / self.bytes_per_s)
        }
    }

    /// `n` bytes were written at `now`.
    pub fn wrote(&mut self, n: usize, now: Mono) {
        let start = self.busy_until.map_or(now, |t| t.max(now));
        self.busy_until = Some(start + Duration::from_secs_f64(n as f64 / self.bytes_per_s));
    }

    /// The port's output was dropped or the port reopened: nothing is on its way.
    pub fn reset(&mut self) {
        self.busy_until = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_are_held_back_to_the_line_rate() {
        let t0 = Mono::now();
        let mut line = LineClock::new(9600); // 960 bytes/s
        let mut written = 0usize;
        let mut t = t0;
        // Offer a 9-byte frame every millisecond for one second (9 kB/s offered).
        for _ in 0..1000 {
            if line.may_write(t) {
                line.wrote(9, t);
                written += 9;
            }
            t += Duration::from_millis(1);
        }
        // About what the line carries in a second, plus the allowed backlog.
        assert!(written <= 960 + 2 * 10 + 9, "{written}");
        assert!(written >= 900, "{written}");
        assert!(line.backlog_bytes(t) <= MAX_BACKLOG_BYTES + 9.0);
    }

    #[test]
    fn next_write_is_when_the_backlog_has_drained() {
        let t0 = Mono::now();
        let mut line = LineClock::new(9600);
        line.wrote(96, t0); // 100 ms of line time
        assert!(!line.may_write(t0));
        let next = line.next_write(t0);
        assert!(line.may_write(next));
        // 96 - 20 bytes at 960 bytes/s.
        let expect = Duration::from_secs_f64(76.0 / 960.0);
        assert!(next.saturating_duration_since(t0).as_secs_f64() - expect.as_secs_f64() < 1e-6);
        line.reset();
        assert!(line.may_write(t0));
    }
}
