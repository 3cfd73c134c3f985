//! Scenario 1: wake-up lateness of scomberd's 100 Hz control task (read from its published
//! `VehicleState.loop_*`: the daemon's own `LoopStats` over its last 1024 ticks) against a plain
//! thread in the bench sleeping to absolute `CLOCK_MONOTONIC` deadlines (`clock_nanosleep`
//! `TIMER_ABSTIME`), measured over the same window; idle, then with every core loaded by busy
//! processes. Lateness = wake time - ideal tick time (the deviation from the ideal tick).
//!
//! Two settings, each pair with the same settings on both sides: the default (sim.toml's
//! `[realtime]`: normal scheduler; the daemon's thread still sets its 1 ns timer slack, the
//! plain thread keeps the kernel's default 50 µs), and onboard.toml's (`SCHED_FIFO` 40 and
//! `mlockall`, applied to the plain thread by the daemon's own
//! [`RealtimeConfig::apply_to_current_thread`], timer slack 1 ns on both). Pinning is left out
//! of the pair: onboard.toml pins to CPU 1, and the two threads pinned to one CPU would delay
//! each other. The daemon runs with `loop.wake = "grid"` here, the same absolute-deadline wait as
//! the plain thread: in the default `imu_event` mode a tick starts on an IMU sample and its
//! lateness is measured from the sample (the pipeline rows); this bench's daemons have no IMU.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use scomber_daemon::bus::{Ipc, MonitorBus};
use scomber_daemon::time::{monotonic_ns, sleep_until_ns};

use super::Sizes;
use scomber_daemon::service::realtime::RealtimeConfig;

use super::daemon::{DaemonRun, set};
use super::stats::Summary;
use super::table::{Row, Value};
use scomber_rig::procs::LoadGuard;

/// Control period, ns (ngc.rates.control_hz = 100 in configs/ngc.toml).
pub const PERIOD_NS: u64 = 10_000_000;

/// Lateness samples (µs) of a thread ticking at `period_ns` on absolute deadlines until `stop`,
/// after applying `rt` to itself (`None`: the default settings, default timer slack too).
pub fn deadline_thread(
    period_ns: u64,
    rt: Option<RealtimeConfig>,
    stop: Arc<AtomicBool>,
) -> Vec<f64> {
    if let Some(rt) = rt {
        rt.apply_to_current_thread();
    }
    let mut out = Vec::with_capacity(4096);
    let mut deadline = monotonic_ns();
    while !stop.load(Ordering::Acquire) {
        deadline += period_ns;
        sleep_until_ns(deadline);
        let woke = monotonic_ns();
        out.push(woke.saturating_sub(deadline) as f64 * 1e-3);
    }
    out
}

fn phase(
    daemon: &mut DaemonRun,
    monitor: &mut MonitorBus<Ipc>,
    phase_s: f64,
    loaded: bool,
    rt: Option<RealtimeConfig>,
) -> Result<(Value, Value), String> {
    let _load = if loaded {
        let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
        Some(LoadGuard::start(cores).map_err(|e| format!("cannot start the load: {e}"))?)
    } else {
        None
    };
    let stop = Arc::new(AtomicBool::new(false));
    let baseline = {
        let stop = stop.clone();
        std::thread::Builder::new()
            .name("bench-deadline".into())
            .spawn(move || deadline_thread(PERIOD_NS, rt, stop))
            .map_err(|e| format!("baseline thread: {e}"))?
    };
    let _ = monitor.states();
    std::thread::sleep(Duration::from_secs_f64(phase_s));
    stop.store(true, Ordering::Release);
    let samples = baseline
        .join()
        .map_err(|_| "baseline thread panicked".to_string())?;
    daemon.check_alive()?;
    let state = daemon.wait_for_state(monitor, Duration::from_secs(2))?;
    let window = (phase_s * 1e9 / PERIOD_NS as f64).round().min(1024.0) as usize;
    let d = Summary {
        n: window,
        p50: state.loop_lateness_p50_ns as f64 * 1e-3,
        p99: state.loop_lateness_p99_ns as f64 * 1e-3,
        max: state.loop_lateness_max_ns as f64 * 1e-3,
    };
    let b = Value::dist(&samples);
    Ok((Value::Dist(d), b))
}

/// onboard.toml's real-time requests without its pinning (see the module doc).
pub const ONBOARD_RT: RealtimeConfig = RealtimeConfig {
    fifo_priority: 40,
    cpu: None,
    lock_memory: true,
};

/// Rows: for the default and the onboard settings, idle and loaded, daemon vs plain deadline
/// thread with the same settings.
pub fn run(scomberd: &Path, sizes: &Sizes) -> Result<Vec<Row>, String> {
    let mut rows = Vec::new();
    for rt in [None, Some(ONBOARD_RT)] {
        let mut daemon = DaemonRun::start(scomberd, "loop", |t| {
            set(t, &["loop"], "wake", toml::Value::String("grid".into()));
            if let Some(rt) = rt {
                let int = |v: i32| toml::Value::Integer(i64::from(v));
                set(t, &["realtime"], "fifo_priority", int(rt.fifo_priority));
                set(
                    t,
                    &["realtime"],
                    "lock_memory",
                    toml::Value::Boolean(rt.lock_memory),
                );
            }
        })?;
        for p in [&daemon.paths.fin_count, &daemon.paths.tail_count] {
            std::fs::write(p, "0\n").map_err(|e| format!("encoder file: {e}"))?;
        }
        let mut monitor = MonitorBus::<Ipc>::open(&daemon.paths.prefix, "bench-loop-monitor")
            .map_err(|e| e.to_string())?;
        daemon.wait_for_state(&mut monitor, Duration::from_secs(10))?;
        let granted = daemon.realtime_granted();
        for (loaded, label) in [(false, "idle"), (true, "all cores loaded")] {
            let (d, b) = phase(&mut daemon, &mut monitor, sizes.loop_phase_s, loaded, rt)?;
            let (settings, baseline_name) = match rt {
                None => (
                    "default settings",
                    "plain thread, default settings (timer slack 50 µs)",
                ),
                Some(_) => (
                    "SCHED_FIFO 40 + mlockall + slack 1 ns",
                    "plain thread, same settings",
                ),
            };
            rows.push(Row {
                figure: format!(
                    "scomberd 100 Hz loop wake lateness (loop.wake = grid), {settings}, {label}"
                ),
                value: d,
                baseline_name: baseline_name.into(),
                baseline: b,
                unit: "µs",
                note: format!(
                    "{}daemon: {granted}",
                    if loaded {
                        "busy `sh` loop per core; "
                    } else {
                        ""
                    }
                ),
            });
        }
        daemon.stop();
    }
    Ok(rows)
}
