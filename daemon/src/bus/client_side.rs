//! A monitor's side of the bus (scomberctl, third-party tools written in Rust): reads state and
//! events, sends commands. A monitor only ever reads from queues the publisher overwrites, so it
//! cannot slow or block the daemon.

use std::time::{Duration, Instant};

use iceoryx2::port::listener::Listener;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::Node;
use iceoryx2::service::Service;
use iceoryx2::service::port_factory::PortFactory as _;
use iceoryx2::service::port_factory::event::PortFactory as EventFactory;

use super::clock::monotonic_ns;
use super::error::BusError;
use super::messages::{CommandReply, CommandRequest, Event, VehicleState};
use super::node::{self, CommandClient, CommandService, PubSubService};
use super::services::{EVENTS_QOS, STATE_QOS, ServiceNames};

type CommandPending<S> =
    iceoryx2::pending_response::PendingResponse<S, CommandRequest, (), CommandReply, ()>;

/// How often [`MonitorBus::send_command`] polls for the reply.
const REPLY_POLL: Duration = Duration::from_micros(200);

/// A monitor / operator tool on the bus.
pub struct MonitorBus<S: Service> {
    names: ServiceNames,
    state_sub: Subscriber<S, VehicleState, ()>,
    events_sub: Subscriber<S, Event, ()>,
    events_listener: Listener<S>,
    client: CommandClient<S>,
    state_service: PubSubService<S, VehicleState>,
    _events_service: PubSubService<S, Event>,
    _events_wakeup: EventFactory<S>,
    command_service: CommandService<S>,
    requests_sent: u64,
    _node: Node<S>,
}

impl<S: Service> MonitorBus<S> {
    /// Attaches to the services under `prefix` (creating them if no daemon has yet).
    pub fn open(prefix: &str, node_name: &str) -> Result<Self, BusError> {
        let names = ServiceNames::new(prefix)?;
        let node = node::create_node::<S>(node_name)?;
        let state_service = node::open_pubsub::<S, VehicleState>(&node, &names.state, &STATE_QOS)?;
        let events_service = node::open_pubsub::<S, Event>(&node, &names.events, &EVENTS_QOS)?;
        let events_wakeup = node::open_event::<S>(&node, &names.events)?;
        let command_service = node::open_command::<S>(&node, &names.command)?;
        // Events first: by the time the first state arrives, the daemon has connected the
        // event subscriber too and handed it the event history.
        let events_sub = node::subscriber(&events_service, &names.events, &EVENTS_QOS)?;
        Ok(MonitorBus {
            state_sub: node::subscriber(&state_service, &names.state, &STATE_QOS)?,
            events_sub,
            events_listener: node::listener(&events_wakeup, &names.events)?,
            client: node::command_client(&command_service, &names.command)?,
            state_service,
            _events_service: events_service,
            _events_wakeup: events_wakeup,
            command_service,
            requests_sent: 0,
            names,
            _node: node,
        })
    }

    pub fn names(&self) -> &ServiceNames {
        &self.names
    }

    /// Every state received since the last call, oldest first (at most the queue length,
    /// [`STATE_QOS`]`.subscriber_buffer`; older ones were overwritten).
    pub fn states(&mut self) -> Result<Vec<VehicleState>, BusError> {
        let mut out = Vec::new();
        loop {
            match self.state_sub.receive() {
                Ok(Some(sample)) => out.push(*sample.payload()),
                Ok(None) => return Ok(out),
                Err(e) => {
                    return Err(BusError::Receive {
                        service: self.names.state.clone(),
                        detail: format!("{e:?}"),
                    });
                }
            }
        }
    }

    /// The newest state received since the last call (drains the queue), `None` if none.
    pub fn latest_state(&mut self) -> Result<Option<VehicleState>, BusError> {
        Ok(self.states()?.pop())
    }

    /// Every event received since the last call, oldest first. The first call after opening
    /// also returns the recent history (up to [`EVENTS_QOS`]`.history_size` events).
    pub fn events(&mut self) -> Result<Vec<Event>, BusError> {
        let mut out = Vec::new();
        loop {
            match self.events_sub.receive() {
                Ok(Some(sample)) => out.push(*sample.payload()),
                Ok(None) => return Ok(out),
                Err(e) => {
                    return Err(BusError::Receive {
                        service: self.names.events.clone(),
                        detail: format!("{e:?}"),
                    });
                }
            }
        }
    }

    /// Sleeps until the daemon signals a new event or `timeout` passes; `true` if woken.
    pub fn wait_for_events(&self, timeout: Duration) -> Result<bool, BusError> {
        let mut woken = false;
        self.events_listener
            .timed_wait(|_| woken = true, timeout)
            .map_err(|e| BusError::Receive {
                service: self.names.events.clone(),
                detail: format!("{e:?}"),
            })?;
        Ok(woken)
    }

    /// Whether a command server (scomberd) is attached.
    pub fn daemon_attached(&self) -> bool {
        self.command_service.dynamic_config().number_of_servers() > 0
    }

    /// Whether a state publisher is attached.
    pub fn state_publishers(&self) -> usize {
        self.state_service.dynamic_config().number_of_publishers()
    }

    /// Sends `request` (stamped now, next client sequence) and waits up to `timeout` for the
    /// reply. Returns [`BusError::NoDaemon`] at once when no server is attached.
    pub fn send_command(
        &mut self,
        request: &CommandRequest,
        timeout: Duration,
    ) -> Result<CommandReply, BusError> {
        let no_daemon = || BusError::NoDaemon {
            prefix: self.names.prefix.clone(),
        };
        if !self.daemon_attached() {
            return Err(no_daemon());
        }
        let sequence = self.requests_sent + 1;
        let request = CommandRequest {
            sequence,
            stamp_ns: monotonic_ns(),
            ..*request
        };
        let pending = self.client.send_copy(request).map_err(|e| BusError::Send {
            service: self.names.command.clone(),
            detail: format!("{e:?}"),
        })?;
        self.requests_sent = sequence;
        if pending.number_of_server_connections() == 0 {
            return Err(no_daemon());
        }
        let deadline = Instant::now() + timeout;
        loop {
            let receive = |pending: &CommandPending<S>| {
                pending
                    .receive()
                    .map(|r| r.map(|r| *r.payload()))
                    .map_err(|e| BusError::Receive {
                        service: self.names.command.clone(),
                        detail: format!("{e:?}"),
                    })
            };
            if let Some(reply) = receive(&pending)? {
                return Ok(reply);
            }
            if !pending.is_connected() {
                // The server may have answered and released the request just now.
                return match receive(&pending)? {
                    Some(reply) => Ok(reply),
                    None => Err(BusError::Dropped {
                        prefix: self.names.prefix.clone(),
                    }),
                };
            }
            if Instant::now() >= deadline {
                return Err(BusError::Timeout {
                    prefix: self.names.prefix.clone(),
                    timeout_ms: timeout.as_millis() as u64,
                });
            }
            std::thread::sleep(REPLY_POLL);
        }
    }
}
