//! The bus contract end to end on `local::Service` (in-process) and once on `ipc::Service`.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use scomber_daemon::bus::{
    BusError, CommandReply, CommandRequest, DaemonBus, Event, EventKind, ImuPublisherBus, Ipc,
    Local, MonitorBus, VehicleState,
};
use scomber_daemon::vocabulary::{Mode, RejectReason};

fn unique_prefix(test: &str) -> String {
    static N: AtomicUsize = AtomicUsize::new(0);
    format!(
        "scomber-test-{}-{test}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    )
}

#[test]
fn daemon_keeps_the_newest_imu_sample_and_sequences_are_assigned() {
    let prefix = unique_prefix("imu");
    let mut daemon = DaemonBus::<Local>::open(&prefix, "daemon").expect("daemon opens");
    let mut plant = ImuPublisherBus::<Local>::open(&prefix, "plant").expect("plant opens");
    assert_eq!(daemon.latest_imu().expect("receive"), None);
    for i in 0..5 {
        let sample = scomber_daemon::bus::ImuSample::new(100 + i, 0.1 * i as f64, -0.2, true);
        let p = plant.publish(&sample).expect("publish");
        assert_eq!(p.sequence, i + 1);
        assert_eq!(p.receivers, 1);
    }
    let newest = daemon.latest_imu().expect("receive").expect("a sample");
    assert_eq!(newest.sequence, 5);
    assert_eq!(newest.stamp_ns, 104);
    assert!((newest.heading_rad - 0.4).abs() < 1e-12);
    assert!(newest.is_usable());
    assert_eq!(daemon.stats().imu_received, 5);
    assert_eq!(daemon.latest_imu().expect("receive"), None, "queue drained");
    assert_eq!(daemon.imu_publishers(), 1);
}

#[test]
fn monitor_sees_states_and_a_late_monitor_gets_recent_events() {
    let prefix = unique_prefix("state");
    let mut daemon = DaemonBus::<Local>::open(&prefix, "daemon").expect("daemon opens");
    let mut early = MonitorBus::<Local>::open(&prefix, "early").expect("monitor opens");
    for i in 0..3u64 {
        let state = VehicleState {
            stamp_ns: 10 * i,
            mode: Mode::HeadingHold as u32,
            heading_rad: i as f64,
            sequence: 999, // ignored: the bus assigns it
            ..VehicleState::unknown()
        };
        let p = daemon.publish_state(&state).expect("publish");
        assert_eq!(p.sequence, i + 1);
        assert_eq!(p.receivers, 1);
    }
    let states = early.states().expect("receive");
    assert_eq!(
        states.iter().map(|s| s.sequence).collect::<Vec<_>>(),
        [1, 2, 3]
    );
    assert_eq!(states[2].mode(), Some(Mode::HeadingHold));
    assert!(states[2].battery_v.is_nan());
    assert_eq!(early.latest_state().expect("receive"), None);

    // The wake-up listener attaches on the first wait; nothing has happened yet.
    assert!(!early.wait_for_events(Duration::ZERO).expect("wait"));
    for i in 0..40 {
        daemon
            .publish_event(&Event::mode_changed(i, Mode::Idle, Mode::Manual))
            .expect("publish event");
    }
    assert!(early.wait_for_events(Duration::from_secs(5)).expect("wait"));
    assert_eq!(early.events().expect("receive").len(), 40);

    // A monitor attaching now gets the event history (32) and the newest state (history 1).
    let mut late = MonitorBus::<Local>::open(&prefix, "late").expect("monitor opens");
    daemon
        .publish_event(&Event::new(77, EventKind::MissionComplete, 0, 3))
        .expect("publish event");
    let events = late.events().expect("receive");
    let seqs: Vec<u64> = events.iter().map(|e| e.sequence).collect();
    assert_eq!(
        seqs,
        (9..=41).collect::<Vec<u64>>(),
        "history (last 32) then the new one"
    );
    assert_eq!(events[32].kind(), Some(EventKind::MissionComplete));
    // The state history (the newest state) is handed over at the daemon's next publish.
    daemon
        .publish_state(&VehicleState::unknown())
        .expect("publish");
    let late_states: Vec<u64> = late
        .states()
        .expect("receive")
        .iter()
        .map(|s| s.sequence)
        .collect();
    assert_eq!(late_states, [3, 4]);
    assert_eq!(daemon.state_subscribers(), 2);
}

#[test]
fn commands_are_answered_and_replies_echo_the_request_sequence() {
    let prefix = unique_prefix("cmd");
    let (ready_tx, ready_rx) = mpsc::channel();
    let (stop_tx, stop_rx) = mpsc::channel::<()>();
    let server_prefix = prefix.clone();
    let server = std::thread::spawn(move || {
        let mut daemon = DaemonBus::<Local>::open(&server_prefix, "daemon").expect("daemon opens");
        ready_tx.send(()).expect("main thread waits");
        let mut served = 0;
        while stop_rx.try_recv().is_err() {
            served += daemon
                .serve_commands(|req| match req.decode() {
                    Ok(scomber_daemon::bus::Command::SetHeading { heading_rad })
                        if heading_rad.abs() > 10.0 =>
                    {
                        CommandReply::rejected(RejectReason::OutOfRange, "heading beyond ±10 rad")
                    }
                    Ok(cmd) => CommandReply::accepted(&format!("{cmd:?}")),
                    Err(reason) => CommandReply::rejected(reason, "bad request"),
                })
                .expect("serve");
            std::thread::sleep(Duration::from_millis(1));
        }
        served
    });
    ready_rx.recv().expect("server started");
    let mut monitor = MonitorBus::<Local>::open(&prefix, "ctl").expect("monitor opens");
    assert!(monitor.daemon_attached().expect("command service"));
    let t = Duration::from_secs(10);

    let reply = monitor
        .send_command(&CommandRequest::set_heading(1.0), t)
        .expect("answered");
    assert!(reply.is_accepted(), "{}", reply.message());
    assert_eq!(reply.sequence, 1);
    assert!(reply.message().contains("SetHeading"));

    let reply = monitor
        .send_command(&CommandRequest::set_heading(20.0), t)
        .expect("answered");
    assert!(!reply.is_accepted());
    assert_eq!(reply.reason(), Some(RejectReason::OutOfRange));
    assert_eq!(reply.sequence, 2);

    let reply = monitor
        .send_command(&CommandRequest::set_speed(f64::NAN), t)
        .expect("answered");
    assert_eq!(reply.reason(), Some(RejectReason::NotFinite));

    let mission = CommandRequest::upload_mission(&[[1.0, 2.0], [3.0, 4.0]]).expect("fits");
    let reply = monitor.send_command(&mission, t).expect("answered");
    assert!(reply.is_accepted());
    assert!(reply.message().contains("3.0, 4.0"), "{}", reply.message());

    stop_tx.send(()).expect("server running");
    assert_eq!(server.join().expect("server thread"), 4);

    // The daemon is gone: the next command fails at once, naming the prefix.
    match monitor.send_command(&CommandRequest::stop(), t) {
        Err(BusError::NoDaemon { prefix: p }) => assert_eq!(p, prefix),
        other => panic!("expected NoDaemon, got {other:?}"),
    }
}

#[test]
fn no_daemon_is_reported_without_waiting_for_the_timeout() {
    let prefix = unique_prefix("nodaemon");
    let mut monitor = MonitorBus::<Local>::open(&prefix, "ctl").expect("monitor opens");
    assert!(!monitor.daemon_attached().expect("command service"));
    // A timeout of an hour: if this waited for it, the test would never finish.
    let err = monitor
        .send_command(&CommandRequest::stop(), Duration::from_secs(3600))
        .expect_err("no daemon");
    assert_eq!(
        err.to_string(),
        format!("no scomberd on bus prefix {prefix:?}")
    );
}

#[test]
fn a_second_daemon_on_the_same_prefix_cannot_serve_commands() {
    let prefix = unique_prefix("second");
    let _first = DaemonBus::<Local>::open(&prefix, "daemon-1").expect("first opens");
    match DaemonBus::<Local>::open(&prefix, "daemon-2") {
        Err(BusError::Port { .. }) => {}
        Err(other) => panic!("unexpected error {other}"),
        Ok(_) => panic!("a second daemon must not open"),
    }
    // Another prefix is independent.
    assert!(DaemonBus::<Local>::open(&unique_prefix("other"), "daemon-3").is_ok());
}

#[test]
fn the_contract_works_over_shared_memory() {
    let report = scomber_daemon::bus::cleanup_stale_resources::<Ipc>().expect("node list");
    assert_eq!(report.failed, 0, "{report:?}");
    let prefix = unique_prefix("ipc");
    let mut daemon = DaemonBus::<Ipc>::open(&prefix, "daemon").expect("daemon opens");
    let mut plant = ImuPublisherBus::<Ipc>::open(&prefix, "plant").expect("plant opens");
    let mut monitor = MonitorBus::<Ipc>::open(&prefix, "ctl").expect("monitor opens");
    plant
        .publish(&scomber_daemon::bus::ImuSample::new(1, 0.5, 0.0, true))
        .expect("publish imu");
    assert_eq!(
        daemon.latest_imu().expect("receive").map(|s| s.heading_rad),
        Some(0.5)
    );
    daemon
        .publish_state(&VehicleState {
            x_m: 3.5,
            ..VehicleState::unknown()
        })
        .expect("publish state");
    assert_eq!(
        monitor.latest_state().expect("receive").map(|s| s.x_m),
        Some(3.5)
    );
    assert!(monitor.daemon_attached().expect("command service"));
    assert_eq!(monitor.state_publishers(), 1);
}

/// A tool that created a service first with its own limits (the bus README's Python example
/// once did): the daemon's error names the problem, the existing service's limits and the
/// processes that hold it.
#[test]
fn a_service_created_with_other_limits_is_reported_with_its_limits_and_holders() {
    use iceoryx2::prelude::{NodeBuilder, NodeName, ServiceName};
    use scomber_daemon::bus::services::STATE_QOS;
    let prefix = unique_prefix("foreign");
    let tool = NodeBuilder::new()
        .name(&NodeName::new("python-tool").unwrap())
        .config(scomber_daemon::bus::iox_config::bus_config())
        .create::<Ipc>()
        .unwrap();
    let _foreign = tool
        .service_builder(&ServiceName::new(&format!("{prefix}/state")).unwrap())
        .publish_subscribe::<VehicleState>()
        .enable_safe_overflow(true)
        .max_publishers(STATE_QOS.max_publishers)
        .max_subscribers(2)
        .history_size(STATE_QOS.history_size)
        .subscriber_max_buffer_size(STATE_QOS.subscriber_buffer)
        .subscriber_max_borrowed_samples(STATE_QOS.subscriber_max_borrowed)
        .max_nodes(STATE_QOS.max_nodes)
        .create()
        .unwrap();
    let err = match DaemonBus::<Ipc>::open(&prefix, "daemon") {
        Err(e) => e,
        Ok(_) => panic!("the daemon must not run on a service with 2 subscriber slots"),
    };
    let BusError::Incompatible {
        service,
        problem,
        existing,
        requested,
    } = &err
    else {
        panic!("unexpected error {err}");
    };
    assert_eq!(service, &format!("{prefix}/state"));
    assert_eq!(problem, "DoesNotSupportRequestedAmountOfSubscribers");
    assert!(existing.contains("max_subscribers 2,"), "{existing}");
    assert!(
        existing.contains("payload scomber::bus::VehicleState::v3 (288 bytes)"),
        "{existing}"
    );
    let holder = format!("node \"python-tool\" (pid {})", std::process::id());
    assert!(existing.contains(&holder), "{existing}");
    assert!(
        requested.contains(&format!("max_subscribers >= {}", STATE_QOS.max_subscribers)),
        "{requested}"
    );
    let text = err.to_string();
    assert!(text.contains("never create"), "{text}");
}

/// The node limit of a service is recognised by iceoryx2's error variant (not its text) and
/// reported as full, with the limit.
#[test]
fn a_service_whose_node_slots_are_taken_is_reported_full() {
    use scomber_daemon::bus::TopicSubscriber;
    use scomber_daemon::bus::node::create_node;
    use scomber_daemon::bus::services::{PubSubQos, STATE_QOS};
    let topic = format!("{}/state", unique_prefix("nodes"));
    let qos = PubSubQos {
        max_nodes: 1,
        ..STATE_QOS
    };
    let first = create_node::<Local>("monitor-1").unwrap();
    let _held = TopicSubscriber::<Local, VehicleState>::open(&first, &topic, &qos).unwrap();
    let second = create_node::<Local>("monitor-2").unwrap();
    match TopicSubscriber::<Local, VehicleState>::open(&second, &topic, &qos) {
        Err(BusError::Full { service, what, max }) => {
            assert_eq!(
                (service.as_str(), what, max),
                (topic.as_str(), "processes (nodes)", 1)
            );
        }
        Err(other) => panic!("unexpected error {other}"),
        Ok(_) => panic!("a second node must not open a 1-node service"),
    }
}
