//! A monitor's side of the bus (scomberctl, third-party tools written in Rust): reads state and
//! events, sends commands. A monitor only ever reads from queues the publisher overwrites, so it
//! cannot slow or block the daemon.

use std::time::{Duration, Instant};

use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::Node;
use iceoryx2::service::Service;
use iceoryx2::service::port_factory::PortFactory as _;
use iceoryx2::service::port_factory::event::PortFactory as EventFactory;

use super::endpoint::TopicSubscriber;
use super::error::BusError;
use super::messages::{CommandReply, CommandRequest, Event, VehicleState};
use super::node::{self, CommandClient, CommandService};
use super::services::{EVENTS_QOS, STATE_QOS, ServiceNames};
use crate::time::monotonic_ns;

type CommandPending<S> =
    iceoryx2::pending_response::PendingResponse<S, CommandRequest, (), CommandReply, ()>;

/// How often [`MonitorBus::send_command`] polls for the reply.
const REPLY_POLL: Duration = Duration::from_micros(200);

/// A wake-up listener and its event service, attached on first use.
type WakeUp<S> = Option<(Listener<S>, EventFactory<S>)>;

/// A monitor / operator tool on the bus. The command client (a [`CommandBus`] of its own) and
/// the state and event wake-up listeners are created on first use, so a pure monitor costs the
/// daemon only two subscriber slots. A tool that only commands opens a [`CommandBus`] instead.
pub struct MonitorBus<S: Service> {
    names: ServiceNames,
    node_name: String,
    state: TopicSubscriber<S, VehicleState>,
    state_listener: WakeUp<S>,
    events: TopicSubscriber<S, Event>,
    events_listener: WakeUp<S>,
    commands: Option<CommandBus<S>>,
    node: Node<S>,
}

impl<S: Service> MonitorBus<S> {
    /// Attaches to the state and event services under `prefix` (creating them if no daemon
    /// has yet).
    pub fn open(prefix: &str, node_name: &str) -> Result<Self, BusError> {
        let names = ServiceNames::new(prefix)?;
        let node = node::create_node::<S>(node_name)?;
        // Events first: by the time the first state arrives, the daemon has connected the
        // event subscriber too and handed it the event history.
        let events = TopicSubscriber::open(&node, &names.events, &EVENTS_QOS)?;
        Ok(MonitorBus {
            state: TopicSubscriber::open(&node, &names.state, &STATE_QOS)?,
            state_listener: None,
            events,
            events_listener: None,
            commands: None,
            names,
            node_name: node_name.to_string(),
            node,
        })
    }

    fn commands(&mut self) -> Result<&mut CommandBus<S>, BusError> {
        if self.commands.is_none() {
            let name = format!("{}-cmd", self.node_name);
            self.commands = Some(CommandBus::open(&self.names.prefix, &name)?);
        }
        self.commands.as_mut().ok_or_else(|| BusError::Open {
            service: self.names.command.clone(),
            detail: "command client missing".to_string(),
        })
    }

    pub fn names(&self) -> &ServiceNames {
        &self.names
    }

    /// Every state received since the last call, oldest first (at most the queue length,
    /// [`STATE_QOS`]`.subscriber_buffer`; older ones were overwritten).
    pub fn states(&mut self) -> Result<Vec<VehicleState>, BusError> {
        self.state.all()
    }

    /// The newest state received since the last call (drains the queue), `None` if none.
    pub fn latest_state(&mut self) -> Result<Option<VehicleState>, BusError> {
        Ok(self.states()?.pop())
    }

    /// Every event received since the last call, oldest first. The first call after opening
    /// also returns the recent history (up to [`EVENTS_QOS`]`.history_size` events).
    pub fn events(&mut self) -> Result<Vec<Event>, BusError> {
        self.events.all()
    }

    /// Sleeps until the daemon signals a new event or `timeout` passes; `true` if woken.
    /// The listener attaches on the first call: events published before it do not wake it
    /// (they are still returned by [`Self::events`]).
    pub fn wait_for_events(&mut self, timeout: Duration) -> Result<bool, BusError> {
        wait_on(
            &mut self.events_listener,
            &self.node,
            &self.names.events,
            timeout,
        )
    }

