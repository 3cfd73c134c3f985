//! Scenario 6: the Zenoh gateway. scomberd runs (the bench's config, as in scenario 1) with an
//! iceoryx2 monitor in the bench; three phases of `loop_phase_s` each: no gateway, then
//! `scomber-gateway` attached (state rate 100 Hz, above the daemon's 50 Hz, so the rate limit
//! holds no state back) with a Zenoh subscriber in the bench connected to it over TCP loopback,
//! then the gateway killed (SIGKILL).
//!
//! Rows: a state's age when it reaches shore (receive time − the state's `stamp_ns`, both
//! `CLOCK_MONOTONIC` of this machine) over iceoryx2 → gateway → Zenoh against the same states'
//! age at the iceoryx2 monitor in the same phase; scomberd's loop wake lateness (its own
//! 1024-tick window, as scenario 1) with the gateway attached and after its kill against the
//! phase without it; the gateway's CPU share and resident memory against the 100 Hz ticker
//! process (`--ticker-child`, scenario 5's baseline) over the attached phase. Zenoh is linked
//! into the bench and the gateway only, never into scomberd.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use scomber_daemon::bus::{Ipc, MonitorBus, VehicleState};
use scomber_daemon::time::monotonic_ns;
use zenoh::Wait;

use super::Sizes;
use super::daemon::DaemonRun;
use super::stats::Summary;
use super::table::{Row, Value};
use scomber_rig::procs::{ChildGuard, cpu_seconds, rss_mib};

/// Where `scomber-gateway` should be: next to this executable (same cargo profile).
pub fn gateway_path() -> Result<PathBuf, String> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot locate the bench: {e}"))?;
    let path = exe
        .parent()
        .ok_or_else(|| "the bench executable has no directory".to_string())?
        .join("scomber-gateway");
    if path.is_file() {
        Ok(path)
    } else {
        Err(format!(
            "{} not found; build it first with: cargo build [--release] -p scomber-gateway",
            path.display()
        ))
    }
}

/// The loop-lateness window of the newest state, as scenario 1 reads it.
fn lateness(state: &VehicleState, phase_s: f64) -> Value {
    let window = (phase_s * 1e9 / super::loop_timing::PERIOD_NS as f64)
        .round()
        .min(1024.0) as usize;
    Value::Dist(Summary {
        n: window,
        p50: state.loop_lateness_p50_ns as f64 * 1e-3,
        p99: state.loop_lateness_p99_ns as f64 * 1e-3,
        max: state.loop_lateness_max_ns as f64 * 1e-3,
    })
}

/// Ages (µs) of the states `monitor` receives until `stop`, spinning with a yield between
/// empty polls (as scenario 2's monitors); the newest state last.
fn watch(
    monitor: &mut MonitorBus<Ipc>,
    stop: &AtomicBool,
) -> Result<(Vec<f64>, Option<VehicleState>), String> {
    let mut ages = Vec::new();
    let mut newest = None;
    while !stop.load(Ordering::Acquire) {
        let states = monitor.states().map_err(|e| e.to_string())?;
        let now = monotonic_ns();
        for s in &states {
            ages.push(now.saturating_sub(s.stamp_ns) as f64 * 1e-3);
        }
        if let Some(s) = states.last() {
            newest = Some(*s);
        } else {
            std::thread::yield_now();
        }
    }
    Ok((ages, newest))
}

/// One phase: the monitor watches for `phase_s`; the newest state and the ages seen.
fn phase(
    daemon: &mut DaemonRun,
    monitor: &mut MonitorBus<Ipc>,
    phase_s: f64,
) -> Result<(VehicleState, Vec<f64>), String> {
    let _ = monitor.states();
    let stop = Arc::new(AtomicBool::new(false));
    let timer = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_secs_f64(phase_s));
            stop.store(true, Ordering::Release);
        })
    };
    let (ages, newest) = watch(monitor, &stop)?;
    let _ = timer.join();
    daemon.check_alive()?;
    let state = newest.ok_or("no state from scomberd in the phase")?;
    Ok((state, ages))
}

fn free_port() -> Result<u16, String> {
    let l = std::net::TcpListener::bind("127.0.0.1:0").map_err(|e| e.to_string())?;
    Ok(l.local_addr().map_err(|e| e.to_string())?.port())
}

