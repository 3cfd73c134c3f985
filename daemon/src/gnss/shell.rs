//! scomber-gnss's imperative shell: owns the serial port and the bus publisher, feeds the port's
//! bytes through the sans-IO [`GnssDecoder`], stamps each fix with `CLOCK_MONOTONIC` when its
//! last byte was read (the receiver's own output latency, a fraction of a second, is not
//! subtracted: navigation bridges a fix's age along the vehicle's velocity and refuses fixes
//! older than `ngc.navigation.position_fix.max_age_s`), and publishes it as a [`PositionFix`]
//! (source `gnss`) on `<prefix>/position_fix`.
//!
//! - The port absent or failing to open: warned once, retried every `reconnect_ms`.
//! - A read error: warned, the port reopened. No sentence at all for `stale_timeout_ms`:
//!   warned, the port reopened (no *fix* is normal under water and is not stale).
//! - Sentences that give no fix (no fix, HDOP too high, receiver void): counted, and logged at
//!   most once per second ([`NO_FIX_LOG_PERIOD`]) while they last. A position beyond
//!   `max_range_m` from the origin: counted and warned as often, naming the origin.
//! - SIGTERM, SIGINT: exit 0 at the next read timeout.

use std::io::Read;
use std::time::{Duration, Instant};

use crate::ahrs::shell::{READ_TIMEOUT, sleep_unless_stopped};
use crate::bus::{FixPublisherBus, FixSource, Ipc, PositionFix, monotonic_ns};
use crate::signals::stop_requested;

use super::config::GnssConfig;
use super::decoder::{GnssDecoded, GnssDecoder, GnssStats};

/// Least time between two "no fix" log lines.
pub const NO_FIX_LOG_PERIOD: Duration = Duration::from_secs(1);

/// What the fix source did, reported at exit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GnssReport {
    pub decoder: GnssStats,
    pub published: u64,
    pub opens: u64,
    pub publish_errors: u64,
}

/// Why the fix source cannot run.
#[derive(Debug, thiserror::Error)]
pub enum GnssError {
    #[error("vehicle bus: {0}")]
    Bus(#[from] crate::bus::BusError),
    #[error("gnss: origin ({0}, {1}) makes no local frame")]
    Origin(f64, f64),
}

/// Runs the fix source until SIGTERM/SIGINT.
pub fn run(prefix: &str, cfg: &GnssConfig) -> Result<GnssReport, GnssError> {
    let decoder = GnssDecoder::from_config(cfg)
        .ok_or(GnssError::Origin(cfg.origin_lat_deg, cfg.origin_lon_deg))?;
    let mut bus = FixPublisherBus::<Ipc>::open(prefix, &cfg.node_name)?;
    let mut report = GnssReport::default();
    let mut decoder = decoder;
    let mut no_fix_logged: Option<Instant> = None;
    let mut far_logged: Option<Instant> = None;
    let path = cfg.device_path.to_string_lossy().into_owned();
    let mut open_warned = false;
    'ports: while !stop_requested() {
        let mut port = match serialport::new(&path, cfg.baud)
            .timeout(READ_TIMEOUT)
            .open_native()
        {
            Ok(port) => port,
            Err(e) => {
                if !open_warned {
                    tracing::warn!(
                        "GNSS port {path}: {e}; retrying every {:?}",
                        cfg.reconnect()
                    );
                    open_warned = true;
                }
                sleep_unless_stopped(cfg.reconnect());
                continue;
            }
        };
        open_warned = false;
        report.opens += 1;
        tracing::info!("GNSS port {path} open at {} bit/s", cfg.baud);
        decoder.reset();
        let mut buf = [0u8; 512];
        let mut last_sentence = Instant::now();
        loop {
            if stop_requested() {
                break 'ports;
            }
            let bytes = match port.read(&mut buf) {
                Ok(0) => {
                    tracing::warn!("GNSS port {path}: the line hung up; reopening");
                    break;
                }
                Ok(n) => buf.get(..n).unwrap_or(&[]),
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::TimedOut | std::io::ErrorKind::Interrupted
                    ) =>
                {
                    &[]
                }
                Err(e) => {
                    tracing::warn!("GNSS port {path}: {e}; reopening");
                    break;
                }
            };
            let now_ns = monotonic_ns();
            let before = decoder.stats().line.sentences;
            decoder.push(bytes, |d| match d {
                GnssDecoded::Fix(f) => {
                    let fix = PositionFix::new(now_ns, f.x_m, f.y_m, f.sigma_m, FixSource::Gnss);
                    match bus.publish(&fix) {
                        Ok(_) => report.published += 1,
                        Err(e) => {
                            if report.publish_errors == 0 {
                                tracing::warn!("GNSS: publishing on the bus failed: {e}");
                            }
                            report.publish_errors += 1;
                        }
                    }
                    no_fix_logged = None;
                }
                GnssDecoded::OutOfRange { distance_m } => {
                    if far_logged.is_none_or(|t| t.elapsed() >= NO_FIX_LOG_PERIOD) {
                        tracing::warn!(
                            "GNSS: a fix {:.1} km from the origin ({}, {}) is beyond \
                             gnss.max_range_m = {} m and not published: is the origin right?",
                            distance_m / 1000.0,
                            cfg.origin_lat_deg,
                            cfg.origin_lon_deg,
                            cfg.max_range_m
                        );
                        far_logged = Some(Instant::now());
                    }
                }
                GnssDecoded::NoFix | GnssDecoded::HdopTooHigh(_) | GnssDecoded::Void => {
                    if no_fix_logged.is_none_or(|t| t.elapsed() >= NO_FIX_LOG_PERIOD) {
                        tracing::info!("GNSS: no fix published ({d:?})");
                        no_fix_logged = Some(Instant::now());
                    }
                }
                other => tracing::debug!("GNSS: {other:?}"),
            });
            if decoder.stats().line.sentences > before {
                last_sentence = Instant::now();
            } else if last_sentence.elapsed() > cfg.stale_timeout() {
                tracing::warn!(
                    "GNSS port {path}: no sentence for {:?} ({}); reopening",
                    cfg.stale_timeout(),
                    describe(&decoder.stats())
                );
                break;
            }
        }
        sleep_unless_stopped(cfg.reconnect());
    }
    report.decoder = decoder.stats();
    tracing::info!(
        "GNSS fix source stopping: {} fixes published, {}",
        report.published,
        describe(&report.decoder)
    );
    Ok(report)
}

/// The counters in one line.
pub fn describe(s: &GnssStats) -> String {
    format!(
        "{} fixes, {} without a fix, {} HDOP too high, {} void, {} beyond the range, \
         {} checksum errors, {} malformed, {} unsupported, {} bad fields",
        s.fixes,
        s.no_fix,
        s.hdop_too_high,
        s.void,
        s.out_of_range,
        s.line.checksum_errors,
        s.line.malformed,
        s.unsupported,
        s.bad_fields
    )
}
