//! The plant's ground truth on the bus, `<prefix>/plant/truth`: what really happened (true pose,
//! the duties the emulated driver applied, its serial-timeout state), for tests and operators.
//! The daemon never reads it (it would be cheating: the daemon sees only the IMU, encoders and
//! driver read-back).

use iceoryx2::prelude::{Node, ZeroCopySend};
use iceoryx2::service::Service;

use scomber_daemon::bus::node;
use scomber_daemon::bus::services::{PubSubQos, ServiceNames};
use scomber_daemon::bus::{BusError, Sequenced, TopicPublisher, TopicSubscriber};

/// Suffix of the truth topic under the bus prefix.
pub const TRUTH_SUFFIX: &str = "plant/truth";

/// Limits of `<prefix>/plant/truth` (every process opening it must use these): one plant, a few
/// tests/monitors, a history of 1 so a late subscriber sees the current truth at once.
pub const TRUTH_QOS: PubSubQos = PubSubQos {
    max_publishers: 1,
    max_subscribers: 8,
    history_size: 1,
    subscriber_buffer: 64,
    subscriber_max_borrowed: 2,
    max_nodes: 16,
};

/// `<prefix>/plant/truth`.
pub fn truth_service_name(prefix: &str) -> String {
    format!("{prefix}/{TRUTH_SUFFIX}")
}

/// One ground-truth sample.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("scomber::plant::PlantTruth::v1")]
pub struct PlantTruth {
    /// CLOCK_MONOTONIC time of this sample, ns.
    pub stamp_ns: u64,
    /// Publisher-local sequence number, 1, 2, ... (set by [`TruthPublisher`]).
    pub sequence: u64,
    /// Valid frames the emulated driver accepted since the plant started.
    pub driver_frames_accepted: u64,
    /// Serial timeouts that stopped the motors since the plant started.
    pub driver_serial_timeouts: u64,
    /// Simulated time (s): real time since start, less any time dropped while behind.
    pub sim_time_s: f64,
    /// Forebody centre, world frame, m.
    pub x_m: f64,
    pub y_m: f64,
    /// True heading, rad in (-π, π], counter-clockwise from +x.
    pub heading_rad: f64,
    /// True heading, rad, unwrapped (continuous since start).
    pub heading_unwrapped_rad: f64,
    /// True yaw rate, rad/s, positive counter-clockwise.
    pub yaw_rate_rad_s: f64,
    /// True forebody surge speed, m/s.
    pub surge_m_s: f64,
    /// Fin motor duty as applied by the driver (after ramp and timeout), [-1, 1].
    pub fin_duty: f64,
    /// Tail motor duty as applied by the driver, [-1, 1].
    pub tail_duty: f64,
    /// Fin crank rate, rad/s.
    pub fin_crank_rate_rad_s: f64,
    /// Tail crank rate, rad/s.
    pub tail_crank_rate_rad_s: f64,
    /// Time since the driver last received a valid frame, s (NaN before the first).
    pub since_last_frame_s: f64,
    /// 1 while the driver's serial timeout holds the motors stopped, else 0.
    pub driver_timed_out: u32,
    /// Always 0.
    pub reserved: u32,
}

impl PlantTruth {
    /// Python `struct` format (little-endian, no padding) of this payload.
    pub const PYTHON_STRUCT_FORMAT: &'static str = "<4Q12d2I";
}

impl Sequenced for PlantTruth {
    fn with_sequence(self, sequence: u64) -> Self {
        PlantTruth { sequence, ..self }
    }
}

/// Publishes [`PlantTruth`] on `<prefix>/plant/truth`.
pub struct TruthPublisher<S: Service> {
    truth: TopicPublisher<S, PlantTruth>,
    _node: Node<S>,
}

impl<S: Service> TruthPublisher<S> {
    pub fn open(prefix: &str, node_name: &str) -> Result<Self, BusError> {
        // Validates the prefix the same way as every other service name.
        ServiceNames::new(prefix)?;
        let name = truth_service_name(prefix);
        let node = node::create_node::<S>(node_name)?;
        Ok(TruthPublisher {
            truth: TopicPublisher::open(&node, &name, &TRUTH_QOS)?,
            _node: node,
        })
    }

    /// Publishes `truth` with the next sequence number (`truth.sequence` is ignored).
    pub fn publish(&mut self, truth: &PlantTruth) -> Result<u64, BusError> {
        Ok(self.truth.publish(*truth)?.sequence)
    }

    pub fn published(&self) -> u64 {
        self.truth.published()
    }
}

/// A subscriber to the truth topic (tests, operator tools).
pub struct TruthSubscriber<S: Service> {
    truth: TopicSubscriber<S, PlantTruth>,
    _node: Node<S>,
}

impl<S: Service> TruthSubscriber<S> {
    pub fn open(prefix: &str, node_name: &str) -> Result<Self, BusError> {
        ServiceNames::new(prefix)?;
        let name = truth_service_name(prefix);
        let node = node::create_node::<S>(node_name)?;
        Ok(TruthSubscriber {
            truth: TopicSubscriber::open(&node, &name, &TRUTH_QOS)?,
            _node: node,
        })
    }

    /// Every sample received since the last call, oldest first (at most the queue length).
    pub fn samples(&mut self) -> Result<Vec<PlantTruth>, BusError> {
        self.truth.all()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_has_no_padding_and_matches_the_python_format() {
        // 4 u64 + 12 f64 + 2 u32, no padding.
        assert_eq!(std::mem::size_of::<PlantTruth>(), 4 * 8 + 12 * 8 + 2 * 4);
        assert_eq!(std::mem::align_of::<PlantTruth>(), 8);
    }

    #[test]
    fn published_truth_arrives_in_process_with_sequence_numbers() {
        type L = iceoryx2::service::local::Service;
        let prefix = format!("truth-test-{}", std::process::id());
        let mut publisher = TruthPublisher::<L>::open(&prefix, "plant-test").unwrap();
        let mut subscriber = TruthSubscriber::<L>::open(&prefix, "truth-reader").unwrap();
        for k in 0..3 {
            publisher
                .publish(&PlantTruth {
                    x_m: f64::from(k),
                    sequence: 99,
                    ..Default::default()
                })
                .unwrap();
        }
        let got = subscriber.samples().unwrap();
        assert_eq!(got.len(), 3);
        assert_eq!(
            got.iter().map(|t| (t.sequence, t.x_m)).collect::<Vec<_>>(),
            vec![(1, 0.0), (2, 1.0), (3, 2.0)]
        );
        assert!(TruthPublisher::<L>::open("bad prefix", "x").is_err());
    }
}