/// A Zenoh session connected to `port` on loopback, recording the age (µs) of every state on
/// `key`.
fn shore(
    port: u16,
    key: &str,
    ages: Arc<Mutex<Vec<f64>>>,
) -> Result<(zenoh::Session, zenoh::pubsub::Subscriber<()>), String> {
    let mut config = zenoh::Config::default();
    for (k, v) in [
        ("mode", r#""peer""#.to_string()),
        ("connect/endpoints", format!(r#"["tcp/127.0.0.1:{port}"]"#)),
        ("listen/endpoints", "[]".to_string()),
        ("scouting/multicast/enabled", "false".to_string()),
    ] {
        config
            .insert_json5(k, &v)
            .map_err(|e| format!("zenoh config {k}: {e}"))?;
    }
    let session = zenoh::open(config)
        .wait()
        .map_err(|e| format!("zenoh: {e}"))?;
    let subscriber = session
        .declare_subscriber(key.to_string())
        .callback(move |sample| {
            let now = monotonic_ns();
            let stamp = sample
                .payload()
                .try_to_string()
                .ok()
                .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
                .and_then(|j| j["stamp_ns"].as_u64());
            if let (Some(stamp), Ok(mut a)) = (stamp, ages.lock()) {
                a.push(now.saturating_sub(stamp) as f64 * 1e-3);
            }
        })
        .wait()
        .map_err(|e| format!("zenoh subscriber: {e}"))?;
    Ok((session, subscriber))
}

/// The rows (see the module doc).
pub fn run(scomberd: &Path, sizes: &Sizes) -> Result<Vec<Row>, String> {
    let gateway_exe = gateway_path()?;
    let phase_s = sizes.loop_phase_s;
    let mut daemon = DaemonRun::start(scomberd, "zenoh", |_| {})?;
    for p in [&daemon.paths.fin_count, &daemon.paths.tail_count] {
        std::fs::write(p, "0\n").map_err(|e| format!("encoder file: {e}"))?;
    }
    let prefix = daemon.paths.prefix.clone();
    let mut monitor =
        MonitorBus::<Ipc>::open(&prefix, "bench-zenoh-monitor").map_err(|e| e.to_string())?;
    daemon.wait_for_state(&mut monitor, Duration::from_secs(10))?;

    let (alone, _) = phase(&mut daemon, &mut monitor, phase_s)?;

    let port = free_port()?;
    let vehicle = "bench";
    let child = Command::new(&gateway_exe)
        .args(["--prefix", &prefix, "--vehicle-id", vehicle])
        .args(["--state-rate-hz", "100"])
        .args(["--listen", &format!("tcp/127.0.0.1:{port}")])
        .env("SCOMBER_GATEWAY_LOG", "warn")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .spawn()
        .map_err(|e| format!("cannot start {}: {e}", gateway_exe.display()))?;
    let mut gateway = ChildGuard::new(child, "scomber-gateway");
    let zenoh_ages = Arc::new(Mutex::new(Vec::new()));
    let (session, subscriber) = shore(
        port,
        &format!("scomber/{vehicle}/state"),
        zenoh_ages.clone(),
    )?;
    // Until the first state reaches shore (the gateway's session is up and connected).
    let end = Instant::now() + Duration::from_secs(10);
    while zenoh_ages.lock().map_or(0, |a| a.len()) == 0 {
        if Instant::now() > end {
            return Err("no state reached shore through the gateway within 10 s".into());
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let ticker = super::footprint::spawn_ticker()?;
    let (gw_pid, tk_pid) = (gateway.pid(), ticker.pid());
    if let Ok(mut a) = zenoh_ages.lock() {
        a.clear();
    }
    let (cpu0, tk0, started) = (cpu_seconds(gw_pid), cpu_seconds(tk_pid), Instant::now());
    let (attached, iox_ages) = phase(&mut daemon, &mut monitor, phase_s)?;
    let wall_s = started.elapsed().as_secs_f64();
    let share = |pid: u32, c0: Option<f64>| match (c0, cpu_seconds(pid)) {
        (Some(a), Some(b)) if wall_s > 0.0 => Value::Scalar((b - a) / wall_s * 100.0),
        _ => Value::Missing,
    };
    let (gw_cpu, tk_cpu) = (share(gw_pid, cpu0), share(tk_pid, tk0));
    let (gw_rss, tk_rss) = (rss_mib(gw_pid), rss_mib(tk_pid));
    let zenoh_ages = zenoh_ages.lock().map(|a| a.clone()).unwrap_or_default();
    drop(subscriber);
    let _ = session.close().wait();

    gateway.signal(libc::SIGKILL);
    let _ = gateway.wait_exit(Duration::from_secs(2), Duration::from_millis(10));
    let (killed, _) = phase(&mut daemon, &mut monitor, phase_s)?;
    daemon.stop();

    let scalar = |v: Option<f64>| v.map_or(Value::Missing, Value::Scalar);
    let overruns = |s: &VehicleState| s.loop_overruns;
    Ok(vec![
        Row {
            figure: "VehicleState age at shore: scomberd → iceoryx2 → scomber-gateway → Zenoh TCP loopback".into(),
            value: Value::dist(&zenoh_ages),
            baseline_name: "the same states' age at an iceoryx2 monitor, same phase".into(),
            baseline: Value::dist(&iox_ages),
            unit: "µs",
            note: format!(
                "50 Hz states over {phase_s:.1} s; the gateway polls the bus every 5 ms; {} at shore, {} at the monitor",
                zenoh_ages.len(),
                iox_ages.len()
            ),
        },
        Row {
            figure: "scomberd 100 Hz loop wake lateness, gateway attached".into(),
            value: lateness(&attached, phase_s),
            baseline_name: "the same daemon, no gateway, the phase before".into(),
            baseline: lateness(&alone, phase_s),
            unit: "µs",
            note: format!(
                "overruns {} before, {} attached",
                overruns(&alone),
                overruns(&attached)
            ),
        },
        Row {
            figure: "scomberd 100 Hz loop wake lateness, after the gateway's SIGKILL".into(),
            value: lateness(&killed, phase_s),
            baseline_name: "the same daemon, no gateway, the first phase".into(),
            baseline: lateness(&alone, phase_s),
            unit: "µs",
            note: format!(
                "overruns {} after the kill; loop count +{} over the phase",
                overruns(&killed),
                killed.loop_count.saturating_sub(attached.loop_count)
            ),
        },
        Row {
            figure: "scomber-gateway CPU share (50 Hz states in and out, TCP, one shore session)"
                .into(),
            value: gw_cpu,
            baseline_name: "process waking at 100 Hz, nothing else".into(),
            baseline: tk_cpu,
            unit: "% of one core",
            note: format!("/proc/<pid>/stat utime+stime over {wall_s:.1} s"),
        },
        Row {
            figure: "scomber-gateway resident memory (VmRSS)".into(),
            value: scalar(gw_rss),
            baseline_name: "the same 100 Hz process".into(),
            baseline: scalar(tk_rss),
            unit: "MiB",
            note: "/proc/<pid>/status at the end of the attached phase".into(),
        },
    ])
}
