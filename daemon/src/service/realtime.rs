//! What the control thread does to keep its loop on time, each step best-effort and logged:
//!
//! - `mlockall(MCL_CURRENT | MCL_FUTURE)`: no page faults in the loop once warm;
//! - `SCHED_FIFO` at a configured priority (needs `CAP_SYS_NICE` or `LimitRTPRIO` under systemd);
//! - pinning to a configured CPU, away from the tokio threads that own the serial port.
//!
//! None of these is required for correctness: without them the loop runs under the normal
//! scheduler and its jitter is published on the bus, so an operator can see the difference.

use crate::params::{Allowed, Bound, Get, Param};

/// Real-time requests for the calling thread.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RealtimeConfig {
    /// SCHED_FIFO priority 1..=99; 0 keeps the normal scheduler.
    #[serde(default)]
    pub fifo_priority: i32,
    /// CPU index to pin the control thread to; absent = no pinning.
    #[serde(default)]
    pub cpu: Option<usize>,
    /// Lock all current and future memory.
    #[serde(default)]
    pub lock_memory: bool,
}

/// What was granted (for the log and the benchmark).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RealtimeOutcome {
    pub fifo: bool,
    pub pinned: bool,
    pub memory_locked: bool,
}

/// Every key of `[realtime]` (validation and the README's reference).
pub const PARAMS: &[Param<RealtimeConfig>] = &[
    Param {
        key: "fifo_priority",
        unit: "",
        allowed: &[Allowed::Int(Bound::Num(0.0), Bound::Num(99.0))],
        meaning: "SCHED_FIFO priority of the control thread, 0 = normal scheduler",
        get: Get::Num(|c| f64::from(c.fifo_priority)),
    },
    Param {
        key: "cpu",
        unit: "",
        // CPU_SET indexes a fixed set of CPU_SETSIZE bits and aborts past it.
        allowed: &[Allowed::Int(
            Bound::Num(0.0),
            Bound::Num((libc::CPU_SETSIZE - 1) as f64),
        )],
        meaning: "CPU to pin the control thread to (optional: absent = no pinning)",
        get: Get::OptNum(|c| c.cpu.map(|cpu| cpu as f64)),
    },
    Param {
        key: "lock_memory",
        unit: "",
        allowed: &[Allowed::Rule("`true` or `false`")],
        meaning: "`mlockall` at start",
        get: Get::Other,
    },
];

impl RealtimeConfig {
    /// Checks every value against [`PARAMS`].
    pub fn validate(&self) -> Result<(), String> {
        crate::params::check(PARAMS, self).map_err(|v| v.message("realtime."))
    }

    /// Applies the requests to the calling thread; failures are logged, never fatal.
    pub fn apply_to_current_thread(&self) -> RealtimeOutcome {
        let mut outcome = RealtimeOutcome::default();
        if self.lock_memory {
            // SAFETY: plain syscall with constant flags.
            let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
            outcome.memory_locked = rc == 0;
            if rc != 0 {
                tracing::warn!(
                    "mlockall refused ({}); the control loop may page-fault",
                    std::io::Error::last_os_error()
                );
            }
        }
        if let Some(cpu) = self.cpu {
            // SAFETY: cpu_set_t is plain data; CPU_SET bounds-checks against its size.
            let rc = unsafe {
                let mut set: libc::cpu_set_t = std::mem::zeroed();
                libc::CPU_SET(cpu, &mut set);
                libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
            };
            outcome.pinned = rc == 0;
            if rc != 0 {
                tracing::warn!(
                    "cannot pin the control thread to CPU {cpu}: {}",
                    std::io::Error::last_os_error()
                );
            }
        }
        if self.fifo_priority > 0 {
            let param = libc::sched_param {
                sched_priority: self.fifo_priority,
            };
            // SAFETY: valid sched_param for the calling thread.
            let rc = unsafe {
                libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param)
            };
            outcome.fifo = rc == 0;
            if rc != 0 {
                tracing::warn!(
                    "SCHED_FIFO priority {} refused ({}); running under the normal scheduler",
                    self.fifo_priority,
                    std::io::Error::from_raw_os_error(rc)
                );
            }
        }
        tracing::info!(
            fifo = outcome.fifo,
            pinned = outcome.pinned,
            memory_locked = outcome.memory_locked,
            "control thread real-time set-up"
        );
        outcome
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_range_priority_is_rejected_with_the_key() {
        let cfg = RealtimeConfig {
            fifo_priority: 120,
            cpu: None,
            lock_memory: false,
        };
        let err = cfg.validate().unwrap_err();
        assert!(
            err.contains("realtime.fifo_priority") && err.contains("120"),
            "{err}"
        );
    }

    #[test]
    fn nothing_requested_nothing_applied() {
        let cfg = RealtimeConfig {
            fifo_priority: 0,
            cpu: None,
            lock_memory: false,
        };
        assert_eq!(cfg.apply_to_current_thread(), RealtimeOutcome::default());
    }
}
