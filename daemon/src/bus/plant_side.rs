//! The sensor publishers' side of the bus: IMU samples (the AHRS driver on the vehicle, the
//! simulated plant in HIL) and position fixes (the GNSS driver, a tracker, the plant).
//!
//! An IMU sample is published, then the `<prefix>/imu` event service is notified, so a daemon
//! with `loop.wake = "imu_event"` starts its control tick on the sample's arrival.

use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::Node;
use iceoryx2::service::Service;
use iceoryx2::service::port_factory::event::PortFactory as EventFactory;

use super::endpoint::{Published, TopicPublisher};
use super::error::BusError;
use super::messages::{ImuSample, PositionFix};
use super::node;
use super::services::{IMU_QOS, POSITION_FIX_QOS, ServiceNames};

/// Publishes [`ImuSample`]s on `<prefix>/imu` and notifies the `<prefix>/imu` event service
/// after each.
pub struct ImuPublisherBus<S: Service> {
    imu: TopicPublisher<S, ImuSample>,
    notifier: Notifier<S>,
    _wakeup: EventFactory<S>,
    notify_failed: u64,
    _node: Node<S>,
}

impl<S: Service> ImuPublisherBus<S> {
    pub fn open(prefix: &str, node_name: &str) -> Result<Self, BusError> {
        let names = ServiceNames::new(prefix)?;
        let node = node::create_node::<S>(node_name)?;
        let wakeup = node::open_event::<S>(&node, &names.imu)?;
        Ok(ImuPublisherBus {
            imu: TopicPublisher::open(&node, &names.imu, &IMU_QOS)?,
            notifier: node::notifier(&wakeup, &names.imu)?,
            _wakeup: wakeup,
            notify_failed: 0,
            _node: node,
        })
    }

    /// Publishes `sample` with the next sequence number (`sample.sequence` is ignored), then
    /// wakes the listeners. A failed wake-up is counted ([`Self::notify_failed`]), not an
    /// error: the sample is out, and a daemon that misses the wake-up ticks on its deadline.
    pub fn publish(&mut self, sample: &ImuSample) -> Result<Published, BusError> {
        let published = self.imu.publish(*sample)?;
        if let Err(e) = self.notifier.notify() {
            self.notify_failed += 1;
            if self.notify_failed == 1 {
                tracing::warn!(error = ?e, "IMU wake-up notification failed (further failures counted)");
            }
        }
        Ok(published)
    }

    /// Wake-up notifications that failed since start.
    pub fn notify_failed(&self) -> u64 {
        self.notify_failed
    }

    pub fn published(&self) -> u64 {
        self.imu.published()
    }
}

/// Publishes [`PositionFix`]es on `<prefix>/position_fix` (one of possibly several sources).
pub struct FixPublisherBus<S: Service> {
    fixes: TopicPublisher<S, PositionFix>,
    _node: Node<S>,
}

impl<S: Service> FixPublisherBus<S> {
    pub fn open(prefix: &str, node_name: &str) -> Result<Self, BusError> {
        let names = ServiceNames::new(prefix)?;
        let node = node::create_node::<S>(node_name)?;
        Ok(FixPublisherBus {
            fixes: TopicPublisher::open(&node, &names.position_fix, &POSITION_FIX_QOS)?,
            _node: node,
        })
    }

    /// Publishes `fix` with the next sequence number (`fix.sequence` is ignored).
    pub fn publish(&mut self, fix: &PositionFix) -> Result<Published, BusError> {
        self.fixes.publish(*fix)
    }

    pub fn published(&self) -> u64 {
        self.fixes.published()
    }
}
