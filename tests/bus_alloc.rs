//! What the control loop's bus calls allocate in steady state (the rig's counting global allocator,
//! armed on the publishing thread only): polling the IMU and the command server, nothing; publishing a
//! sample, exactly one small allocation, which is iceoryx2 0.10's own: `Publisher::loan_uninit`
//! wraps every loaned chunk in a reference-counted shared state (`ChunkMutSharedState::new`,
//! an `Rc` of 48 bytes, freed when the sample is sent). Anything beyond that is ours and fails
//! this test. Waiting for the IMU wake-up (`loop.wake = "imu_event"`), timed out or woken, and
//! collecting the wake-ups: nothing.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use std::time::Duration;

use scomber_daemon::bus::daemon_side::DaemonBus;
use scomber_daemon::bus::messages::{Event, ImuSample, VehicleState};
use scomber_daemon::bus::{ImuPublisherBus, Ipc};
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

#[test]
fn waiting_for_the_imu_wake_up_does_not_allocate() {
    let prefix = format!("scomber-alloc-wake-{}", std::process::id());
    let mut bus = DaemonBus::<Ipc>::open(&prefix, "alloc-wake-daemon").unwrap();
    bus.attach_imu_listener().unwrap();
    let mut imu = ImuPublisherBus::<Ipc>::open(&prefix, "alloc-wake-imu").unwrap();
    let sample = ImuSample::new(1, 0.0, 0.0, true);
    for _ in 0..20 {
        imu.publish(&sample).unwrap();
        bus.wait_imu(Duration::from_millis(100)).unwrap();
        bus.latest_imu().unwrap();
        bus.wait_imu(Duration::from_micros(50)).unwrap();
    }
    // Woken: a wake-up is pending each time (published outside the counted closure).
    let mut woken = 0;
    let mut allocations = 0;
    for _ in 0..200 {
        imu.publish(&sample).unwrap();
        let (n, a) = count(|| {
            let n = bus.wait_imu(Duration::from_millis(100)).unwrap();
            bus.latest_imu().unwrap();
            n
        });
        woken += u64::from(n > 0);
        allocations += a;
    }
    // Timed out: nothing pending.
    let (timeouts, timed_out_allocations) = count(|| {
        (0..200)
            .map(|_| bus.wait_imu(Duration::from_micros(20)).unwrap())
            .filter(|n| *n == 0)
            .count()
    });
    assert_eq!(woken, 200, "every published sample's wake-up was collected");
    assert_eq!(timeouts, 200, "nothing pending: every wait timed out");
    assert_eq!(
        (allocations, timed_out_allocations),
        (0, 0),
        "allocations in 200 woken and 200 timed-out waits"
    );
}
