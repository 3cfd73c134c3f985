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
    scomber_daemon::signals::install_handler(
        &[libc::SIGTERM, libc::SIGINT, libc::SIGUSR1],
        on_signal,
    )
}

/// `true` once SIGTERM or SIGINT arrived.
pub fn stop_requested() -> bool {
    STOP_REQUESTED.load(Ordering::Acquire)
}

/// `true` once per SIGUSR1 (the flag is cleared by reading it).
pub fn take_cable_toggle() -> bool {
    CABLE_TOGGLE_REQUESTED.swap(false, Ordering::AcqRel)
}
