//! scomber-ahrs's imperative shell: owns the serial port and the bus publisher, feeds the port's
//! bytes through the sans-IO [`AhrsDecoder`] and [`SampleAssembler`], stamps samples with
//! `CLOCK_MONOTONIC` when their last byte was read, and publishes them on `<prefix>/imu`.
//!
//! - The port absent or failing to open: warned once, retried every `reconnect_ms`.
//! - A read error (the adapter unplugged, the pty closed): warned, the port reopened.
//! - No usable sample for `stale_timeout_ms` (wrong baud rate, sensor silent, only invalid
//!   data): warned, the port reopened. The daemon does not wait for this: its own
//!   `ngc.navigation.imu_stale_s` raises the IMU fault first, as it would for a dead driver.
//! - Decoder counters (checksum errors, malformed, unsupported, bad fields) are logged when they
//!   grew, at most every [`STATS_LOG_PERIOD`], and at exit.
//! - SIGTERM, SIGINT: exit 0 at the next read timeout (≤ [`READ_TIMEOUT`]).

use std::io::Read;
use std::time::{Duration, Instant};

use crate::bus::{ImuPublisherBus, Ipc, monotonic_ns};
use crate::signals::stop_requested;

use super::assemble::SampleAssembler;
use super::config::AhrsConfig;
use super::decoder::{AhrsDecoder, Decoded, DecoderStats};

/// Longest a read waits for bytes (the stop flag and staleness are checked between reads).
pub const READ_TIMEOUT: Duration = Duration::from_millis(50);
/// Least time between two counter reports in the log.
pub const STATS_LOG_PERIOD: Duration = Duration::from_secs(10);

/// What the driver did, reported at exit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ShellReport {
    pub decoder: DecoderStats,
    pub published: u64,
    pub usable: u64,
    pub opens: u64,
    pub publish_errors: u64,
}

enum SessionEnd {
    Stopped,
    Lost(String),
    Stale,
}

/// Runs the driver until SIGTERM/SIGINT. Fails only if the bus cannot be opened.
pub fn run(prefix: &str, cfg: &AhrsConfig) -> Result<ShellReport, crate::bus::BusError> {
    let mut bus = ImuPublisherBus::<Ipc>::open(prefix, &cfg.node_name)?;
    let mut driver = Driver {
        decoder: AhrsDecoder::new(cfg.heading_offset_deg),
        assembler: SampleAssembler::new(duration_ns(cfg.rate_max_age())),
        report: ShellReport::default(),
        logged: DecoderStats::default(),
        logged_at: Instant::now(),
    };
    let path = cfg.device_path.to_string_lossy().into_owned();
    let mut open_warned = false;
    while !stop_requested() {
        let port = match serialport::new(&path, cfg.baud)
            .timeout(READ_TIMEOUT)
            .open_native()
        {
            Ok(port) => port,
            Err(e) => {
                if !open_warned {
                    tracing::warn!(
                        "AHRS port {path}: {e}; retrying every {:?}",
                        cfg.reconnect()
                    );
                    open_warned = true;
                }
                sleep_unless_stopped(cfg.reconnect());
                continue;
            }
        };
        open_warned = false;
        driver.report.opens += 1;
        tracing::info!("AHRS port {path} open at {} bit/s", cfg.baud);
        driver.decoder.reset();
        driver.assembler.reset();
        match driver.session(port, &mut bus, cfg.stale_timeout()) {
            SessionEnd::Stopped => break,
            SessionEnd::Lost(e) => tracing::warn!("AHRS port {path}: {e}; reopening"),
            SessionEnd::Stale => tracing::warn!(
                "AHRS port {path}: no usable sample for {:?} ({}); reopening",
                cfg.stale_timeout(),
                describe(&driver.decoder.stats())
            ),
        }
        sleep_unless_stopped(cfg.reconnect());
    }
    driver.report.decoder = driver.decoder.stats();
    tracing::info!(
        "AHRS driver stopping: {} samples published ({} usable), {}",
        driver.report.published,
        driver.report.usable,
        describe(&driver.report.decoder)
    );
    Ok(driver.report)
}

struct Driver {
    decoder: AhrsDecoder,
    assembler: SampleAssembler,
    report: ShellReport,
    logged: DecoderStats,
    logged_at: Instant,
}

impl Driver {
    fn session(
        &mut self,
        mut port: serialport::TTYPort,
        bus: &mut ImuPublisherBus<Ipc>,
        stale_timeout: Duration,
    ) -> SessionEnd {
        let mut buf = [0u8; 512];
        let mut last_usable = Instant::now();
        loop {
            if stop_requested() {
                return SessionEnd::Stopped;
            }
            match port.read(&mut buf) {
                Ok(0) => return SessionEnd::Lost("the line hung up".into()),
                Ok(n) => {
                    let now_ns = monotonic_ns();
                    let (assembler, report) = (&mut self.assembler, &mut self.report);
                    let bytes = buf.get(..n).unwrap_or(&[]);
                    self.decoder.push(bytes, |d| {
                        let Decoded::Reading(reading) = d else {
                            tracing::debug!("AHRS: dropped {d:?}");
                            return;
                        };
                        let Some(sample) = assembler.on_reading(reading, now_ns) else {
                            return;
                        };
                        match bus.publish(&sample) {
                            Ok(_) => {
                                report.published += 1;
                                if sample.is_usable() {
                                    report.usable += 1;
                                    last_usable = Instant::now();
                                }
                            }
                            Err(e) => {
                                if report.publish_errors == 0 {
                                    tracing::warn!("AHRS: publishing on the bus failed: {e}");
                                }
                                report.publish_errors += 1;
                            }
                        }
                    });
                }
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::TimedOut | std::io::ErrorKind::Interrupted
                    ) => {}
                Err(e) => return SessionEnd::Lost(e.to_string()),
            }
            self.log_counters();
            if last_usable.elapsed() > stale_timeout {
                return SessionEnd::Stale;
            }
        }
    }

    /// Warns when a drop counter grew, at most every [`STATS_LOG_PERIOD`].
    fn log_counters(&mut self) {
        if self.logged_at.elapsed() < STATS_LOG_PERIOD {
            return;
        }
        let now = self.decoder.stats();
        let dropped = |s: &DecoderStats| {
            s.line.checksum_errors + s.line.malformed + s.bad_fields + s.unsupported
        };
        if dropped(&now) > dropped(&self.logged) {
            tracing::warn!("AHRS: {}", describe(&now));
        }
        self.logged = now;
        self.logged_at = Instant::now();
    }
}

/// The counters in one line.
pub fn describe(s: &DecoderStats) -> String {
    format!(
        "{} readings, {} checksum errors, {} malformed, {} unsupported, {} bad fields, {} garbage bytes",
        s.readings,
        s.line.checksum_errors,
        s.line.malformed,
        s.unsupported,
        s.bad_fields,
        s.line.garbage_bytes
    )
}

fn duration_ns(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

/// Sleeps `d`, waking early on SIGTERM/SIGINT (checked every [`READ_TIMEOUT`]).
pub fn sleep_unless_stopped(d: Duration) {
    let end = Instant::now() + d;
    while !stop_requested() {
        let now = Instant::now();
        if now >= end {
            return;
        }
        std::thread::sleep((end - now).min(READ_TIMEOUT));
    }
}