    /// Sleeps until the daemon signals a new state or `timeout` passes; `true` if woken (then
    /// [`Self::states`] has it). The listener attaches on the first call: states published
    /// before it do not wake it. Wake-ups coalesce: one wake may stand for several states.
    pub fn wait_for_state(&mut self, timeout: Duration) -> Result<bool, BusError> {
        wait_on(
            &mut self.state_listener,
            &self.node,
            &self.names.state,
            timeout,
        )
    }

    /// Whether a command server (scomberd) is attached.
    pub fn daemon_attached(&mut self) -> Result<bool, BusError> {
        self.commands()?.daemon_attached()
    }

    /// Whether a state publisher is attached.
    pub fn state_publishers(&self) -> usize {
        self.state.publishers()
    }

    /// Sends `request` and waits up to `timeout` for the reply (see
    /// [`CommandBus::send_command`]).
    pub fn send_command(
        &mut self,
        request: &CommandRequest,
        timeout: Duration,
    ) -> Result<CommandReply, BusError> {
        self.commands()?.send_command(request, timeout)
    }
}

/// Waits on the wake-up listener of event service `name` (attached to `node` into `slot` on
/// the first call) at most `timeout`, collecting every pending wake-up; `true` if woken.
fn wait_on<S: Service>(
    slot: &mut WakeUp<S>,
    node: &Node<S>,
    name: &str,
    timeout: Duration,
) -> Result<bool, BusError> {
    if slot.is_none() {
        let service = node::open_event::<S>(node, name)?;
        let listener = node::listener(&service, name)?;
        *slot = Some((listener, service));
    }
    let Some((listener, _)) = slot.as_ref() else {
        return Ok(false);
    };
    let mut woken = false;
    // (A zero timeout must not reach `timed_wait`: the underlying wait may treat it as
    // "forever".)
    let result = if timeout.is_zero() {
        listener.try_wait(|_| woken = true)
    } else {
        listener.timed_wait(|_| woken = true, timeout)
    };
    result.map_err(|e| BusError::Receive {
        service: name.to_string(),
        detail: format!("{e:?}"),
    })?;
    Ok(woken)
}

/// An operator command's side of the bus: the command service only. A command never opens the
/// state or event services, so it gets through however many monitors hold their slots.
pub struct CommandBus<S: Service> {
    names: ServiceNames,
    client: CommandClient<S>,
    service: CommandService<S>,
    requests_sent: u64,
    _node: Node<S>,
}

impl<S: Service> CommandBus<S> {
    /// Attaches a command client to `<prefix>/command` (creating the service if no daemon has
    /// yet).
    pub fn open(prefix: &str, node_name: &str) -> Result<Self, BusError> {
        let names = ServiceNames::new(prefix)?;
        let node = node::create_node::<S>(node_name)?;
        let service = node::open_command::<S>(&node, &names.command)?;
        let client = node::command_client(&service, &names.command)?;
        Ok(CommandBus {
            names,
            client,
            service,
            requests_sent: 0,
            _node: node,
        })
    }

    /// Whether a command server (scomberd) is attached.
    pub fn daemon_attached(&mut self) -> Result<bool, BusError> {
        Ok(self.service.dynamic_config().number_of_servers() > 0)
    }

    /// Sends `request` (stamped now, next client sequence) and waits up to `timeout` for the
    /// reply. Returns [`BusError::NoDaemon`] at once when no server is attached.
    pub fn send_command(
        &mut self,
        request: &CommandRequest,
        timeout: Duration,
    ) -> Result<CommandReply, BusError> {
        let prefix = self.names.prefix.clone();
        let no_daemon = || BusError::NoDaemon {
            prefix: prefix.clone(),
        };
        if !self.daemon_attached()? {
            return Err(no_daemon());
        }
        let sequence = self.requests_sent + 1;
        let request = CommandRequest {
            sequence,
            stamp_ns: monotonic_ns(),
            ..*request
        };
        let command_name = self.names.command.clone();
        let pending = self.client.send_copy(request).map_err(|e| BusError::Send {
            service: command_name.clone(),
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
                        service: command_name.clone(),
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
                    None => Err(BusError::Dropped { prefix }),
                };
            }
            if Instant::now() >= deadline {
                return Err(BusError::Timeout {
                    prefix,
                    timeout_ms: timeout.as_millis() as u64,
                });
            }
            std::thread::sleep(REPLY_POLL);
        }
    }
}
