//! Monitors do no harm: eight monitors that never read, a reference monitor
//! that reads everything and one monitor attaching and leaving a hundred times (thirty over
//! shared memory) leave the
//! publisher's sequence numbers gap-free, every publish delivered to every attached monitor
//! (full queues lose their *oldest* sample instead of holding the publisher back), and the
//! counts of attached ports exact. Counts and sequence numbers only, no timings.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use std::sync::atomic::{AtomicUsize, Ordering};

use scomber_daemon::bus::services::{EVENTS_QOS, STATE_QOS};
use scomber_daemon::bus::{DaemonBus, Event, EventKind, Ipc, Local, MonitorBus, VehicleState};

fn unique_prefix(test: &str) -> String {
    static N: AtomicUsize = AtomicUsize::new(0);
    format!(
        "scomber-test-{}-{test}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    )
}

const IDLE_MONITORS: usize = 8;
const PUBLISHES_PER_CYCLE: u64 = 3;

fn monitors_do_no_harm<S: iceoryx2::service::Service>(prefix: &str, churn_cycles: u64) {
    let mut daemon = DaemonBus::<S>::open(prefix, "daemon").expect("daemon opens");
    let mut idle: Vec<MonitorBus<S>> = (0..IDLE_MONITORS)
        .map(|i| MonitorBus::<S>::open(prefix, &format!("idle-{i}")).expect("monitor opens"))
        .collect();
    let mut reference = MonitorBus::<S>::open(prefix, "reference").expect("monitor opens");
    let attached = IDLE_MONITORS + 1;
    assert_eq!(daemon.state_subscribers(), attached);

    let mut published_states = 0u64;
    let mut published_events = 0u64;
    let mut reference_states = Vec::new();
    let mut reference_events = Vec::new();
    let mut churn_saw = Vec::new();
    let mut publish = |daemon: &mut DaemonBus<S>, expected_receivers: usize| {
        published_states += 1;
        let p = daemon
            .publish_state(&VehicleState {
                loop_count: published_states,
                ..VehicleState::unknown()
            })
            .expect("publish never fails");
        assert_eq!(p.sequence, published_states, "gap-free sequence");
        assert_eq!(
            p.receivers, expected_receivers,
            "delivered to every monitor"
        );
        published_states
    };

    for cycle in 0..churn_cycles {
        let mut churn =
            MonitorBus::<S>::open(prefix, &format!("churn-{cycle}")).expect("monitor opens");
        assert_eq!(daemon.state_subscribers(), attached + 1);
        for _ in 0..PUBLISHES_PER_CYCLE {
            publish(&mut daemon, attached + 1);
        }
        published_events += 1;
        let e = daemon
            .publish_event(&Event::new(cycle, EventKind::WaypointReached, 0, 1))
            .expect("publish event");
        assert_eq!((e.sequence, e.receivers), (published_events, attached + 1));
        // The churning monitor reads, then leaves mid-stream.
        let newest = churn.latest_state().expect("receive").expect("a state");
        churn_saw.push(newest.sequence);
        drop(churn);
        assert_eq!(daemon.state_subscribers(), attached);
        publish(&mut daemon, attached);
        reference_states.extend(
            reference
                .states()
                .expect("receive")
                .iter()
                .map(|s| s.sequence),
        );
        reference_events.extend(
            reference
                .events()
                .expect("receive")
                .iter()
                .map(|e| e.sequence),
        );
    }

    let total = churn_cycles * (PUBLISHES_PER_CYCLE + 1);
    assert_eq!(published_states, total);
    assert_eq!(daemon.stats().states_published, total);
    assert_eq!(daemon.stats().events_published, churn_cycles);
    assert_eq!(
        reference_states,
        (1..=total).collect::<Vec<_>>(),
        "reader saw every state"
    );
    assert_eq!(reference_events, (1..=churn_cycles).collect::<Vec<_>>());
    // Each churning monitor saw the newest state at the time it read.
    for (cycle, seen) in churn_saw.iter().enumerate() {
        assert_eq!(
            *seen,
            cycle as u64 * (PUBLISHES_PER_CYCLE + 1) + PUBLISHES_PER_CYCLE
        );
    }
    // Idle monitors never read: their queues hold the newest samples, the oldest were dropped.
    let keep = STATE_QOS.subscriber_buffer as u64;
    let keep_events = (EVENTS_QOS.subscriber_buffer as u64).min(churn_cycles);
    for monitor in &mut idle {
        let seqs: Vec<u64> = monitor
            .states()
            .expect("receive")
            .iter()
            .map(|s| s.sequence)
            .collect();
        assert_eq!(seqs, (total - keep + 1..=total).collect::<Vec<_>>());
        let events: Vec<u64> = monitor
            .events()
            .expect("receive")
            .iter()
            .map(|e| e.sequence)
            .collect();
        assert_eq!(
            events,
            (churn_cycles - keep_events + 1..=churn_cycles).collect::<Vec<_>>()
        );
    }
    drop(idle);
    assert_eq!(daemon.state_subscribers(), 1);
}

#[test]
fn monitors_do_no_harm_in_process() {
    monitors_do_no_harm::<Local>(&unique_prefix("harm-local"), 100);
}

#[test]
fn monitors_do_no_harm_over_shared_memory() {
    // The same over shared memory with fewer attach/leave cycles (each opens a node and two
    // services in shared memory: the hundred run in process above).
    monitors_do_no_harm::<Ipc>(&unique_prefix("harm-ipc"), 30);
}
