//! Incremental decoder over a byte stream: bytes go in as they arrive, frames come out.
//!
//! Used on both ends of the line: the host decodes the driver's Replies, the emulated driver
//! decodes the host's commands. Garbage is skipped and counted, a frame-shaped run that fails
//! its checks comes out as an error (carrying expected and actual values) and is consumed;
//! nothing panics and the buffer never holds more than one partial frame after [`Decoder::next`]
//! has drained it.

use super::frame::{self, DecodeError, Frame, Parsed};

/// Counters of what the decoder has seen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DecoderStats {
    pub frames: u64,
    pub invalid_frames: u64,
    pub garbage_bytes: u64,
}

/// Streaming decoder of Sabertooth frames (every protocol and framing at once).
#[derive(Debug, Clone, Default)]
pub struct Decoder {
    buf: Vec<u8>,
    start: usize,
    stats: DecoderStats,
}

impl Decoder {
    pub fn new() -> Decoder {
        Decoder::default()
    }

    /// Append received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        if self.start > 0 && self.start == self.buf.len() {
            self.buf.clear();
            self.start = 0;
        } else if self.start > 4096 {
            self.buf.drain(..self.start);
            self.start = 0;
        }
        self.buf.extend_from_slice(bytes);
    }

    /// The next frame or bad frame; `None` when only an incomplete frame (or nothing) is left.
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> Option<Result<Frame, DecodeError>> {
        loop {
            let rest = self.buf.get(self.start..).unwrap_or(&[]);
            match frame::parse(rest) {
                Parsed::Incomplete => return None,
                Parsed::Garbage(n) => {
                    self.stats.garbage_bytes += n as u64;
                    self.start += n;
                }
                Parsed::Frame(f, n) => {
                    self.stats.frames += 1;
                    self.start += n;
                    return Some(Ok(f));
                }
                Parsed::Invalid(e, n) => {
                    self.stats.invalid_frames += 1;
                    self.start += n;
                    return Some(Err(e));
                }
            }
        }
    }

    /// Bytes held waiting for the rest of a frame.
    pub fn pending(&self) -> usize {
        self.buf.len() - self.start
    }

    /// Drop any partial frame (e.g. after the line was reopened).
    pub fn reset(&mut self) {
        self.buf.clear();
        self.start = 0;
    }

    pub fn stats(&self) -> DecoderStats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_split_at_every_byte_come_out_once() {
        let bytes = [240u8, 41, 0, 109, 77, 49, 6, 36, 130, 0, 64, 66];
        for split in 0..=bytes.len() {
            let mut d = Decoder::new();
            let mut frames = Vec::new();
            d.push(&bytes[..split]);
            while let Some(f) = d.next() {
                frames.push(f);
            }
            d.push(&bytes[split..]);
            while let Some(f) = d.next() {
                frames.push(f);
            }
            assert_eq!(frames.len(), 2, "split {split}");
            assert!(frames.iter().all(|f| f.is_ok()));
            assert_eq!(d.pending(), 0);
        }
    }

    #[test]
    fn pending_stays_bounded_under_garbage() {
        let mut d = Decoder::new();
        for i in 0..10_000u32 {
            d.push(&[(i % 256) as u8, 0x85]);
            while d.next().is_some() {}
            assert!(d.pending() <= frame::MAX_FRAME_LEN);
        }
        assert!(d.stats().garbage_bytes > 0);
    }
}
