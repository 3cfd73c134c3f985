//! Scenario 5: scomberd's CPU share (utime + stime from `/proc/<pid>/stat` over a window,
//! divided by the window's wall time) and resident memory (`VmRSS`) while it runs at its
//! default rates against the bench's plant (scenario 3), against a minimal process in the same
//! window that only wakes at 100 Hz on absolute deadlines (`scomber-bench --ticker-child`).

use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use super::loop_timing::{PERIOD_NS, deadline_thread};
use super::table::{Row, Value};
use scomber_rig::procs::{ChildGuard, cpu_seconds, rss_mib};

/// A measurement window over the daemon and the baseline ticker.
pub struct Footprint {
    daemon_pid: u32,
    ticker: ChildGuard,
    started: Instant,
    daemon_cpu0: Option<f64>,
    ticker_cpu0: Option<f64>,
}

/// Starts the baseline process (this binary's `--ticker-child`: waking at 100 Hz, nothing else).
pub fn spawn_ticker() -> Result<ChildGuard, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let child = Command::new(exe)
        .arg("--ticker-child")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .spawn()
        .map_err(|e| format!("ticker child: {e}"))?;
    Ok(ChildGuard::new(child, "ticker"))
}

impl Footprint {
    pub fn start(daemon_pid: u32) -> Result<Footprint, String> {
        let ticker = spawn_ticker()?;
        std::thread::sleep(std::time::Duration::from_millis(200));
        Ok(Footprint {
            daemon_pid,
            daemon_cpu0: cpu_seconds(daemon_pid),
            ticker_cpu0: cpu_seconds(ticker.pid()),
            ticker,
            started: Instant::now(),
        })
    }

    /// Ends the window: CPU share (%) and RSS (MiB) rows; `load` says what the daemon did.
    pub fn finish(self, load: &str) -> Vec<Row> {
        let wall_s = self.started.elapsed().as_secs_f64();
        let share = |pid: u32, c0: Option<f64>| match (c0, cpu_seconds(pid)) {
            (Some(a), Some(b)) if wall_s > 0.0 => Value::Scalar((b - a) / wall_s * 100.0),
            _ => Value::Missing,
        };
        let rss = |pid: u32| rss_mib(pid).map_or(Value::Missing, Value::Scalar);
        let tp = self.ticker.pid();
        vec![
            Row {
                figure: format!("scomberd CPU share ({load})"),
                value: share(self.daemon_pid, self.daemon_cpu0),
                baseline_name: "process waking at 100 Hz, nothing else".into(),
                baseline: share(tp, self.ticker_cpu0),
                unit: "% of one core",
                note: format!("/proc/<pid>/stat utime+stime over {wall_s:.1} s"),
            },
            Row {
                figure: "scomberd resident memory (VmRSS)".into(),
                value: rss(self.daemon_pid),
                baseline_name: "the same 100 Hz process".into(),
                baseline: rss(tp),
                unit: "MiB",
                note: "/proc/<pid>/status at the end of the window".into(),
            },
        ]
    }
}

/// The `--ticker-child` body: tick at 100 Hz for at most ten minutes.
pub fn ticker_child() {
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_secs(600));
        s.store(true, std::sync::atomic::Ordering::Release);
    });
    let _ = deadline_thread(PERIOD_NS, None, stop);
}
