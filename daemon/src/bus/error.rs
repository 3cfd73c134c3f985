//! Errors of the bus layer.

/// Failure of a bus operation. iceoryx2's own errors are carried as text (their `Debug`), so
/// the type stays independent of iceoryx2's many error enums.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BusError {
    /// A prefix or node name that iceoryx2 cannot use.
    #[error("invalid bus name {name:?}: {reason}")]
    InvalidName { name: String, reason: String },
    /// The iceoryx2 node could not be created.
    #[error("cannot create bus node {name:?}: {detail}")]
    Node { name: String, detail: String },
    /// A service could not be opened or created (e.g. incompatible QoS or type of an existing one).
    #[error("cannot open bus service {service:?}: {detail}")]
    Open { service: String, detail: String },
    /// The service exists with limits (or a type) that do not fit this process's: typically a
    /// tool created it with its own limits. Says what the existing service has and who holds it.
    #[error(
        "bus service {service:?} exists but does not fit this process ({problem}): {existing}; \
         this process needs {requested}. Close the processes holding it (the service goes with \
         the last one) and start scomberd first: tools must open the services, never create them"
    )]
    Incompatible {
        service: String,
        /// iceoryx2's reason, e.g. `DoesNotSupportRequestedAmountOfSubscribers`.
        problem: String,
        /// The existing service's limits and the processes attached to it.
        existing: String,
        /// The limits this process asked for.
        requested: String,
    },
    /// A port (publisher, subscriber, server, ...) could not be created, e.g. the service's limit
    /// of that port kind is reached.
    #[error("cannot create a {port} on bus service {service:?}: {detail}")]
    Port {
        service: String,
        port: &'static str,
        detail: String,
    },
    /// The service's limit of monitors (subscribers, clients or nodes) is reached.
    #[error(
        "bus service {service:?} admits at most {max} {what}, all in use: close one (those of \
         processes that died are reclaimed within a second); operator commands still get through"
    )]
    Full {
        service: String,
        what: &'static str,
        max: usize,
    },
    /// Sending failed.
    #[error("cannot send on bus service {service:?}: {detail}")]
    Send { service: String, detail: String },
    /// Receiving failed.
    #[error("cannot receive on bus service {service:?}: {detail}")]
    Receive { service: String, detail: String },
    /// No command server (scomberd) is attached to the command service.
    #[error("no scomberd on bus prefix {prefix:?}")]
    NoDaemon { prefix: String },
    /// The daemon did not answer in time.
    #[error("scomberd on bus prefix {prefix:?} did not answer within {timeout_ms} ms")]
    Timeout { prefix: String, timeout_ms: u64 },
    /// The daemon dropped the request without answering (e.g. it shut down meanwhile).
    #[error("scomberd on bus prefix {prefix:?} dropped the request without an answer")]
    Dropped { prefix: String },
}
