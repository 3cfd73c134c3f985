//! Scenario 1: wake-up lateness of scomberd's 100 Hz control task (read from its published
//! `VehicleState.loop_*`: the daemon's own `LoopStats` over its last 1024 ticks) against a plain
//! thread in the bench sleeping to absolute `CLOCK_MONOTONIC` deadlines (`clock_nanosleep`
//! `TIMER_ABSTIME`), measured over the same window; idle, then with every core loaded by busy
//! processes. Lateness = wake time - ideal tick time (the deviation from the ideal tick).

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use scomber_daemon::bus::{Ipc, MonitorBus};
use scomber_daemon::time::{monotonic_ns, sleep_until_ns};

use super::Sizes;
use super::daemon::DaemonRun;
use super::stats::{Summary, summarize};
use super::table::{Row, Value};
use scomber_rig::procs::LoadGuard;

/// Control period, ns (ngc.rates.control_hz = 100 in configs/ngc.toml).
pub const PERIOD_NS: u64 = 10_000_000;

/// Lateness samples (µs) of a thread ticking at `period_ns` on absolute deadlines until `stop`.
pub fn deadline_thread(period_ns: u64, stop: Arc<AtomicBool>) -> Vec<f64> {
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
            .spawn(move || deadline_thread(PERIOD_NS, stop))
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
    let b = summarize(&samples).map_or(Value::Missing, Value::Dist);
    Ok((Value::Dist(d), b))
}

/// Rows: idle and loaded, daemon vs plain deadline thread.
pub fn run(scomberd: &Path, sizes: &Sizes) -> Result<Vec<Row>, String> {
    let mut daemon = DaemonRun::start(scomberd, "loop", |_| {})?;
    for p in [&daemon.paths.fin_count, &daemon.paths.tail_count] {
        std::fs::write(p, "0\n").map_err(|e| format!("encoder file: {e}"))?;
    }
    let mut monitor = MonitorBus::<Ipc>::open(&daemon.paths.prefix, "bench-loop-monitor")
        .map_err(|e| e.to_string())?;
    daemon.wait_for_state(&mut monitor, Duration::from_secs(10))?;
    let mut rows = Vec::new();
    for (loaded, label) in [(false, "idle"), (true, "all cores loaded")] {
        let (d, b) = phase(&mut daemon, &mut monitor, sizes.loop_phase_s, loaded)?;
        rows.push(Row {
            figure: format!("scomberd 100 Hz loop wake lateness, {label}"),
            value: d,
            baseline_name: "plain thread, clock_nanosleep TIMER_ABSTIME".into(),
            baseline: b,
            unit: "µs",
            note: if loaded {
                "busy `sh` loop per core; daemon: normal scheduler (sim.toml realtime)".into()
            } else {
                "daemon: its LoopStats over the last 1024 ticks".into()
            },
        });
    }
    daemon.stop();
    Ok(rows)
}
