//! The daemon's bus endpoints: reads IMU samples, publishes state and events (each followed by
//! a wake-up on the event service of the same name), serves commands. Nothing here blocks.
//!
//! [`DaemonInputs`] (IMU subscriber, command server) and [`DaemonOutputs`] (state and event
//! publishers) each have their own node. scomberd keeps both on its real-time control thread:
//! polling allocates nothing, and the small shared state iceoryx2 0.10 allocates for every
//! sample it loans comes from that thread's pool (`service::rt_alloc`). [`DaemonBus`] holds
//! both (tools, tests, fake daemons).
//!
//! The inputs can also wait, with a timeout, for the IMU publisher's wake-up on the
//! `<prefix>/imu` event service ([`DaemonInputs::attach_imu_listener`],
//! [`DaemonInputs::wait_imu`]): scomberd's `loop.wake = "imu_event"`. The wait allocates nothing.

use core::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::{FileDescriptorBased, Node};
use iceoryx2::service::Service;
use iceoryx2::service::port_factory::PortFactory as _;
use iceoryx2::service::port_factory::event::PortFactory as EventFactory;

pub use super::endpoint::Published;
use super::endpoint::{TopicPublisher, TopicSubscriber};
use super::error::BusError;
use super::messages::{CommandReply, CommandRequest, Event, ImuSample, PositionFix, VehicleState};
use super::node::{self, CommandServer, CommandService};
use super::services::{EVENTS_QOS, IMU_QOS, POSITION_FIX_QOS, STATE_QOS, ServiceNames};

/// Counters of a [`DaemonBus`] since it was opened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DaemonBusStats {
    pub imu_received: u64,
    pub position_fixes_received: u64,
    pub states_published: u64,
    pub events_published: u64,
    pub commands_served: u64,
    /// Replies that could not be sent (the client went away first).
    pub replies_failed: u64,
}

/// The daemon's inputs: the IMU and position-fix subscribers and the command server.
pub struct DaemonInputs<S: Service> {
    names: ServiceNames,
    imu: TopicSubscriber<S, ImuSample>,
    /// The newest IMU sample drained and not yet handed out.
    held_imu: Option<ImuSample>,
    imu_listener: Option<ImuListener<S>>,
    position_fix: TopicSubscriber<S, PositionFix>,
    server: CommandServer<S>,
    command_service: CommandService<S>,
    stats: DaemonBusStats,
    node: Node<S>,
}

/// The IMU wake-up listener and its socket's descriptor.
struct ImuListener<S: Service> {
    fd: i32,
    listener: Listener<S>,
    _service: EventFactory<S>,
}

/// The daemon's outputs: the state and event publishers and their wake-ups.
pub struct DaemonOutputs<S: Service> {
    state: TopicPublisher<S, VehicleState>,
    state_notifier: Notifier<S>,
    _state_wakeup: EventFactory<S>,
    events: TopicPublisher<S, Event>,
    events_notifier: Notifier<S>,
    _events_wakeup: EventFactory<S>,
    stats: DaemonBusStats,
    _node: Node<S>,
}

/// scomberd's whole side of the bus on one thread.
pub struct DaemonBus<S: Service> {
    inputs: DaemonInputs<S>,
    outputs: DaemonOutputs<S>,
}

impl<S: Service> DaemonBus<S> {
    /// Opens all services under `prefix` and creates the daemon's ports. Fails with
    /// [`BusError::Port`] if another daemon already serves commands on this prefix.
    pub fn open(prefix: &str, node_name: &str) -> Result<Self, BusError> {
        let inputs = DaemonInputs::open(prefix, node_name)?;
        let outputs = DaemonOutputs::open(prefix, node_name)?;
        Ok(DaemonBus { inputs, outputs })
    }

    pub fn names(&self) -> &ServiceNames {
        &self.inputs.names
    }

    pub fn stats(&self) -> DaemonBusStats {
        let (i, o) = (self.inputs.stats, self.outputs.stats);
        DaemonBusStats {
            states_published: o.states_published,
            events_published: o.events_published,
            ..i
        }
    }

    /// See [`DaemonInputs::latest_imu`].
    pub fn latest_imu(&mut self) -> Result<Option<ImuSample>, BusError> {
        self.inputs.latest_imu()
    }

    /// See [`DaemonInputs::attach_imu_listener`].
    pub fn attach_imu_listener(&mut self) -> Result<(), BusError>
    where
        Listener<S>: FileDescriptorBased,
    {
        self.inputs.attach_imu_listener()
    }

    /// See [`DaemonInputs::wait_imu`].
    pub fn wait_imu(&self, timeout: Duration) -> Result<u64, BusError> {
        self.inputs.wait_imu(timeout)
    }

    /// See [`DaemonInputs::drain_position_fixes`].
    pub fn drain_position_fixes(&mut self, f: impl FnMut(PositionFix)) -> Result<usize, BusError> {
        self.inputs.drain_position_fixes(f)
    }

    /// See [`DaemonOutputs::publish_state`].
    pub fn publish_state(&mut self, state: &VehicleState) -> Result<Published, BusError> {
        self.outputs.publish_state(state)
    }

