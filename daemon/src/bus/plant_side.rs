//! The IMU publisher's side of the bus (the IMU driver on the vehicle, the simulated plant in HIL).

use iceoryx2::port::publisher::Publisher;
use iceoryx2::prelude::Node;
use iceoryx2::service::Service;

use super::daemon_side::Published;
use super::error::BusError;
use super::messages::ImuSample;
use super::node::{self, PubSubService};
use super::services::{IMU_QOS, ServiceNames};

/// Publishes [`ImuSample`]s on `<prefix>/imu`.
pub struct ImuPublisherBus<S: Service> {
    names: ServiceNames,
    publisher: Publisher<S, ImuSample, ()>,
    _service: PubSubService<S, ImuSample>,
    published: u64,
    _node: Node<S>,
}

impl<S: Service> ImuPublisherBus<S> {
    pub fn open(prefix: &str, node_name: &str) -> Result<Self, BusError> {
        let names = ServiceNames::new(prefix)?;
        let node = node::create_node::<S>(node_name)?;
        let service = node::open_pubsub::<S, ImuSample>(&node, &names.imu, &IMU_QOS)?;
        Ok(ImuPublisherBus {
            publisher: node::publisher(&service, &names.imu)?,
            _service: service,
            published: 0,
            names,
            _node: node,
        })
    }

    /// Publishes `sample` with the next sequence number (`sample.sequence` is ignored).
    pub fn publish(&mut self, sample: &ImuSample) -> Result<Published, BusError> {
        let sequence = self.published + 1;
        let receivers = self
            .publisher
            .send_copy(ImuSample {
                sequence,
                ..*sample
            })
            .map_err(|e| BusError::Send {
                service: self.names.imu.clone(),
                detail: format!("{e:?}"),
            })?;
        self.published = sequence;
        Ok(Published {
            sequence,
            receivers,
        })
    }

    pub fn published(&self) -> u64 {
        self.published
    }
}
