//! Scenario: how soon can a control tick act on an IMU sample, with nothing but the bus? The
//! floor under scomberd's two wake-up modes (`loop.wake`; the daemon itself in both modes is
//! measured in [`super::sensor_actuator`]): the AHRS publisher ([`ImuPublisherBus`], period
//! 10.037 ms, its own clock as in [`super::sensor_actuator`]) publishes on `<prefix>/imu` and
//! notifies `<prefix>/imu`'s event service; a bare grid thread wakes on absolute 10 ms deadlines
//! and drains its subscriber; a bare event thread blocks on its listener (10 ms timeout) and
//! drains its own subscriber. In the same run, on the same samples. Each records, for every sample it sees first,
//! publication stamp → the moment its receive returned: the part of the pipeline row that the
//! wake-up decides (the tick's own work and the link are the same either way).
//! Both threads run with the daemon's `RealtimeConfig` defaults (normal scheduler, 1 ns slack).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use scomber_daemon::bus::node::{self, create_node};
use scomber_daemon::bus::services::IMU_QOS;
use scomber_daemon::bus::{ImuPublisherBus, ImuSample, Ipc, ServiceNames, TopicSubscriber};
use scomber_daemon::service::realtime::RealtimeConfig;
use scomber_daemon::time::{monotonic_ns, sleep_until_ns};
use scomber_rig::procs::unique;

use super::table::{Row, Value};

/// The AHRS's period, ns (see [`super::sensor_actuator`]).
const IMU_NS: u64 = 10_037_000;
/// The control period, ns.
const TICK_NS: u64 = 10_000_000;
/// configs/sim.toml's `[realtime]`: the normal scheduler (the thread still sets 1 ns slack).
const NORMAL: RealtimeConfig = RealtimeConfig {
    fifo_priority: 0,
    cpu: None,
    lock_memory: false,
};

type Waiter = JoinHandle<Result<Vec<f64>, String>>;

fn subscriber(
    names: &ServiceNames,
    tag: &str,
) -> Result<(iceoryx2::node::Node<Ipc>, TopicSubscriber<Ipc, ImuSample>), String> {
    let node = create_node::<Ipc>(&format!("bench-wake-{tag}")).map_err(|e| e.to_string())?;
    let sub = TopicSubscriber::open(&node, &names.imu, &IMU_QOS).map_err(|e| e.to_string())?;
    Ok((node, sub))
}

/// Latency (µs) of the newest sample drained, if it is new.
fn newest(
    sub: &mut TopicSubscriber<Ipc, ImuSample>,
    last_seq: &mut u64,
) -> Result<Option<f64>, String> {
    let mut newest: Option<ImuSample> = None;
    sub.drain(|s| newest = Some(s)).map_err(|e| e.to_string())?;
    let now = monotonic_ns();
    Ok(newest.and_then(|s| {
        (s.sequence > *last_seq).then(|| {
            *last_seq = s.sequence;
            now.saturating_sub(s.stamp_ns) as f64 * 1e-3
        })
    }))
}

fn grid(names: ServiceNames, stop: Arc<AtomicBool>) -> Result<Waiter, String> {
    std::thread::Builder::new()
        .name("bench-wake-grid".into())
        .spawn(move || {
            NORMAL.apply_to_current_thread();
            let (_node, mut sub) = subscriber(&names, "grid")?;
            let (mut out, mut last) = (Vec::with_capacity(4096), 0);
            let mut deadline = monotonic_ns();
            while !stop.load(Ordering::Acquire) {
                deadline += TICK_NS;
                sleep_until_ns(deadline);
                out.extend(newest(&mut sub, &mut last)?);
            }
            Ok(out)
        })
        .map_err(|e| e.to_string())
}

fn event(names: ServiceNames, stop: Arc<AtomicBool>) -> Result<Waiter, String> {
    let (ready_tx, ready_rx) = std::sync::mpsc::sync_channel::<()>(1);
    let handle = std::thread::Builder::new()
        .name("bench-wake-event".into())
        .spawn(move || {
            NORMAL.apply_to_current_thread();
            let (node, mut sub) = subscriber(&names, "event")?;
            let service = node::open_event::<Ipc>(&node, &names.imu).map_err(|e| e.to_string())?;
            let listener = node::listener(&service, &names.imu).map_err(|e| e.to_string())?;
            let _ = ready_tx.send(());
            let (mut out, mut last) = (Vec::with_capacity(4096), 0);
            while !stop.load(Ordering::Acquire) {
                listener
                    .timed_wait(|_| (), Duration::from_nanos(TICK_NS))
                    .map_err(|e| format!("listener: {e:?}"))?;
                out.extend(newest(&mut sub, &mut last)?);
            }
            Ok(out)
        })
        .map_err(|e| e.to_string())?;
    ready_rx
        .recv_timeout(Duration::from_secs(5))
        .map_err(|_| "the event thread did not attach its listener".to_string())?;
    Ok(handle)
}

/// The row: sample → woken-by-event receive, against sample → fixed-grid receive.
pub fn run(seconds: f64) -> Result<Vec<Row>, String> {
    let names = ServiceNames::new(&format!(
        "scomber-bench-{}-wake-{}",
        std::process::id(),
        unique()
    ))
    .map_err(|e| e.to_string())?;
    let mut publisher = ImuPublisherBus::<Ipc>::open(&names.prefix, "bench-wake-ahrs")
        .map_err(|e| e.to_string())?;
    let stop = Arc::new(AtomicBool::new(false));
    let grid_thread = grid(names.clone(), stop.clone())?;
    let event_thread = event(names.clone(), stop.clone())?;
    std::thread::sleep(Duration::from_millis(100));
    let published = (|| {
        let n = (seconds * 1e9 / IMU_NS as f64) as usize;
        let mut next = monotonic_ns();
        for _ in 0..n {
            next += IMU_NS;
            sleep_until_ns(next);
            publisher
                .publish(&ImuSample::new(monotonic_ns(), 0.0, 0.0, true))
                .map_err(|e| e.to_string())?;
        }
        Ok::<usize, String>(n)
    })();
    std::thread::sleep(Duration::from_millis(30));
    stop.store(true, Ordering::Release);
    let join = |h: Waiter| h.join().map_err(|_| "a wake thread panicked".to_string())?;
    let (on_grid, on_event) = (join(grid_thread), join(event_thread));
    let (published, on_grid, on_event) = (published?, on_grid?, on_event?);
    Ok(vec![Row {
        figure: "IMU sample published → received by a bare thread woken by the sample's iceoryx2 event (ImuPublisherBus notifies, listener waits; no daemon)".into(),
        value: Value::dist(&on_event),
        baseline_name: "the same samples received by a bare thread on the fixed 100 Hz grid".into(),
        baseline: Value::dist(&on_grid),
        unit: "µs",
        note: format!(
            "{published} samples at a 10.037 ms period, {} wake-ups failed; seen first by the event thread {}, by the grid {}; both threads normal scheduler, 1 ns slack",
            publisher.notify_failed(),
            on_event.len(),
            on_grid.len()
        ),
    }])
}
