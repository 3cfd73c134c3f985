//! Rate limit of the command log: an operator tool (or a misbehaving client) repeating the same
//! command many times a second must not flood the journal. The first of a run of identical
//! outcomes is logged; repeats within [`REPEAT_WINDOW_NS`] of the last logged one are counted,
//! and the count is said once the run ends (a different outcome, or the window passing).
//!
//! Plain state stepped with the monotonic time; no allocation, so it runs in the control tick.

/// How long identical command outcomes are suppressed after one was logged, ns.
pub const REPEAT_WINDOW_NS: u64 = 1_000_000_000;

/// What identifies "the same" log line: the command kind and its outcome (0 accepted, else
/// the reject reason), both as on the wire.
pub type OutcomeKey = (u32, u32);

/// Which command outcomes to log.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RepeatLimiter {
    last: Option<OutcomeKey>,
    logged_at_ns: u64,
    suppressed: u64,
}

/// The decision for one outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Admit {
    /// Log it; `suppressed_before` identical outcomes of the previous run were not logged.
    Log { suppressed_before: u64 },
    /// A repeat within the window: not logged, counted.
    Suppress,
}

impl RepeatLimiter {
    /// Decides whether the outcome `key` at `now_ns` is logged.
    pub fn admit(&mut self, key: OutcomeKey, now_ns: u64) -> Admit {
        if self.last == Some(key) && now_ns.saturating_sub(self.logged_at_ns) < REPEAT_WINDOW_NS {
            self.suppressed += 1;
            return Admit::Suppress;
        }
        let suppressed_before = core::mem::take(&mut self.suppressed);
        self.last = Some(key);
        self.logged_at_ns = now_ns;
        Admit::Log { suppressed_before }
    }

    /// Once the window of the last logged outcome passed: how many repeats it suppressed (say
    /// it now, once), `None` if there is nothing to say. Call every tick.
    pub fn expired(&mut self, now_ns: u64) -> Option<(OutcomeKey, u64)> {
        let key = self.last?;
        if self.suppressed == 0 || now_ns.saturating_sub(self.logged_at_ns) < REPEAT_WINDOW_NS {
            return None;
        }
        self.last = None;
        Some((key, core::mem::take(&mut self.suppressed)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn repeats_within_the_window_are_counted_and_said_once() {
        let mut l = RepeatLimiter::default();
        let stop = (6, 0);
        assert_eq!(
            l.admit(stop, 0),
            Admit::Log {
                suppressed_before: 0
            }
        );
        for k in 1..=50 {
            assert_eq!(l.admit(stop, k * 10 * MS), Admit::Suppress);
        }
        assert_eq!(l.expired(999 * MS), None, "the window has not passed");
        assert_eq!(l.expired(1000 * MS), Some((stop, 50)));
        assert_eq!(l.expired(2000 * MS), None, "said once");
        // After the window, the same command is logged again.
        assert_eq!(
            l.admit(stop, 2500 * MS),
            Admit::Log {
                suppressed_before: 0
            }
        );
    }

    #[test]
    fn a_different_outcome_is_logged_at_once_with_the_count_of_the_run_before() {
        let mut l = RepeatLimiter::default();
        let heading_ok = (2, 0);
        let heading_rejected = (2, 2);
        assert_eq!(
            l.admit(heading_ok, 0),
            Admit::Log {
                suppressed_before: 0
            }
        );
        assert_eq!(l.admit(heading_ok, MS), Admit::Suppress);
        assert_eq!(l.admit(heading_ok, 2 * MS), Admit::Suppress);
        assert_eq!(
            l.admit(heading_rejected, 3 * MS),
            Admit::Log {
                suppressed_before: 2
            }
        );
        assert_eq!(l.expired(10_000 * MS), None, "nothing suppressed since");
    }
}
