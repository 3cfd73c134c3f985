//! The one generic publish-subscribe endpoint: a typed topic's service and its port, opened on
//! a node with the topic's limits, stamping sequence numbers on what it publishes and draining
//! what it receives. Every side of the bus (daemon, monitors, IMU publisher, the plant's truth)
//! is a few of these on one node instead of its own copy of the node -> service -> port chain.
//!
//! Neither publishing nor draining allocates (errors excepted), so both are fit for the
//! real-time control thread.

use core::fmt::Debug;

use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::{Node, ZeroCopySend};
use iceoryx2::service::Service;
use iceoryx2::service::port_factory::PortFactory as _;

use super::error::BusError;
use super::messages::{Event, ImuSample, PositionFix, VehicleState};
use super::node::{self, PubSubService};
use super::services::PubSubQos;

/// A payload that carries the publisher-local sequence number its publisher stamps on it.
pub trait Sequenced: Debug + Copy + ZeroCopySend + 'static {
    /// `self` with its sequence number set to `sequence`.
    fn with_sequence(self, sequence: u64) -> Self;
}

impl Sequenced for ImuSample {
    fn with_sequence(self, sequence: u64) -> Self {
        ImuSample { sequence, ..self }
    }
}

impl Sequenced for PositionFix {
    fn with_sequence(self, sequence: u64) -> Self {
        PositionFix { sequence, ..self }
    }
}

impl Sequenced for VehicleState {
    fn with_sequence(self, sequence: u64) -> Self {
        VehicleState { sequence, ..self }
    }
}

impl Sequenced for Event {
    fn with_sequence(self, sequence: u64) -> Self {
        Event { sequence, ..self }
    }
}

/// Result of one publish.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Published {
    /// The sequence number the bus gave the sample.
    pub sequence: u64,
    /// Subscribers it was delivered to (a full queue loses its oldest sample instead).
    pub receivers: usize,
}

/// Publishes `T` on one topic, numbering samples 1, 2, ... in order.
pub struct TopicPublisher<S: Service, T: Sequenced> {
    name: String,
    port: Publisher<S, T, ()>,
    service: PubSubService<S, T>,
    published: u64,
}

impl<S: Service, T: Sequenced> TopicPublisher<S, T> {
    /// Opens (or creates) topic `name` with `qos` on `node` and attaches a publisher that never
    /// waits for subscribers.
    pub fn open(node: &Node<S>, name: &str, qos: &PubSubQos) -> Result<Self, BusError> {
        let service = node::open_pubsub::<S, T>(node, name, qos)?;
        Ok(TopicPublisher {
            port: node::publisher(&service, name)?,
            service,
            published: 0,
            name: name.to_string(),
        })
    }

    /// Publishes `sample` with the next sequence number (its own is ignored).
    pub fn publish(&mut self, sample: T) -> Result<Published, BusError> {
        let sequence = self.published + 1;
        let receivers = self
            .port
            .send_copy(sample.with_sequence(sequence))
            .map_err(|e| BusError::Send {
                service: self.name.clone(),
                detail: format!("{e:?}"),
            })?;
        self.published = sequence;
        Ok(Published {
            sequence,
            receivers,
        })
    }

    /// Samples published so far (the last sequence number).
    pub fn published(&self) -> u64 {
        self.published
    }

    /// Connects subscribers that attached since the last publish and hands them the history.
    pub fn update_connections(&self) -> Result<(), BusError> {
        self.port.update_connections().map_err(|e| BusError::Send {
            service: self.name.clone(),
            detail: format!("{e:?}"),
        })
    }

    /// Subscribers attached (including dead ones not yet cleaned up).
    pub fn subscribers(&self) -> usize {
        self.service.dynamic_config().number_of_subscribers()
    }
}

/// Receives `T` from one topic.
pub struct TopicSubscriber<S: Service, T: Sequenced> {
    name: String,
    port: Subscriber<S, T, ()>,
    service: PubSubService<S, T>,
}

impl<S: Service, T: Sequenced> TopicSubscriber<S, T> {
    /// Opens (or creates) topic `name` with `qos` on `node` and attaches a subscriber with the
    /// topic's full queue.
    pub fn open(node: &Node<S>, name: &str, qos: &PubSubQos) -> Result<Self, BusError> {
        let service = node::open_pubsub::<S, T>(node, name, qos)?;
        Ok(TopicSubscriber {
            port: node::subscriber(&service, name, qos)?,
            service,
            name: name.to_string(),
        })
    }

    /// Hands every sample received since the last call to `f`, oldest first; returns how many.
    pub fn drain(&mut self, mut f: impl FnMut(T)) -> Result<usize, BusError> {
        let mut count = 0;
        loop {
            match self.port.receive() {
                Ok(Some(sample)) => {
                    count += 1;
                    f(*sample.payload());
                }
                Ok(None) => return Ok(count),
                Err(e) => {
                    return Err(BusError::Receive {
                        service: self.name.clone(),
                        detail: format!("{e:?}"),
                    });
                }
            }
        }
    }

    /// Every sample received since the last call, oldest first (at most the queue length).
    pub fn all(&mut self) -> Result<Vec<T>, BusError> {
        let mut out = Vec::new();
        self.drain(|s| out.push(s))?;
        Ok(out)
    }

    /// Publishers attached to the topic.
    pub fn publishers(&self) -> usize {
        self.service.dynamic_config().number_of_publishers()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bus::services::IMU_QOS;

    type L = iceoryx2::service::local::Service;

    #[test]
    fn publisher_numbers_samples_and_subscriber_drains_them_in_order() {
        let node = node::create_node::<L>("endpoint-test").unwrap();
        let topic = format!("endpoint-test-{}/imu", std::process::id());
        let mut publisher = TopicPublisher::<L, ImuSample>::open(&node, &topic, &IMU_QOS).unwrap();
        let mut subscriber =
            TopicSubscriber::<L, ImuSample>::open(&node, &topic, &IMU_QOS).unwrap();
        assert_eq!(publisher.subscribers(), 1);
        assert_eq!(subscriber.publishers(), 1);
        for k in 0..3u32 {
            let sample = ImuSample {
                sequence: 77,
                heading_rad: f64::from(k),
                ..Default::default()
            };
            assert_eq!(
                publisher.publish(sample).unwrap().sequence,
                u64::from(k) + 1
            );
        }
        assert_eq!(publisher.published(), 3);
        let got = subscriber.all().unwrap();
        assert_eq!(
            got.iter()
                .map(|s| (s.sequence, s.heading_rad))
                .collect::<Vec<_>>(),
            vec![(1, 0.0), (2, 1.0), (3, 2.0)]
        );
        assert_eq!(subscriber.drain(|_| {}).unwrap(), 0);
    }
}
