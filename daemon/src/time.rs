//! The daemon's time base: `CLOCK_MONOTONIC` nanoseconds, the same clock every bus timestamp
//! uses, and [`Mono`], an instant on it that simulated time can drive as well.
//!
//! Only the shells read the clock ([`Mono::now`], [`monotonic_ns`]); the cores are handed
//! times (`Mono` for the serial link's state machine, `f64` seconds for the control core), so a
//! lockstep simulation drives them with its own clock and stays deterministic.

use std::ops::{Add, AddAssign, Sub};
use std::time::Duration;

/// Nanoseconds on `CLOCK_MONOTONIC` (shared by all processes on the machine, so bus stamps from
/// the plant, the daemon and the monitors are comparable).
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC is always available on Linux.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    if rc != 0 {
        return 0;
    }
    (ts.tv_sec as u64)
        .saturating_mul(1_000_000_000)
        .saturating_add(ts.tv_nsec as u64)
}

/// Sleeps until the absolute `CLOCK_MONOTONIC` time `deadline_ns` (no drift: periodic loops add
/// their period to the previous deadline, not to "now"). Restarts after signals.
pub fn sleep_until_ns(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is a valid timespec; a null remainder is allowed with TIMER_ABSTIME.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if rc != libc::EINTR {
            return;
        }
    }
}

/// An instant on a monotonic clock, ns: `CLOCK_MONOTONIC` in scomberd ([`Mono::now`]),
/// simulated time in the lockstep ([`Mono::from_ns`]). Arithmetic saturates instead of
/// wrapping or panicking.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Mono(u64);

impl Mono {
    /// The clock's origin.
    pub const ZERO: Mono = Mono(0);

    /// Now on `CLOCK_MONOTONIC`.
    pub fn now() -> Mono {
        Mono(monotonic_ns())
    }

    /// The instant `ns` nanoseconds after the clock's origin.
    pub const fn from_ns(ns: u64) -> Mono {
        Mono(ns)
    }

    /// Nanoseconds since the clock's origin.
    pub const fn as_ns(self) -> u64 {
        self.0
    }

    /// Seconds since the clock's origin.
    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 * 1e-9
    }

    /// `self - earlier`, or zero if `earlier` is later.
    pub fn saturating_duration_since(self, earlier: Mono) -> Duration {
        Duration::from_nanos(self.0.saturating_sub(earlier.0))
    }
}

fn duration_ns(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

impl Add<Duration> for Mono {
    type Output = Mono;
    fn add(self, d: Duration) -> Mono {
        Mono(self.0.saturating_add(duration_ns(d)))
    }
}

impl AddAssign<Duration> for Mono {
    fn add_assign(&mut self, d: Duration) {
        *self = *self + d;
    }
}

impl Sub<Duration> for Mono {
    type Output = Mono;
    fn sub(self, d: Duration) -> Mono {
        Mono(self.0.saturating_sub(duration_ns(d)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monotonic_clock_does_not_go_back_and_sleep_reaches_its_deadline() {
        let a = monotonic_ns();
        let deadline = a + 2_000_000;
        sleep_until_ns(deadline);
        let b = monotonic_ns();
        assert!(b >= deadline, "woke at {b} before deadline {deadline}");
        // A deadline in the past returns at once (no error, no hang).
        sleep_until_ns(a);
        assert!(monotonic_ns() >= b);
    }

    #[test]
    fn mono_arithmetic_saturates_and_orders() {
        let t = Mono::from_ns(1_000);
        assert_eq!((t + Duration::from_nanos(500)).as_ns(), 1_500);
        assert_eq!((t - Duration::from_secs(1)).as_ns(), 0);
        assert_eq!(
            (Mono::from_ns(u64::MAX) + Duration::from_secs(1)).as_ns(),
            u64::MAX
        );
        assert_eq!(
            t.saturating_duration_since(Mono::from_ns(400)),
            Duration::from_nanos(600)
        );
        assert_eq!(
            Mono::from_ns(400).saturating_duration_since(t),
            Duration::ZERO
        );
        assert!(Mono::from_ns(2) > Mono::from_ns(1));
        assert!((Mono::from_ns(1_500_000_000).as_secs_f64() - 1.5).abs() < 1e-12);
    }
}
