//! The publisher thread: takes vehicle states and events from the control thread over a bounded
//! channel and publishes them on the bus.
//!
//! It exists so that the real-time control thread never allocates: iceoryx2 0.10 allocates a
//! small shared state for every sample it loans (`Publisher::loan_uninit`), so publishing is
//! done here, with this thread's own node and ports. The channel is array-backed (a send never
//! allocates) and the control thread never waits on it: if the publisher falls behind by more
//! than [`CAPACITY`] messages, the newest are dropped and counted (monitors see a sequence gap).
//! States and events keep their order.

use std::sync::mpsc::{self, Receiver, SyncSender, TrySendError};
use std::thread::JoinHandle;

use iceoryx2::service::Service;

use crate::bus::daemon_side::DaemonOutputs;
use crate::bus::error::BusError;
use crate::bus::messages::{Event, VehicleState};

/// Messages the control thread may have queued before the publisher takes them.
pub const CAPACITY: usize = 64;

/// One thing to publish.
#[derive(Debug, Clone, Copy)]
#[allow(
    clippy::large_enum_variant,
    reason = "sent by value through the array-backed channel: boxing the state would allocate on the control thread"
)]
pub enum Outgoing {
    State(VehicleState),
    Event(Event),
}

/// The running publisher thread (the control thread's handle to it).
pub struct PublisherThread {
    tx: Option<SyncSender<Outgoing>>,
    thread: Option<JoinHandle<()>>,
    dropped: u64,
}

impl PublisherThread {
    /// Opens the daemon's outputs under `prefix` on a new thread; returns once they are open.
    pub fn start<S: Service + 'static>(
        prefix: &str,
        node_name: &str,
    ) -> Result<PublisherThread, BusError> {
        let (tx, rx) = mpsc::sync_channel::<Outgoing>(CAPACITY);
        let (opened_tx, opened_rx) = mpsc::sync_channel::<Result<(), BusError>>(1);
        let (prefix, node_name) = (prefix.to_string(), node_name.to_string());
        let thread = std::thread::Builder::new()
            .name("scomber-publish".into())
            .spawn(
                move || match DaemonOutputs::<S>::open(&prefix, &node_name) {
                    Ok(outputs) => {
                        let _ = opened_tx.send(Ok(()));
                        publish_until_closed(outputs, rx);
                    }
                    Err(e) => {
                        let _ = opened_tx.send(Err(e));
                    }
                },
            )
            .map_err(|e| BusError::Node {
                name: "scomber-publish".into(),
                detail: format!("cannot start the publisher thread: {e}"),
            })?;
        match opened_rx.recv() {
            Ok(Ok(())) => Ok(PublisherThread {
                tx: Some(tx),
                thread: Some(thread),
                dropped: 0,
            }),
            Ok(Err(e)) => {
                let _ = thread.join();
                Err(e)
            }
            Err(_) => {
                let _ = thread.join();
                Err(BusError::Node {
                    name: "scomber-publish".into(),
                    detail: "the publisher thread ended while opening the bus".into(),
                })
            }
        }
    }

    /// Hands `message` over without waiting and without allocating.
    pub fn send(&mut self, message: Outgoing) {
        let Some(tx) = &self.tx else { return };
        match tx.try_send(message) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => {
                self.dropped += 1;
                if self.dropped.is_power_of_two() {
                    tracing::warn!(
                        dropped = self.dropped,
                        "publisher thread behind: bus messages dropped"
                    );
                }
            }
            Err(TrySendError::Disconnected(_)) => {
                tracing::error!("publisher thread gone: nothing more is published");
                self.tx = None;
            }
        }
    }

    /// Messages dropped because the publisher was behind.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Publishes everything queued, then ends the thread.
    pub fn finish(&mut self) {
        self.tx = None;
        if let Some(thread) = self.thread.take()
            && thread.join().is_err()
        {
            tracing::error!("publisher thread panicked");
        }
    }
}

impl Drop for PublisherThread {
    fn drop(&mut self) {
        self.finish();
    }
}

fn publish_until_closed<S: Service>(mut outputs: DaemonOutputs<S>, rx: Receiver<Outgoing>) {
    let mut failures = 0u64;
    while let Ok(message) = rx.recv() {
        let result = match message {
            Outgoing::State(state) => outputs.publish_state(&state),
            Outgoing::Event(event) => outputs.publish_event(&event),
        };
        if let Err(e) = result {
            failures += 1;
            if failures.is_power_of_two() {
                tracing::warn!(failures, "bus publish failed: {e}");
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bus::client_side::MonitorBus;
    use crate::vocabulary::Mode;

    #[test]
    fn states_and_events_reach_a_monitor_in_order_and_finish_flushes() {
        type S = iceoryx2::service::local::Service;
        let prefix = format!("scomber-pubthread-{}", std::process::id());
        let mut monitor = MonitorBus::<S>::open(&prefix, "monitor").unwrap();
        let mut publisher = PublisherThread::start::<S>(&prefix, "scomberd").unwrap();
        for k in 0..5u64 {
            publisher.send(Outgoing::State(VehicleState {
                stamp_ns: k,
                ..VehicleState::unknown()
            }));
        }
        publisher.send(Outgoing::Event(Event::mode_changed(
            9,
            Mode::Idle,
            Mode::HeadingHold,
        )));
        let (mut states, mut events) = (Vec::new(), Vec::new());
        for _ in 0..500 {
            states.extend(monitor.states().unwrap());
            events.extend(monitor.events().unwrap());
            if states.len() >= 5 && !events.is_empty() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        publisher.finish();
        assert_eq!(publisher.dropped(), 0);
        let stamps: Vec<u64> = states.iter().map(|s| s.stamp_ns).collect();
        let sequences: Vec<u64> = states.iter().map(|s| s.sequence).collect();
        assert_eq!(stamps, [0, 1, 2, 3, 4], "every state, in order");
        assert_eq!(sequences, [1, 2, 3, 4, 5]);
        assert_eq!(events.len(), 1);
        // After finish, sends are ignored, not a panic.
        publisher.send(Outgoing::State(VehicleState::unknown()));
    }
}
