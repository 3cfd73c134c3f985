//! Service names and quality-of-service limits of the vehicle bus.
//!
//! Every process opens the services with `open_or_create` and these same limits, so whichever
//! process comes first creates a compatible service. The limits are chosen so that monitors can
//! never block or slow a publisher: every publish-subscribe service has *safe overflow* (a full
//! subscriber queue loses its oldest sample), publishers never wait for subscribers, and there
//! are slots for at least 8 monitors plus spares.

use iceoryx2::prelude::ServiceName;

use super::error::BusError;

/// Default prefix of all service names.
pub const DEFAULT_PREFIX: &str = "scomber";

/// Longest accepted prefix, bytes (iceoryx2 service names are bounded; leaves room for suffixes).
pub const MAX_PREFIX_LEN: usize = 200;

/// The service names under one prefix.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceNames {
    pub prefix: String,
    /// Publish-subscribe [`super::ImuSample`], and an event service of the same name that the
    /// IMU publisher notifies after each sample (the daemon's tick wakes on it): `<prefix>/imu`.
    pub imu: String,
    /// Publish-subscribe [`super::VehicleState`]: `<prefix>/state`.
    pub state: String,
    /// Publish-subscribe [`super::Event`] (with history), and an event service of the same name
    /// that is notified after each event is published: `<prefix>/events`.
    pub events: String,
    /// Request-response [`super::CommandRequest`] → [`super::CommandReply`]: `<prefix>/command`.
    pub command: String,
    /// Publish-subscribe [`super::PositionFix`] (any fix source publishes):
    /// `<prefix>/position_fix`.
    pub position_fix: String,
}

impl ServiceNames {
    /// Names under `prefix`: 1..=200 characters of `[A-Za-z0-9_.-/]`, not starting or ending
    /// with `/`.
    pub fn new(prefix: &str) -> Result<Self, BusError> {
        let invalid = |reason: &str| BusError::InvalidName {
            name: prefix.to_string(),
            reason: reason.to_string(),
        };
        if prefix.is_empty() || prefix.len() > MAX_PREFIX_LEN {
            return Err(invalid("prefix must be 1..=200 characters"));
        }
        if !prefix
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-./".contains(c))
        {
            return Err(invalid("prefix may contain only A-Z a-z 0-9 _ - . /"));
        }
        if prefix.starts_with('/') || prefix.ends_with('/') || prefix.contains("//") {
            return Err(invalid(
                "prefix must not start or end with '/' or contain '//'",
            ));
        }
        Ok(ServiceNames {
            prefix: prefix.to_string(),
            imu: format!("{prefix}/imu"),
            state: format!("{prefix}/state"),
            events: format!("{prefix}/events"),
            command: format!("{prefix}/command"),
            position_fix: format!("{prefix}/position_fix"),
        })
    }
}

/// Converts to an iceoryx2 service name.
pub(crate) fn service_name(name: &str) -> Result<ServiceName, BusError> {
    ServiceName::new(name).map_err(|e| BusError::InvalidName {
        name: name.to_string(),
        reason: format!("{e:?}"),
    })
}

/// Limits of one publish-subscribe service.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PubSubQos {
    pub max_publishers: usize,
    pub max_subscribers: usize,
    /// Samples a late subscriber receives on connecting.
    pub history_size: usize,
    /// Queue length of each subscriber (oldest lost when full).
    pub subscriber_buffer: usize,
    /// Samples a subscriber may hold at once.
    pub subscriber_max_borrowed: usize,
    pub max_nodes: usize,
}

/// Monitors (scomberctl monitor/record/status/faults, third-party tools) the state and event
/// services admit at once; the next one gets [`super::BusError::Full`]. Commands do not count:
/// they use the command service only ([`super::CommandBus`]).
pub const MAX_MONITORS: usize = 24;

/// `<prefix>/imu`: the IMU driver or plant publishes, the daemon (and a few tools) read. The
/// daemon drains the queue every control step and keeps the newest.
pub const IMU_QOS: PubSubQos = PubSubQos {
    max_publishers: 2,
    max_subscribers: 8,
    history_size: 1,
    subscriber_buffer: 16,
    subscriber_max_borrowed: 2,
    max_nodes: 16,
};

