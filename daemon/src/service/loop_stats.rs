//! Control-loop timing statistics: how late each tick started after its reference — its
//! absolute deadline (`loop.wake = "grid"`), or the publication of the IMU sample that woke it
//! (`"imu_event"`; a tick without a sample: its deadline), as
//! [`crate::service::wake::EventSchedule`] says. The control thread logs which at start.
//!
//! A fixed ring of the last [`WINDOW`] lateness samples; percentiles are computed on a stack copy
//! with a selection (no allocation), so the statistics can be taken inside the real-time loop.

/// Number of ticks the percentiles are taken over (10.24 s at 100 Hz).
pub const WINDOW: usize = 1024;

/// Lateness of control ticks, in nanoseconds after their reference (deadline or IMU sample).
#[derive(Debug, Clone)]
pub struct LoopStats {
    lateness_ns: [u32; WINDOW],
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
        self.lateness_ns[self.next] = lateness_ns.min(u32::MAX as u64) as u32;
        self.next = (self.next + 1) % WINDOW;
        self.filled = (self.filled + 1).min(WINDOW);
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
        let mut copy = self.lateness_ns;
        let samples = &mut copy[..self.filled];
        let rank = |q: f64| ((samples.len() - 1) as f64 * q).round() as usize;
        let p50_index = rank(0.5);
        let p99_index = rank(0.99);
        let p50 = *samples.select_nth_unstable(p50_index).1;
        let p99 = *samples.select_nth_unstable(p99_index).1;
        let max = samples.iter().copied().max().unwrap_or(0);
        LatenessSummary {
            p50_ns: p50,
            p99_ns: p99,
            window_max_ns: max,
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
