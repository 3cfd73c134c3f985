//! What the control loop's bus calls allocate in steady state (the rig's counting global allocator,
//! armed on the publishing thread only): polling the IMU and the command server, nothing; publishing a
//! sample, exactly one small allocation, which is iceoryx2 0.10's own: `Publisher::loan_uninit`
//! wraps every loaned chunk in a reference-counted shared state (`ChunkMutSharedState::new`,
//! an `Rc` of 48 bytes, freed when the sample is sent). Anything beyond that is ours and fails
//! this test.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use scomber_daemon::bus::daemon_side::DaemonBus;
use scomber_daemon::bus::messages::{Event, VehicleState};
use scomber_daemon::vocabulary::Mode;

use scomber_rig::alloc::{CountingAlloc, count};

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

#[test]
fn state_and_event_publishing_do_not_allocate() {
    let prefix = format!("scomber-alloc-{}", std::process::id());
    let mut bus =
        DaemonBus::<iceoryx2::service::ipc::Service>::open(&prefix, "alloc-test").unwrap();
    let state = VehicleState::unknown();
    for _ in 0..100 {
        bus.publish_state(&state).unwrap();
        bus.latest_imu().unwrap();
        bus.serve_commands(|_| unreachable!("no client")).unwrap();
    }
    let (_, states) = count(|| {
        for _ in 0..1000 {
            bus.publish_state(&state).unwrap();
        }
    });
    let (_, polls) = count(|| {
        for _ in 0..1000 {
            bus.latest_imu().unwrap();
            bus.serve_commands(|_| unreachable!("no client")).unwrap();
        }
    });
    let event = Event::mode_changed(1, Mode::Idle, Mode::HeadingHold);
    let (_, events) = count(|| {
        for _ in 0..100 {
            bus.publish_event(&event).unwrap();
        }
    });
    assert_eq!(
        (states, polls, events),
        (1000, 0, 100),
        "allocations: (1000 states, 1000 polls, 100 events); expected one iceoryx2 loan each"
    );
}