/// `<prefix>/position_fix`: any fix source publishes (a GNSS receiver at the surface, a pool's
/// tracker, the simulated plant; several at once), the daemon (and a few tools) read. Fixes come
/// at most a few a second: the daemon drains the queue every step and hands each to navigation.
pub const POSITION_FIX_QOS: PubSubQos = PubSubQos {
    max_publishers: 4,
    max_subscribers: 8,
    history_size: 1,
    subscriber_buffer: 16,
    subscriber_max_borrowed: 2,
    max_nodes: 16,
};

/// `<prefix>/state`: the daemon publishes; monitors read. History 1 so a new monitor shows the
/// current state at once.
pub const STATE_QOS: PubSubQos = PubSubQos {
    max_publishers: 1,
    max_subscribers: MAX_MONITORS,
    history_size: 1,
    subscriber_buffer: 8,
    subscriber_max_borrowed: 2,
    max_nodes: MAX_MONITORS + 8,
};

/// `<prefix>/events`: the daemon publishes; history 32 so a late monitor sees recent events.
pub const EVENTS_QOS: PubSubQos = PubSubQos {
    max_publishers: 1,
    max_subscribers: MAX_MONITORS,
    history_size: 32,
    subscriber_buffer: 64,
    subscriber_max_borrowed: 2,
    max_nodes: MAX_MONITORS + 8,
};

/// Limits of the event (wake-up) services `<prefix>/events` and `<prefix>/imu` (notifiers: the
/// daemon for events, up to `IMU_QOS.max_publishers` IMU publishers for the IMU).
pub const EVENT_NOTIFY_MAX_LISTENERS: usize = MAX_MONITORS;
pub const EVENT_NOTIFY_MAX_NOTIFIERS: usize = 2;

/// Limits of the command service `<prefix>/command`. One server: a second daemon on the same
/// prefix cannot start serving (two daemons must never command the same motors).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CommandQos {
    pub max_servers: usize,
    pub max_clients: usize,
    pub max_active_requests_per_client: usize,
    pub max_response_buffer_size: usize,
    pub max_nodes: usize,
}

pub const COMMAND_QOS: CommandQos = CommandQos {
    max_servers: 1,
    max_clients: MAX_MONITORS,
    max_active_requests_per_client: 2,
    max_response_buffer_size: 2,
    max_nodes: MAX_MONITORS + 8,
};

// At least 8 monitors plus spares on every service a monitor uses; events keep a history.
const _: () = assert!(STATE_QOS.max_subscribers >= 8 + 4);
const _: () = assert!(EVENTS_QOS.max_subscribers >= 8 + 4);
const _: () = assert!(COMMAND_QOS.max_clients >= 8 + 4);
const _: () = assert!(EVENTS_QOS.history_size > 1);
// Every IMU publisher notifies.
const _: () = assert!(EVENT_NOTIFY_MAX_NOTIFIERS >= IMU_QOS.max_publishers);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_built_under_the_prefix() {
        let n = ServiceNames::new("scomber").expect("default prefix is valid");
        assert_eq!(n.imu, "scomber/imu");
        assert_eq!(n.state, "scomber/state");
        assert_eq!(n.events, "scomber/events");
        assert_eq!(n.command, "scomber/command");
        assert_eq!(n.position_fix, "scomber/position_fix");
        let n = ServiceNames::new("bench/fish-2").expect("nested prefix is valid");
        assert_eq!(n.command, "bench/fish-2/command");
        assert!(service_name(&n.state).is_ok());
    }

    #[test]
    fn bad_prefixes_are_rejected_with_the_name() {
        for bad in ["", "/scomber", "scomber/", "a//b", "has space", "ümlaut"] {
            match ServiceNames::new(bad) {
                Err(BusError::InvalidName { name, .. }) => assert_eq!(name, bad),
                other => panic!("{bad:?} gave {other:?}"),
            }
        }
        assert!(ServiceNames::new(&"x".repeat(MAX_PREFIX_LEN + 1)).is_err());
    }
}
