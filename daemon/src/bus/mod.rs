//! The vehicle bus contract (iceoryx2 0.10): the message types every process shares, their
//! service names and QoS, the one generic topic endpoint ([`endpoint`]), and the daemon's, the
//! IMU publisher's and the monitors' sides built from it.
//! See `README.md` in this directory for the contract as third-party tools see it.
//!
//! Endpoints are generic over the iceoryx2 service variant: `ipc::Service` between processes,
//! `local::Service` inside one process (tests). Their ports are not `Send` on `ipc::Service`:
//! create each endpoint on the thread that uses it (the daemon's control thread).

pub mod client_side;
pub mod daemon_side;
pub mod endpoint;
pub mod error;
pub mod existing;
pub mod iox_config;
pub mod messages;
pub mod node;
pub mod plant_side;
pub mod services;

/// The bus time base (CLOCK_MONOTONIC, ns), the shell's clock.
pub use crate::time::monotonic_ns;
pub use client_side::{CommandBus, MonitorBus};
pub use daemon_side::{DaemonBus, DaemonBusStats};
pub use endpoint::{Published, Sequenced, TopicPublisher, TopicSubscriber};
pub use error::BusError;
pub use messages::{
    Command, CommandKind, CommandReply, CommandRequest, Event, EventKind, FixSource, ImuSample,
    MAX_WAYPOINTS, PositionFix, REPLY_TEXT_CAPACITY, VehicleState,
};
pub use node::{CleanupReport, cleanup_stale_resources};
pub use plant_side::{FixPublisherBus, ImuPublisherBus};
pub use services::{DEFAULT_PREFIX, ServiceNames};

/// The shared-memory service variant used between processes.
pub type Ipc = iceoryx2::service::ipc::Service;
/// The in-process service variant (tests, lockstep simulation).
pub type Local = iceoryx2::service::local::Service;
