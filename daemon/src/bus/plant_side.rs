//! The sensor publishers' side of the bus: IMU samples (the AHRS driver on the vehicle, the
//! simulated plant in HIL) and position fixes (the GNSS driver, a tracker, the plant).

use iceoryx2::prelude::Node;
use iceoryx2::service::Service;

use super::endpoint::{Published, TopicPublisher};
use super::error::BusError;
use super::messages::{ImuSample, PositionFix};
use super::node;
use super::services::{IMU_QOS, POSITION_FIX_QOS, ServiceNames};

/// Publishes [`ImuSample`]s on `<prefix>/imu`.
pub struct ImuPublisherBus<S: Service> {
    imu: TopicPublisher<S, ImuSample>,
    _node: Node<S>,
}

impl<S: Service> ImuPublisherBus<S> {
    pub fn open(prefix: &str, node_name: &str) -> Result<Self, BusError> {
        let names = ServiceNames::new(prefix)?;
        let node = node::create_node::<S>(node_name)?;
        Ok(ImuPublisherBus {
            imu: TopicPublisher::open(&node, &names.imu, &IMU_QOS)?,
            _node: node,
        })
    }

    /// Publishes `sample` with the next sequence number (`sample.sequence` is ignored).
    pub fn publish(&mut self, sample: &ImuSample) -> Result<Published, BusError> {
        self.imu.publish(*sample)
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
