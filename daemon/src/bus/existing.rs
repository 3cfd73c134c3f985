//! What an existing bus service is, for error messages: when a service exists with limits that
//! differ from the ones this process asks for (typically a third-party tool created it with
//! `open_or_create()` and its own limits), say which limits it has and which processes have it
//! open. iceoryx2 keeps a service's static configuration (its limits) for its lifetime and the
//! nodes attached to it; it does not record which node created it, so "who" is the nodes that
//! hold it open, among them its creator while that one lives.

use iceoryx2::node::{NodeState, NodeView};
use iceoryx2::prelude::MessagingPattern;
use iceoryx2::service::Service;
use iceoryx2::service::static_config::messaging_pattern::MessagingPattern as Limits;

use super::iox_config::bus_config;
use super::services::service_name;

/// The existing service `name` of `pattern`: its limits and the processes attached, as text;
/// `None` if it cannot be read (gone meanwhile, no permission).
pub fn describe<S: Service>(name: &str, pattern: MessagingPattern) -> Option<String> {
    let details = S::details(&service_name(name).ok()?, bus_config(), pattern).ok()??;
    let limits = match details.static_details.messaging_pattern() {
        Limits::PublishSubscribe(c) => format!(
            "payload {} ({} bytes), max_publishers {}, max_subscribers {}, max_nodes {}, \
             history_size {}, subscriber_max_buffer_size {}, subscriber_max_borrowed_samples {}, \
             safe_overflow {}",
            c.message_type_details().payload.type_name(),
            c.message_type_details().payload.size(),
            c.max_publishers(),
            c.max_subscribers(),
            c.max_nodes(),
            c.history_size(),
            c.subscriber_max_buffer_size(),
            c.subscriber_max_borrowed_samples(),
            c.has_safe_overflow()
        ),
        Limits::RequestResponse(c) => format!(
            "max_servers {}, max_clients {}, max_nodes {}, max_active_requests_per_client {}, \
             max_response_buffer_size {}, safe_overflow requests {} responses {}",
            c.max_servers(),
            c.max_clients(),
            c.max_nodes(),
            c.max_active_requests_per_client(),
            c.max_response_buffer_size(),
            c.has_safe_overflow_for_requests(),
            c.has_safe_overflow_for_responses()
        ),
        Limits::Event(c) => format!(
            "max_notifiers {}, max_listeners {}, max_nodes {}",
            c.max_notifiers(),
            c.max_listeners(),
            c.max_nodes()
        ),
        other => format!("{other:?}"),
    };
    let attached: Vec<String> = details
        .dynamic_details
        .map(|d| d.nodes.iter().map(node_text::<S>).collect())
        .unwrap_or_default();
    let attached = if attached.is_empty() {
        "no live process".to_string()
    } else {
        attached.join(", ")
    };
    Some(format!("it has {limits}; held open by {attached}"))
}

/// `node "name" (pid N)` for a node attached to a service.
fn node_text<S: Service>(state: &NodeState<S>) -> String {
    let (id, name, alive) = match state {
        NodeState::Alive(v) => (
            v.id(),
            v.details().as_ref().map(|d| d.name().to_string()),
            true,
        ),
        NodeState::Dead(v) => (
            v.id(),
            v.details().as_ref().map(|d| d.name().to_string()),
            false,
        ),
        NodeState::Inaccessible(id) | NodeState::Undefined(id) => (id, None, false),
    };
    let pid = id
        .pid::<S>()
        .map_or_else(|_| "pid ?".to_string(), |p| format!("pid {}", p.value()));
    let name = name.map_or_else(|| "an unnamed node".to_string(), |n| format!("node {n:?}"));
    let dead = if alive { "" } else { ", dead" };
    format!("{name} ({pid}{dead})")
}
