//! What the gateway sends, and when: the newest state once per state period, every event.
//!
//! Plain state stepped with what the bus delivered and the monotonic time; the shell publishes
//! the [`Outgoing`] messages it returns. A state that arrives between two sends waits for the
//! next one (so the newest state always reaches shore, even if the daemon then falls silent).

use scomber_daemon::bus::{Event, VehicleState};
use scomber_daemon::ctl::{schema, view};
use serde_json::Value;

/// Which topic a message goes to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topic {
    State,
    Events,
}

/// One message to publish: its topic and its JSON object (the recorded form).
#[derive(Debug, Clone, PartialEq)]
pub struct Outgoing {
    pub topic: Topic,
    pub json: Value,
}

/// The forwarding decisions of one gateway.
#[derive(Debug, Clone)]
pub struct Forwarder {
    period_ns: u64,
    last_sent_ns: Option<u64>,
    pending: Option<VehicleState>,
    /// States received but never sent (superseded within a period).
    pub states_dropped: u64,
}

impl Forwarder {
    /// Forwards states at `state_rate_hz` (> 0, finite; at most one per `1 / rate` s).
    pub fn new(state_rate_hz: f64) -> Self {
        Forwarder {
            period_ns: (1e9 / state_rate_hz).round() as u64,
            last_sent_ns: None,
            pending: None,
            states_dropped: 0,
        }
    }

    /// The state period, ns.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// Takes what the bus delivered since the last call at `now_ns` (monotonic) and returns
    /// what to publish now, events first in their order, then at most one state.
    pub fn step(
        &mut self,
        now_ns: u64,
        states: &[VehicleState],
        events: &[Event],
    ) -> Vec<Outgoing> {
        let mut out: Vec<Outgoing> = events
            .iter()
            .map(|e| Outgoing {
                topic: Topic::Events,
                json: schema::recorded(&view::event_json(e)),
            })
            .collect();
        if let Some(newest) = states.last() {
            let superseded = states.len() as u64 - 1 + u64::from(self.pending.is_some());
            self.states_dropped += superseded;
            self.pending = Some(*newest);
        }
        let due = self
            .last_sent_ns
            .is_none_or(|t| now_ns.saturating_sub(t) >= self.period_ns);
        if due && let Some(state) = self.pending.take() {
            self.last_sent_ns = Some(now_ns);
            out.push(Outgoing {
                topic: Topic::State,
                json: schema::recorded(&view::state_json(&state)),
            });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scomber_daemon::bus::EventKind;

    const MS: u64 = 1_000_000;

    fn state(sequence: u64) -> VehicleState {
        VehicleState {
            sequence,
            stamp_ns: sequence * 20 * MS,
            ..VehicleState::unknown()
        }
    }

    fn sequences(out: &[Outgoing]) -> Vec<u64> {
        out.iter()
            .filter(|o| o.topic == Topic::State)
            .map(|o| o.json["sequence"].as_u64().unwrap())
            .collect()
    }

    #[test]
    fn states_go_out_at_the_rate_newest_first_and_none_is_held_back() {
        let mut f = Forwarder::new(10.0);
        assert_eq!(f.period_ns(), 100 * MS);
        // 50 Hz in, 10 Hz out: the newest of each period.
        let mut sent = Vec::new();
        for k in 1..=50u64 {
            sent.extend(sequences(&f.step(k * 20 * MS, &[state(k)], &[])));
        }
        assert_eq!(sent, vec![1, 6, 11, 16, 21, 26, 31, 36, 41, 46]);
        assert_eq!(f.states_dropped, 39);
        // The daemon stops publishing: its newest state still goes out when due, once.
        assert_eq!(sequences(&f.step(1100 * MS, &[], &[])), vec![50]);
        assert!(f.step(1300 * MS, &[], &[]).is_empty());
    }

    #[test]
    fn a_pending_state_is_sent_when_its_period_comes() {
        let mut f = Forwarder::new(10.0);
        assert_eq!(sequences(&f.step(0, &[state(1)], &[])), vec![1]);
        assert_eq!(
            sequences(&f.step(10 * MS, &[state(2), state(3)], &[])),
            Vec::<u64>::new()
        );
        assert_eq!(sequences(&f.step(100 * MS, &[], &[])), vec![3]);
        assert_eq!(f.states_dropped, 1);
    }

    #[test]
    fn every_event_goes_out_in_order_as_the_recording_has_it() {
        let mut f = Forwarder::new(1.0);
        let events: Vec<Event> = (0..5)
            .map(|k| Event {
                sequence: k + 1,
                ..Event::new(k * MS, EventKind::ModeChanged, 0, 1)
            })
            .collect();
        let out = f.step(0, &[], &events);
        assert_eq!(out.len(), 5);
        for (k, o) in out.iter().enumerate() {
            assert_eq!(o.topic, Topic::Events);
            assert_eq!(o.json["sequence"].as_u64(), Some(k as u64 + 1));
            assert!(
                schema::validate(&schema::event_schema(), &o.json).is_empty(),
                "{}",
                o.json
            );
        }
        let s = f.step(0, &[state(1)], &[]);
        assert!(
            schema::validate(&schema::state_schema(), &s[0].json).is_empty(),
            "{}",
            s[0].json
        );
    }
}
