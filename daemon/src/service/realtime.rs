//! What the control thread does to keep its loop on time, each step best-effort and logged:
//!
//! - timer slack 1 ns (`prctl(PR_SET_TIMERSLACK)`, always): the kernel's default 50 µs slack
//!   lets it coalesce the loop's absolute-deadline wake-ups with other timers, late;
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

/// What was granted (for the log, `scomberd --check` and the benchmark).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RealtimeOutcome {
    /// Timer slack set to [`TIMER_SLACK_NS`].
    pub timer_slack: bool,
    pub fifo: bool,
    pub pinned: bool,
    pub memory_locked: bool,
    /// Why SCHED_FIFO was refused (an errno: `EPERM` without `CAP_SYS_NICE`/`RLIMIT_RTPRIO`).
    pub fifo_refused: Option<i32>,
    /// Why mlockall was refused (`EPERM`/`ENOMEM` beyond `RLIMIT_MEMLOCK`).
    pub lock_refused: Option<i32>,
}

/// The control thread's timer slack, ns (the smallest the kernel takes).
pub const TIMER_SLACK_NS: libc::c_ulong = 1;

impl RealtimeOutcome {
    /// One line for `--check` and the log: each request and what became of it.
    pub fn describe(&self, cfg: &RealtimeConfig) -> String {
        let err = |e: Option<i32>| {
            e.map_or_else(String::new, |e| {
                format!(" ({})", std::io::Error::from_raw_os_error(e))
            })
        };
        let fifo = if cfg.fifo_priority == 0 {
            "not requested (normal scheduler)".to_string()
        } else if self.fifo {
            format!("priority {} granted", cfg.fifo_priority)
        } else {
            format!(
                "priority {} REFUSED{}: the loop runs under the normal scheduler",
                cfg.fifo_priority,
                err(self.fifo_refused)
            )
        };
        let lock = if !cfg.lock_memory {
            "not requested".to_string()
        } else if self.memory_locked {
            "granted".to_string()
        } else {
            format!("REFUSED{}", err(self.lock_refused))
        };
        let pin = match cfg.cpu {
            None => "not requested".to_string(),
            Some(cpu) if self.pinned => format!("CPU {cpu}"),
            Some(cpu) => format!("CPU {cpu} REFUSED"),
        };
        format!(
            "timer slack {}; SCHED_FIFO {fifo}; mlockall {lock}; pinning {pin}",
            if self.timer_slack {
                format!("{TIMER_SLACK_NS} ns")
            } else {
                "REFUSED".to_string()
            }
        )
    }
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
        // SAFETY: prctl(PR_SET_TIMERSLACK) takes an integer argument and affects only the
        // calling thread.
        let rc = unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, TIMER_SLACK_NS, 0, 0, 0) };
        outcome.timer_slack = rc == 0;
        if rc != 0 {
            tracing::warn!(
                "timer slack {TIMER_SLACK_NS} ns refused ({}); wake-ups may be coalesced late",
                std::io::Error::last_os_error()
            );
        }
        if self.lock_memory {
            // SAFETY: plain syscall with constant flags.
            let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
            outcome.memory_locked = rc == 0;
            if rc != 0 {
                let e = std::io::Error::last_os_error();
                outcome.lock_refused = e.raw_os_error();
                tracing::warn!("mlockall refused ({e}); the control loop may page-fault");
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
                outcome.fifo_refused = Some(rc);
                tracing::warn!(
                    "SCHED_FIFO priority {} refused ({}; it needs CAP_SYS_NICE or RLIMIT_RTPRIO, \
                     LimitRTPRIO= under systemd); running under the normal scheduler",
                    self.fifo_priority,
                    std::io::Error::from_raw_os_error(rc)
                );
            }
        }
        tracing::info!(
            timer_slack = outcome.timer_slack,
            fifo = outcome.fifo,
            pinned = outcome.pinned,
            memory_locked = outcome.memory_locked,
            "control thread real-time set-up: {}",
            outcome.describe(self)
        );
        outcome
    }

    /// What [`Self::apply_to_current_thread`] would be granted, found out on a short-lived
    /// thread (for `scomberd --check`; mlockall is process-wide, so it is undone at once).
    pub fn probe(&self) -> RealtimeOutcome {
        let cfg = *self;
        let outcome = std::thread::spawn(move || {
            let outcome = cfg.apply_to_current_thread();
            if outcome.memory_locked {
                // SAFETY: plain syscall; undoes the probe's mlockall.
                unsafe { libc::munlockall() };
            }
            outcome
        })
        .join();
        outcome.unwrap_or_default()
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
        let outcome = cfg.apply_to_current_thread();
        assert_eq!(
            outcome,
            RealtimeOutcome {
                timer_slack: outcome.timer_slack,
                ..RealtimeOutcome::default()
            }
        );
        assert!(outcome.describe(&cfg).contains("SCHED_FIFO not requested"));
    }

    #[test]
    fn the_timer_slack_is_one_nanosecond_after_the_set_up() {
        let cfg = RealtimeConfig {
            fifo_priority: 0,
            cpu: None,
            lock_memory: false,
        };
        let slack = std::thread::spawn(move || {
            let outcome = cfg.apply_to_current_thread();
            // SAFETY: prctl(PR_GET_TIMERSLACK) only reads the calling thread's slack.
            (outcome.timer_slack, unsafe {
                libc::prctl(libc::PR_GET_TIMERSLACK, 0, 0, 0, 0)
            })
        })
        .join()
        .unwrap();
        assert_eq!(slack, (true, TIMER_SLACK_NS as i32));
    }

    #[test]
    fn a_refused_request_is_said_with_its_reason() {
        let cfg = RealtimeConfig {
            fifo_priority: 40,
            cpu: Some(1),
            lock_memory: true,
        };
        let outcome = RealtimeOutcome {
            timer_slack: true,
            fifo: false,
            pinned: true,
            memory_locked: false,
            fifo_refused: Some(libc::EPERM),
            lock_refused: Some(libc::ENOMEM),
        };
        let text = outcome.describe(&cfg);
        let eperm = std::io::Error::from_raw_os_error(libc::EPERM).to_string();
        assert!(
            text.contains("priority 40 REFUSED") && text.contains(&eperm),
            "{text}"
        );
        assert!(text.contains("mlockall REFUSED"), "{text}");
        assert!(
            text.contains("pinning CPU 1;") || text.ends_with("pinning CPU 1"),
            "{text}"
        );
        assert!(text.starts_with("timer slack 1 ns"), "{text}");
    }
}
