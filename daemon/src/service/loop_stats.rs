//! Control-loop timing statistics: how late each tick started after its reference — its
//! absolute deadline (`loop.wake = "grid"`), or the publication of the IMU sample that woke it
//! (`"imu_event"`; a tick without a sample: its deadline), as
//! [`crate::service::wake::EventSchedule`] says. The control thread logs which at start.
//!
//! A fixed ring of the last [`WINDOW`] lateness samples and the same samples kept sorted: each
//! tick moves the oldest sample out of the sorted copy and the new one in (two binary searches
//! and two shifts of at most the window, no allocation), so a summary — taken with every
//! published state — is three look-ups instead of two selections over a copy of the window.

/// Number of ticks the percentiles are taken over (10.24 s at 100 Hz).
pub const WINDOW: usize = 1024;

/// Lateness of control ticks, in nanoseconds after their reference (deadline or IMU sample).
#[derive(Debug, Clone)]
pub struct LoopStats {
    lateness_ns: [u32; WINDOW],
    /// `lateness_ns[..filled]`'s values, ascending.
    sorted_ns: [u32; WINDOW],
    next: usize,
    filled: usize,
    /// Ticks run since start.
    pub ticks: u64,
    /// Ticks that started more than one period late (a deadline, or a sample, was missed).
    pub overruns: u64,
    /// Largest lateness since start, ns.
    pub max_lateness_ns: u64,
}

/// Percentiles of the lateness over the window, ns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LatenessSummary {
    pub p50_ns: u32,
    pub p99_ns: u32,
    pub window_max_ns: u32,
}

impl Default for LoopStats {
    fn default() -> Self {
        LoopStats {
            lateness_ns: [0; WINDOW],
            sorted_ns: [0; WINDOW],
            next: 0,
            filled: 0,
            ticks: 0,
            overruns: 0,
            max_lateness_ns: 0,
        }
    }
}

impl LoopStats {
    /// Records one tick that started `lateness_ns` after its reference, for a loop of
    /// `period_ns`.
    pub fn record(&mut self, lateness_ns: u64, period_ns: u64) {
        let sample = lateness_ns.min(u32::MAX as u64) as u32;
        if self.filled == WINDOW {
            // The oldest sample leaves the sorted copy (any of its equal values will do).
            let oldest = self.lateness_ns[self.next];
            let sorted = &mut self.sorted_ns[..self.filled];
            let at = sorted.partition_point(|&v| v < oldest);
            sorted.copy_within(at + 1.., at);
            self.filled -= 1;
        }
        let sorted = &mut self.sorted_ns[..=self.filled];
        let at = sorted[..self.filled].partition_point(|&v| v <= sample);
        sorted.copy_within(at..self.filled, at + 1);
        sorted[at] = sample;
        self.filled += 1;
        self.lateness_ns[self.next] = sample;
        self.next = (self.next + 1) % WINDOW;
        self.ticks += 1;
        if lateness_ns > period_ns {
            self.overruns += 1;
        }
        self.max_lateness_ns = self.max_lateness_ns.max(lateness_ns);
    }

    /// p50, p99 and max over the window (zeros before the first tick).
    pub fn summary(&self) -> LatenessSummary {
        if self.filled == 0 {
            return LatenessSummary::default();
        }
        let sorted = &self.sorted_ns[..self.filled];
        let rank = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
        LatenessSummary {
            p50_ns: rank(0.5),
            p99_ns: rank(0.99),
            window_max_ns: sorted[sorted.len() - 1],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_of_a_known_distribution() {
        let mut s = LoopStats::default();
        assert_eq!(s.summary(), LatenessSummary::default());
        for i in 1..=100u64 {
            s.record(i * 1000, 10_000_000);
        }
        let sum = s.summary();
        assert_eq!(sum.p50_ns, 51_000); // rank round(99 * 0.5) = 50 -> the 51st value
        assert_eq!(sum.p99_ns, 99_000);
        assert_eq!(sum.window_max_ns, 100_000);
        assert_eq!(s.overruns, 0);
        s.record(20_000_000, 10_000_000);
        assert_eq!(s.overruns, 1);
        assert_eq!(s.max_lateness_ns, 20_000_000);
    }

    /// The summary by selection over the window's samples (nearest rank).
    fn selected(samples: &[u32]) -> LatenessSummary {
        let mut copy = samples.to_vec();
        copy.sort_unstable();
        let rank = |q: f64| copy[((copy.len() - 1) as f64 * q).round() as usize];
        LatenessSummary {
            p50_ns: rank(0.5),
            p99_ns: rank(0.99),
            window_max_ns: copy[copy.len() - 1],
        }
    }

    #[test]
    fn the_sorted_window_gives_the_percentiles_of_the_last_window_of_samples() {
        let mut s = LoopStats::default();
        let mut all = Vec::new();
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for i in 0..3 * WINDOW + 17 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            // Many repeats (a coarse clock) and a long tail, beyond u32 now and then.
            let v = match x % 10 {
                0 => x % 20_000_000,
                9 if i % 97 == 0 => u64::MAX,
                _ => (x % 50) * 1000,
            };
            s.record(v, 10_000_000);
            all.push(v.min(u64::from(u32::MAX)) as u32);
            if i % 61 == 0 || i + 1 == WINDOW {
                let window = &all[all.len().saturating_sub(WINDOW)..];
                assert_eq!(s.summary(), selected(window), "after {} samples", i + 1);
            }
        }
        let window = &all[all.len() - WINDOW..];
        assert_eq!(s.summary(), selected(window));
    }

    #[test]
    fn window_forgets_old_ticks() {
        let mut s = LoopStats::default();
        s.record(5_000_000, 10_000_000);
        for _ in 0..WINDOW {
            s.record(10, 10_000_000);
        }
        assert_eq!(s.summary().window_max_ns, 10);
        assert_eq!(s.max_lateness_ns, 5_000_000);
        assert_eq!(s.ticks, WINDOW as u64 + 1);
    }
}