    /// See [`DaemonOutputs::publish_event`].
    pub fn publish_event(&mut self, event: &Event) -> Result<Published, BusError> {
        self.outputs.publish_event(event)
    }

    /// See [`DaemonInputs::serve_commands`].
    pub fn serve_commands(
        &mut self,
        f: impl FnMut(&CommandRequest) -> CommandReply,
    ) -> Result<usize, BusError> {
        self.inputs.serve_commands(f)
    }

    pub fn state_subscribers(&self) -> usize {
        self.outputs.state_subscribers()
    }

    pub fn event_subscribers(&self) -> usize {
        self.outputs.event_subscribers()
    }

    pub fn imu_publishers(&self) -> usize {
        self.inputs.imu_publishers()
    }

    pub fn command_clients(&self) -> usize {
        self.inputs.command_clients()
    }

    /// See [`DaemonInputs::cleanup_dead_nodes`].
    pub fn cleanup_dead_nodes(&self) -> iceoryx2::node::CleanupState {
        self.inputs.cleanup_dead_nodes()
    }
}

impl<S: Service> DaemonInputs<S> {
    /// Opens the IMU, position-fix and command services under `prefix` with a node of its own.
    /// Fails with [`BusError::Port`] if another daemon already serves commands on this prefix.
    pub fn open(prefix: &str, node_name: &str) -> Result<Self, BusError> {
        let names = ServiceNames::new(prefix)?;
        let node = node::create_node::<S>(node_name)?;
        let imu = TopicSubscriber::open(&node, &names.imu, &IMU_QOS)?;
        let position_fix = TopicSubscriber::open(&node, &names.position_fix, &POSITION_FIX_QOS)?;
        let command_service = node::open_command::<S>(&node, &names.command)?;
        Ok(DaemonInputs {
            imu,
            held_imu: None,
            imu_listener: None,
            position_fix,
            server: node::command_server(&command_service, &names.command)?,
            command_service,
            stats: DaemonBusStats::default(),
            names,
            node,
        })
    }

    pub fn stats(&self) -> DaemonBusStats {
        self.stats
    }

    /// Drains the IMU queue and returns the newest sample (by order of arrival), or `None` if
    /// nothing arrived since the last call.
    pub fn latest_imu(&mut self) -> Result<Option<ImuSample>, BusError> {
        self.poll_imu()?;
        Ok(self.held_imu.take())
    }

    /// Drains the IMU queue and keeps the newest sample for the next [`Self::latest_imu`];
    /// returns it (or the one still kept from an earlier poll), `None` if there is none.
    pub fn poll_imu(&mut self) -> Result<Option<&ImuSample>, BusError> {
        let mut newest = None;
        let received = self.imu.drain(|sample| newest = Some(sample))?;
        self.stats.imu_received += received as u64;
        if newest.is_some() {
            self.held_imu = newest;
        }
        Ok(self.held_imu.as_ref())
    }

    /// Attaches a listener to the `<prefix>/imu` event service (idempotent); from then on
    /// [`Self::wait_imu`] returns on an IMU publisher's wake-up.
    pub fn attach_imu_listener(&mut self) -> Result<(), BusError>
    where
        Listener<S>: FileDescriptorBased,
    {
        if self.imu_listener.is_none() {
            let service = node::open_event::<S>(&self.node, &self.names.imu)?;
            let listener = node::listener(&service, &self.names.imu)?;
            // SAFETY: only reads the descriptor's number; the listener owns it and lives in
            // `self` as long as the number is used.
            let fd = unsafe { listener.file_descriptor().native_handle() };
            self.imu_listener = Some(ImuListener {
                fd,
                listener,
                _service: service,
            });
        }
        Ok(())
    }

    /// Waits at most `timeout` for an IMU wake-up, then collects every pending one (they
    /// coalesce); returns how many were collected (0: the timeout or a signal). The wait is a
    /// `ppoll` on the listener's socket: an hrtimer, so the thread's timer slack and scheduling
    /// class apply as to `clock_nanosleep` (iceoryx2's own `timed_wait` sets `SO_RCVTIMEO`,
    /// rounded to scheduler ticks, and a zero timeout blocks forever). Without a listener
    /// attached it sleeps `timeout`. Allocates nothing.
    pub fn wait_imu(&self, timeout: Duration) -> Result<u64, BusError> {
        let Some(imu) = &self.imu_listener else {
            std::thread::sleep(timeout);
            return Ok(0);
        };
        let mut fds = libc::pollfd {
            fd: imu.fd,
            events: libc::POLLIN,
            revents: 0,
        };
        let ts = libc::timespec {
            tv_sec: timeout.as_secs() as libc::time_t,
            tv_nsec: libc::c_long::from(timeout.subsec_nanos() as i32),
        };
        // SAFETY: one valid pollfd and a valid timespec for the call's duration; no sigmask.
        let ready = unsafe { libc::ppoll(&mut fds, 1, &ts, core::ptr::null()) };
        if ready == 0 {
            return Ok(0);
        }
        if ready < 0 {
            let e = std::io::Error::last_os_error();
            if e.kind() == std::io::ErrorKind::Interrupted {
                return Ok(0);
            }
            return Err(BusError::Receive {
                service: self.names.imu.clone(),
                detail: format!("IMU wake-up listener: ppoll: {e}"),
            });
        }
        imu.listener
            .try_wait(|_| {})
            .map_err(|e| BusError::Receive {
                service: self.names.imu.clone(),
                detail: format!("IMU wake-up listener: {e:?}"),
            })
    }

