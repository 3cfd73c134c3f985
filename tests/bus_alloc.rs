//! What the control loop's bus calls allocate in steady state (the rig's counting global
//! allocator, armed on the publishing thread only, in front of scomberd's own allocator):
//! polling the IMU and the command server, nothing; publishing a sample, exactly one small
//! allocation, which is iceoryx2 0.10's own: `Publisher::loan_uninit` wraps every loaned chunk
//! in a reference-counted shared state (`ChunkMutSharedState::new`, an `Rc` of 48 bytes, freed
//! when the sample is sent). On a thread the pool serves (`service::rt_alloc`, as scomberd's
//! control thread), that allocation comes from the pool: no system-allocator call at all.
//! Anything beyond that is ours and fails this test.
//! Waiting for the IMU wake-up (`loop.wake = "imu_event"`), timed out or woken, and collecting
//! the wake-ups: nothing. Waking the monitors that sleep on the state's wake-up: nothing either,
//! once iceoryx2 has connected them.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use std::time::Duration;

use scomber_daemon::bus::MonitorBus;
use scomber_daemon::bus::daemon_side::DaemonBus;
use scomber_daemon::bus::messages::{Event, ImuSample, VehicleState};
use scomber_daemon::bus::{ImuPublisherBus, Ipc};
use scomber_daemon::service::rt_alloc;
use scomber_daemon::vocabulary::Mode;

use scomber_rig::alloc::{CountingAlloc, count};

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

/// (system allocations of 1000 state publishes, of 1000 IMU + command polls, of 100 event
/// publishes) on this thread.
fn allocations(bus: &mut DaemonBus<iceoryx2::service::ipc::Service>) -> (u64, u64, u64) {
    let state = VehicleState::unknown();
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
    (states, polls, events)
}

/// The pool's counters are the process's: tests that read them run one at a time.
static POOL_COUNTERS: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[test]
fn publishing_allocates_one_loan_each_which_the_pool_serves() {
    let _counters = POOL_COUNTERS.lock().unwrap_or_else(|e| e.into_inner());
    let prefix = format!("scomber-alloc-{}", std::process::id());
    let mut bus =
        DaemonBus::<iceoryx2::service::ipc::Service>::open(&prefix, "alloc-test").unwrap();
    for _ in 0..100 {
        bus.publish_state(&VehicleState::unknown()).unwrap();
        bus.latest_imu().unwrap();
        bus.serve_commands(|_| unreachable!("no client")).unwrap();
    }
    assert_eq!(
        allocations(&mut bus),
        (1000, 0, 100),
        "system allocations, unserved thread: (1000 states, 1000 polls, 100 events); expected one iceoryx2 loan each"
    );
    let before = rt_alloc::stats();
    rt_alloc::serve_this_thread();
    let served = allocations(&mut bus);
    rt_alloc::stop_serving_this_thread();
    let after = rt_alloc::stats();
    assert_eq!(
        served,
        (0, 0, 0),
        "system allocations with the pool serving the thread"
    );
    assert_eq!(
        after.pool_allocs - before.pool_allocs,
        1100,
        "one pool block per loan"
    );
    assert_eq!(after.fallbacks, before.fallbacks, "nothing fell back");
    assert_eq!(after.blocks_in_use, 0, "every loan's block was freed");
}

#[test]
fn a_monitor_attaching_costs_one_publish_system_allocations_and_keeps_no_pool_block() {
    let _counters = POOL_COUNTERS.lock().unwrap_or_else(|e| e.into_inner());
    // iceoryx2 connects a new subscriber on the publisher's next send (its connection state is
    // larger than a pool block): on scomberd's control thread that publish calls the system
    // allocator (counted as pool fallbacks, logged by the service's housekeeping); the
    // publishes after it do not, and no pool block stays taken.
    type S = iceoryx2::service::ipc::Service;
    let prefix = format!("scomber-alloc-attach-{}", std::process::id());
    let mut bus = DaemonBus::<S>::open(&prefix, "alloc-attach").unwrap();
    let state = VehicleState::unknown();
    let mut monitors = Vec::new();
    for k in 0..3 {
        monitors.push(MonitorBus::<S>::open(&prefix, &format!("attach-{k}")).unwrap());
        let before = rt_alloc::stats();
        rt_alloc::serve_this_thread();
        let (_, first) = count(|| bus.publish_state(&state).unwrap());
        let (_, steady) = count(|| {
            for _ in 0..100 {
                bus.publish_state(&state).unwrap();
            }
        });
        rt_alloc::stop_serving_this_thread();
        let after = rt_alloc::stats();
        assert!(first > 0, "connecting monitor {k} allocated nothing?");
        assert_eq!(steady, 0, "steady publishes after monitor {k} attached");
        assert_eq!(after.fallbacks - before.fallbacks, first);
        assert_eq!(after.blocks_in_use, 0, "a pool block stayed taken");
    }
    let newest = monitors[2].states().unwrap().last().map(|s| s.sequence);
    assert_eq!(
        newest,
        Some(bus.stats().states_published),
        "the last monitor has the newest state"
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

#[test]
fn waking_monitors_that_sleep_on_the_state_allocates_nothing_once_they_are_connected() {
    let _counters = POOL_COUNTERS.lock().unwrap_or_else(|e| e.into_inner());
    type S = iceoryx2::service::ipc::Service;
    let prefix = format!("scomber-alloc-state-wake-{}", std::process::id());
    let mut bus = DaemonBus::<S>::open(&prefix, "alloc-state-wake").unwrap();
    let state = VehicleState::unknown();
    let mut monitors: Vec<MonitorBus<S>> = (0..3)
        .map(|k| MonitorBus::<S>::open(&prefix, &format!("state-wake-{k}")).unwrap())
        .collect();
    for m in &mut monitors {
        // Attaches the listener; nothing is pending yet.
        assert!(!m.wait_for_state(Duration::ZERO).unwrap());
    }
    // The first publishes connect the subscribers and the listeners.
    for _ in 0..3 {
        bus.publish_state(&state).unwrap();
    }
    for m in &mut monitors {
        assert!(m.wait_for_state(Duration::from_millis(100)).unwrap());
        m.states().unwrap();
    }
    let before = rt_alloc::stats();
    rt_alloc::serve_this_thread();
    let (_, steady) = count(|| {
        for _ in 0..100 {
            bus.publish_state(&state).unwrap();
        }
    });
    rt_alloc::stop_serving_this_thread();
    let after = rt_alloc::stats();
    assert_eq!(
        steady, 0,
        "system allocations in 100 publishes that wake 3 monitors"
    );
    assert_eq!(
        after.pool_allocs - before.pool_allocs,
        100,
        "one pool block per loan"
    );
    assert_eq!(after.blocks_in_use, 0, "every loan's block was freed");
    for m in &mut monitors {
        assert!(
            m.wait_for_state(Duration::from_millis(100)).unwrap(),
            "each monitor was woken"
        );
        let newest = m.states().unwrap().last().map(|s| s.sequence);
        assert_eq!(newest, Some(bus.stats().states_published));
        // The wake-ups coalesced: nothing is left pending.
        assert!(!m.wait_for_state(Duration::ZERO).unwrap());
    }
}
