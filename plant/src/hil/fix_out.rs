//! Where `scomber-plant hil` sends its emulated position fixes (`[plant.position_fix]`, when
//! enabled): [`PositionFix`]es (source `simulated`) on `<prefix>/position_fix`, the topic a
//! GNSS receiver's `scomber-gnss` or a pool's tracker publishes on at the vehicle. Each is
//! stamped with the `CLOCK_MONOTONIC` time its position was measured (the plant clock's origin
//! plus the fix's plant time), not the time it was sent: the configured latency stays visible
//! to the daemon, as a real source's would.

use scomber_daemon::bus::{BusError, FixPublisherBus, FixSource, Ipc, PositionFix};

use crate::physics::fix_source::EmulatedFix;

pub struct FixOut {
    bus: FixPublisherBus<Ipc>,
    /// `CLOCK_MONOTONIC` of plant time 0, ns.
    start_ns: u64,
}

impl FixOut {
    /// The publisher under `prefix`; plant time 0 is `start_ns`.
    pub fn open(prefix: &str, start_ns: u64) -> Result<FixOut, BusError> {
        Ok(FixOut {
            bus: FixPublisherBus::open(prefix, "scomber-plant-fix")?,
            start_ns,
        })
    }

    /// Publishes `fix`.
    pub fn send(&mut self, fix: &EmulatedFix) -> Result<(), BusError> {
        let stamp_ns = self.start_ns + (fix.stamp_s.max(0.0) * 1e9).round() as u64;
        self.bus
            .publish(&PositionFix::new(
                stamp_ns,
                fix.x_m,
                fix.y_m,
                fix.sigma_m,
                FixSource::Simulated,
            ))
            .map(|_| ())
    }

    /// Fixes published so far.
    pub fn sent(&self) -> u64 {
        self.bus.published()
    }
}