    /// Hands every position fix received since the last call to `f`, oldest first (fixes from
    /// several sources interleave by arrival); returns how many.
    pub fn drain_position_fixes(&mut self, f: impl FnMut(PositionFix)) -> Result<usize, BusError> {
        let received = self.position_fix.drain(f)?;
        self.stats.position_fixes_received += received as u64;
        Ok(received)
    }

    /// Answers every pending command with `f` (non-blocking). The reply's `sequence` is set to
    /// the request's. Returns how many requests were answered.
    pub fn serve_commands(
        &mut self,
        mut f: impl FnMut(&CommandRequest) -> CommandReply,
    ) -> Result<usize, BusError> {
        let mut served = 0;
        loop {
            let active = match self.server.receive() {
                Ok(Some(active)) => active,
                Ok(None) => return Ok(served),
                Err(e) => {
                    return Err(BusError::Receive {
                        service: self.names.command.clone(),
                        detail: format!("{e:?}"),
                    });
                }
            };
            let request = *active.payload();
            let reply = CommandReply {
                sequence: request.sequence,
                ..f(&request)
            };
            served += 1;
            self.stats.commands_served += 1;
            if let Err(e) = active.send_copy(reply) {
                self.stats.replies_failed += 1;
                tracing::warn!(error = ?e, "could not send a command reply");
            }
        }
    }

    /// Publishers attached to the IMU service.
    pub fn imu_publishers(&self) -> usize {
        self.imu.publishers()
    }

    /// Command clients attached.
    pub fn command_clients(&self) -> usize {
        self.command_service.dynamic_config().number_of_clients()
    }

    /// Removes resources of dead nodes (e.g. a monitor killed mid-read). It allocates a lot
    /// (iceoryx2 lists the node directory): keep it off the real-time thread.
    pub fn cleanup_dead_nodes(&self) -> iceoryx2::node::CleanupState {
        self.node.try_cleanup_dead_nodes()
    }
}

impl<S: Service> DaemonOutputs<S> {
    /// Opens the state and event services under `prefix` with a node of its own.
    pub fn open(prefix: &str, node_name: &str) -> Result<Self, BusError> {
        let names = ServiceNames::new(prefix)?;
        let node = node::create_node::<S>(node_name)?;
        let state = TopicPublisher::open(&node, &names.state, &STATE_QOS)?;
        let state_wakeup = node::open_event::<S>(&node, &names.state)?;
        let events = TopicPublisher::open(&node, &names.events, &EVENTS_QOS)?;
        let events_wakeup = node::open_event::<S>(&node, &names.events)?;
        Ok(DaemonOutputs {
            state,
            state_notifier: node::notifier(&state_wakeup, &names.state)?,
            _state_wakeup: state_wakeup,
            events,
            events_notifier: node::notifier(&events_wakeup, &names.events)?,
            _events_wakeup: events_wakeup,
            stats: DaemonBusStats::default(),
            _node: node,
        })
    }

    pub fn stats(&self) -> DaemonBusStats {
        self.stats
    }

    /// Publishes `state` with the next state sequence number (`state.sequence` is ignored) and
    /// wakes the state listeners (monitors that sleep until a state arrives; with none
    /// attached the notification costs no system call).
    pub fn publish_state(&mut self, state: &VehicleState) -> Result<Published, BusError> {
        // First hand the event history to monitors that attached since the last event
        // (iceoryx2 delivers history when a publisher updates its connections; cheap if none),
        // so a monitor that sees its first state also has the recent events.
        if let Err(e) = self.events.update_connections() {
            tracing::debug!(error = ?e, "event publisher could not reach a new subscriber");
        }
        let published = self.state.publish(*state)?;
        self.stats.states_published = published.sequence;
        if let Err(e) = self.state_notifier.notify() {
            tracing::debug!(error = ?e, "state wake-up notification failed");
        }
        Ok(published)
    }

    /// Publishes `event` with the next event sequence number and wakes event listeners.
    pub fn publish_event(&mut self, event: &Event) -> Result<Published, BusError> {
        let published = self.events.publish(*event)?;
        self.stats.events_published = published.sequence;
        if let Err(e) = self.events_notifier.notify() {
            tracing::debug!(error = ?e, "event wake-up notification failed");
        }
        Ok(published)
    }

    /// Subscribers attached to the state service (monitors, including dead ones not yet cleaned).
    pub fn state_subscribers(&self) -> usize {
        self.state.subscribers()
    }

    /// Subscribers attached to the events service.
    pub fn event_subscribers(&self) -> usize {
        self.events.subscribers()
    }
}
