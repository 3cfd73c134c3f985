//! Opening bus endpoints generically over the iceoryx2 service variant `S`
//! (`ipc::Service` = shared memory between processes, `local::Service` = in-process, for tests),
//! and cleaning up what crashed processes left behind.
//!
//! Ports made here are not `Send` on `ipc::Service`: create and use them on one thread.

use core::fmt::Debug;

use iceoryx2::node::{NodeCleanupFailure, NodeState, NodeView};
use iceoryx2::port::client::Client;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::server::Server;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::subscriber::SubscriberCreateError;
use iceoryx2::prelude::MessagingPattern;
use iceoryx2::prelude::{
    BackpressureStrategy, CallbackProgression, Node, NodeBuilder, NodeName, SignalHandlingMode,
    ZeroCopySend,
};
use iceoryx2::service::Service;
use iceoryx2::service::builder::event::{EventOpenError, EventOpenOrCreateError};
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
};
use iceoryx2::service::builder::request_response::{
    RequestResponseOpenError, RequestResponseOpenOrCreateError,
};
use iceoryx2::service::port_factory::client::ClientCreateError;
use iceoryx2::service::port_factory::event::PortFactory as EventFactory;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;
use iceoryx2::service::port_factory::request_response::PortFactory as ReqRespFactory;

use super::error::BusError;
use super::iox_config::bus_config;
use super::messages::{CommandReply, CommandRequest};
use super::services::{
    COMMAND_QOS, EVENT_NOTIFY_MAX_LISTENERS, EVENT_NOTIFY_MAX_NOTIFIERS, PubSubQos, service_name,
};

/// Publish-subscribe service of payload `T`.
pub type PubSubService<S, T> = PubSubFactory<S, T, ()>;
/// The command request-response service.
pub type CommandService<S> = ReqRespFactory<S, CommandRequest, (), CommandReply, ()>;
/// The command server port.
pub type CommandServer<S> = Server<S, CommandRequest, (), CommandReply, ()>;
/// A command client port.
pub type CommandClient<S> = Client<S, CommandRequest, (), CommandReply, ()>;

/// Creates a node named `name`. Signal handling is left to the caller (tokio, clap tools):
/// iceoryx2 installs no signal handlers.
pub fn create_node<S: Service>(name: &str) -> Result<Node<S>, BusError> {
    let node_name = NodeName::new(name).map_err(|e| BusError::InvalidName {
        name: name.to_string(),
        reason: format!("{e:?}"),
    })?;
    NodeBuilder::new()
        .name(&node_name)
        .config(bus_config())
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<S>()
        .map_err(|e| BusError::Node {
            name: name.to_string(),
            detail: format!("{e:?}"),
        })
}

/// Opens (or creates) publish-subscribe service `name` of payload `T` with `qos`.
pub fn open_pubsub<S: Service, T: Debug + ZeroCopySend + 'static>(
    node: &Node<S>,
    name: &str,
    qos: &PubSubQos,
) -> Result<PubSubService<S, T>, BusError> {
    node.service_builder(&service_name(name)?)
        .publish_subscribe::<T>()
        .enable_safe_overflow(true)
        .max_publishers(qos.max_publishers)
        .max_subscribers(qos.max_subscribers)
        .history_size(qos.history_size)
        .subscriber_max_buffer_size(qos.subscriber_buffer)
        .subscriber_max_borrowed_samples(qos.subscriber_max_borrowed)
        .max_nodes(qos.max_nodes)
        .open_or_create()
        .map_err(|e| {
            // SAFETY: only reads the type's name; the layout promise is the implementor's (ours,
            // checked in messages_tests).
            let payload = unsafe { <T as ZeroCopySend>::type_name() };
            let payload = format!("{payload} ({} bytes)", core::mem::size_of::<T>());
            pubsub_open_error::<S>(name, qos, &payload, e)
        })
}

/// A publish-subscribe open failure as a [`BusError`], by iceoryx2's typed reason: the node
/// limit reached is [`BusError::Full`]; an existing service that does not fit is
/// [`BusError::Incompatible`] with its limits and holders.
fn pubsub_open_error<S: Service>(
    name: &str,
    qos: &PubSubQos,
    payload: &str,
    e: PublishSubscribeOpenOrCreateError,
) -> BusError {
    use PublishSubscribeOpenError as O;
    let PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(open) = e else {
        return open_failed(name, e);
    };
    match open {
        O::ExceedsMaxNumberOfNodes => BusError::Full {
            service: name.to_string(),
            what: "processes (nodes)",
            max: qos.max_nodes,
        },
        O::DoesNotSupportRequestedMinBufferSize
        | O::DoesNotSupportRequestedMinHistorySize
        | O::DoesNotSupportRequestedMinSubscriberBorrowedSamples
        | O::DoesNotSupportRequestedAmountOfPublishers
        | O::DoesNotSupportRequestedAmountOfSubscribers
        | O::DoesNotSupportRequestedAmountOfNodes
        | O::IncompatibleOverflowBehavior
        | O::IncompatibleTypes
        | O::IncompatibleMessagingPattern => incompatible::<S>(
            name,
            MessagingPattern::PublishSubscribe,
            &open,
            format!(
                "payload {payload}, max_publishers >= {}, max_subscribers >= {}, max_nodes >= \
                 {}, history_size >= {}, subscriber_max_buffer_size >= {}, \
                 subscriber_max_borrowed_samples >= {}, safe_overflow true",
                qos.max_publishers,
                qos.max_subscribers,
                qos.max_nodes,
                qos.history_size,
                qos.subscriber_buffer,
                qos.subscriber_max_borrowed
            ),
        ),
        other => open_failed(name, other),
    }
}

