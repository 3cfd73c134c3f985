//! Signals of the HIL loop. The handler only sets a flag (async-signal-safe); the loop polls
//! the flags every tick.
//!
//! - SIGTERM, SIGINT: shut down cleanly.
//! - SIGUSR1: pull or plug the emulated serial cable — drop the pty (its symlink vanishes, as a
//!   USB adapter unplugged) or create a new one at the same path. Physics, IMU and counters go
//!   on, so a test can watch the daemon's link alone go down and come back.

use std::sync::atomic::{AtomicBool, Ordering};

static STOP_REQUESTED: AtomicBool = AtomicBool::new(false);
static CABLE_TOGGLE_REQUESTED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(signal: libc::c_int) {
    if signal == libc::SIGUSR1 {
        CABLE_TOGGLE_REQUESTED.store(true, Ordering::Release);
    } else {
        STOP_REQUESTED.store(true, Ordering::Release);
    }
}

/// Installs the handler for SIGTERM, SIGINT and SIGUSR1.
pub fn install() -> std::io::Result<()> {
    for signal in [libc::SIGTERM, libc::SIGINT, libc::SIGUSR1] {
        // SAFETY: a zeroed sigaction with a plain handler that only stores an atomic; the
        // handler is an `extern "C" fn(c_int)` as SA_SIGINFO is not set.
        let rc = unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            action.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(signal, &action, std::ptr::null_mut())
        };
        if rc != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

/// `true` once SIGTERM or SIGINT arrived.
pub fn stop_requested() -> bool {
    STOP_REQUESTED.load(Ordering::Acquire)
}

/// `true` once per SIGUSR1 (the flag is cleared by reading it).
pub fn take_cable_toggle() -> bool {
    CABLE_TOGGLE_REQUESTED.swap(false, Ordering::AcqRel)
}