/// [`BusError::Incompatible`] for `name`, with what the existing service is (when readable).
fn incompatible<S: Service>(
    name: &str,
    pattern: MessagingPattern,
    problem: &impl Debug,
    requested: String,
) -> BusError {
    BusError::Incompatible {
        service: name.to_string(),
        problem: format!("{problem:?}"),
        existing: super::existing::describe::<S>(name, pattern)
            .unwrap_or_else(|| "its limits could not be read".to_string()),
        requested,
    }
}

fn open_failed(name: &str, e: impl Debug) -> BusError {
    BusError::Open {
        service: name.to_string(),
        detail: format!("{e:?}"),
    }
}

/// A publisher that never waits for subscribers (a full queue loses its oldest sample).
pub fn publisher<S: Service, T: Debug + ZeroCopySend + 'static>(
    service: &PubSubService<S, T>,
    name: &str,
) -> Result<Publisher<S, T, ()>, BusError> {
    service
        .publisher_builder()
        .max_loaned_samples(1)
        .backpressure_strategy(BackpressureStrategy::DiscardData)
        .create()
        .map_err(|e| BusError::Port {
            service: name.to_string(),
            port: "publisher",
            detail: format!("{e:?}"),
        })
}

/// A subscriber with the service's full queue.
pub fn subscriber<S: Service, T: Debug + ZeroCopySend + 'static>(
    service: &PubSubService<S, T>,
    name: &str,
    qos: &PubSubQos,
) -> Result<Subscriber<S, T, ()>, BusError> {
    service
        .subscriber_builder()
        .buffer_size(qos.subscriber_buffer)
        .create()
        .map_err(|e| match e {
            SubscriberCreateError::ExceedsMaxSupportedSubscribers => BusError::Full {
                service: name.to_string(),
                what: "monitors (subscribers)",
                max: qos.max_subscribers,
            },
            e => BusError::Port {
                service: name.to_string(),
                port: "subscriber",
                detail: format!("{e:?}"),
            },
        })
}

/// Opens (or creates) the wake-up event service `name`.
pub fn open_event<S: Service>(node: &Node<S>, name: &str) -> Result<EventFactory<S>, BusError> {
    node.service_builder(&service_name(name)?)
        .event()
        .max_notifiers(EVENT_NOTIFY_MAX_NOTIFIERS)
        .max_listeners(EVENT_NOTIFY_MAX_LISTENERS)
        .open_or_create()
        .map_err(|e| {
            use EventOpenError as O;
            match e {
                EventOpenOrCreateError::EventOpenError(O::ExceedsMaxNumberOfNodes) => {
                    BusError::Full {
                        service: name.to_string(),
                        what: "processes (nodes)",
                        max: bus_config().defaults.event.max_nodes,
                    }
                }
                EventOpenOrCreateError::EventOpenError(
                    open @ (O::DoesNotSupportRequestedAmountOfNotifiers
                    | O::DoesNotSupportRequestedAmountOfListeners
                    | O::DoesNotSupportRequestedAmountOfNodes
                    | O::IncompatibleMessagingPattern),
                ) => incompatible::<S>(
                    name,
                    MessagingPattern::Event,
                    &open,
                    format!(
                        "max_notifiers >= {EVENT_NOTIFY_MAX_NOTIFIERS}, max_listeners >= \
                         {EVENT_NOTIFY_MAX_LISTENERS}"
                    ),
                ),
                e => open_failed(name, e),
            }
        })
}

pub fn notifier<S: Service>(
    service: &EventFactory<S>,
    name: &str,
) -> Result<Notifier<S>, BusError> {
    service
        .notifier_builder()
        .create()
        .map_err(|e| BusError::Port {
            service: name.to_string(),
            port: "notifier",
            detail: format!("{e:?}"),
        })
}

pub fn listener<S: Service>(
    service: &EventFactory<S>,
    name: &str,
) -> Result<Listener<S>, BusError> {
    service
        .listener_builder()
        .create()
        .map_err(|e| BusError::Port {
            service: name.to_string(),
            port: "listener",
            detail: format!("{e:?}"),
        })
}

/// Opens (or creates) the command request-response service `name`.
pub fn open_command<S: Service>(node: &Node<S>, name: &str) -> Result<CommandService<S>, BusError> {
    node.service_builder(&service_name(name)?)
        .request_response::<CommandRequest, CommandReply>()
        .enable_safe_overflow_for_requests(true)
        .enable_safe_overflow_for_responses(true)
        .max_servers(COMMAND_QOS.max_servers)
        .max_clients(COMMAND_QOS.max_clients)
        .max_active_requests_per_client(COMMAND_QOS.max_active_requests_per_client)
        .max_response_buffer_size(COMMAND_QOS.max_response_buffer_size)
        .max_nodes(COMMAND_QOS.max_nodes)
        .open_or_create()
        .map_err(|e| {
            use RequestResponseOpenError as O;
            let q = COMMAND_QOS;
            match e {
                RequestResponseOpenOrCreateError::RequestResponseOpenError(
                    O::ExceedsMaxNumberOfNodes,
                ) => BusError::Full {
                    service: name.to_string(),
                    what: "processes (nodes)",
                    max: q.max_nodes,
                },
                RequestResponseOpenOrCreateError::RequestResponseOpenError(
                    open @ (O::DoesNotSupportRequestedAmountOfClientRequestLoans
                    | O::DoesNotSupportRequestedAmountOfActiveRequestsPerClient
                    | O::DoesNotSupportRequestedResponseBufferSize
                    | O::DoesNotSupportRequestedAmountOfServers
                    | O::DoesNotSupportRequestedAmountOfClients
                    | O::DoesNotSupportRequestedAmountOfNodes
                    | O::DoesNotSupportRequestedAmountOfBorrowedResponsesPerPendingResponse
                    | O::IncompatibleOverflowBehaviorForRequests
                    | O::IncompatibleOverflowBehaviorForResponses
                    | O::IncompatibleRequestOrResponseType
                    | O::IncompatibleMessagingPattern),
                ) => incompatible::<S>(
                    name,
                    MessagingPattern::RequestResponse,
                    &open,
                    format!(
                        "max_servers >= {}, max_clients >= {}, max_nodes >= {}, \
                         max_active_requests_per_client >= {}, max_response_buffer_size >= {}, \
                         safe_overflow requests true responses true",
                        q.max_servers,
                        q.max_clients,
                        q.max_nodes,
                        q.max_active_requests_per_client,
                        q.max_response_buffer_size
                    ),
                ),
                e => open_failed(name, e),
            }
        })
}

pub fn command_server<S: Service>(
    service: &CommandService<S>,
    name: &str,
) -> Result<CommandServer<S>, BusError> {
    service
        .server_builder()
        .backpressure_strategy(BackpressureStrategy::DiscardData)
        .create()
        .map_err(|e| BusError::Port {
            service: name.to_string(),
            port: "command server (is another scomberd running on this prefix?)",
            detail: format!("{e:?}"),
        })
}

pub fn command_client<S: Service>(
    service: &CommandService<S>,
    name: &str,
) -> Result<CommandClient<S>, BusError> {
    service
        .client_builder()
        .backpressure_strategy(BackpressureStrategy::DiscardData)
        .create()
        .map_err(|e| match e {
            ClientCreateError::ExceedsMaxSupportedClients => BusError::Full {
                service: name.to_string(),
                what: "command clients at once",
                max: COMMAND_QOS.max_clients,
            },
            e => BusError::Port {
                service: name.to_string(),
                port: "command client",
                detail: format!("{e:?}"),
            },
        })
}

/// What [`cleanup_stale_resources`] found and did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CleanupReport {
    /// Nodes alive (this process's own included).
    pub alive: usize,
    /// Dead nodes found (their process is gone).
    pub dead: usize,
    /// Dead nodes whose resources were removed.
    pub cleaned: usize,
    /// Dead nodes another process cleaned (or is cleaning) at the same time.
    pub cleaned_elsewhere: usize,
    /// Dead nodes that could not be cleaned (e.g. owned by another user); logged, not fatal.
    pub failed: usize,
}

/// Removes the shared memory, ports and node records left by crashed processes (all prefixes:
/// iceoryx2 tracks liveness per node). Call at the start of scomberd, the plant and tools.
/// A node another user owns is counted in `failed` and skipped.
pub fn cleanup_stale_resources<S: Service>() -> Result<CleanupReport, BusError> {
    let mut report = CleanupReport::default();
    let mut detail = Vec::new();
    Node::<S>::list(bus_config(), |state| {
        match state {
            NodeState::Alive(_) => report.alive += 1,
            NodeState::Dead(view) => {
                report.dead += 1;
                let id = format!("{:?}", view.id());
                match view.try_remove_stale_resources() {
                    Ok(()) => report.cleaned += 1,
                    Err(
                        NodeCleanupFailure::ResourcesAlreadyCleanedUp
                        | NodeCleanupFailure::AnotherInstanceIsCleaningUpTheNode,
                    ) => report.cleaned_elsewhere += 1,
                    Err(e) => {
                        report.failed += 1;
                        detail.push(format!("{id}: {e:?}"));
                    }
                }
            }
            NodeState::Inaccessible(_) | NodeState::Undefined(_) => {}
        }
        CallbackProgression::Continue
    })
    .map_err(|e| BusError::Node {
        name: "<node list>".to_string(),
        detail: format!("{e:?}"),
    })?;
    for d in detail {
        tracing::warn!(node = %d, "could not clean up a dead bus node");
    }
    Ok(report)
}
