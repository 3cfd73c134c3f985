//! The HIL shell: `scomber-plant hil --config configs/sim.toml`. Opens the emulated hardware
//! where the daemon's configuration says it is (the pty symlink, the counter files, the IMU
//! topic), then runs [`HilCore`] in real time on absolute `CLOCK_MONOTONIC` deadlines every
//! `plant.step_s`: read the pty (non-blocking) → driver → replies; tick the driver and the
//! physics; write the counters, publish IMU samples and the ground truth when due.
//!
//! Falling behind real time is counted and logged, never fatal. SIGTERM/SIGINT end the loop:
//! the pty symlink and counter files are removed and the bus ports dropped; exit 0. SIGUSR1
//! pulls or plugs the emulated serial cable (see [`super::signals`]).

use std::path::Path;

use scomber_daemon::bus::{BusError, Ipc, cleanup_stale_resources};
use scomber_daemon::time::{monotonic_ns, sleep_until_ns};

use super::core::HilCore;
use super::counters::CounterWriter;
use super::fix_out::FixOut;
use super::imu_sink::ImuSink;
use super::pty::EmulatedPort;
use super::signals;
use super::truth::{TruthPublisher, truth_service_name};
use crate::physics::vehicle::PlantError;
use crate::sim_config::{SimConfig, SimConfigError};

/// Seconds between status lines.
const STATUS_EVERY_S: f64 = 5.0;
/// Ticks behind at which the loop skips missed deadlines instead of bursting.
const SKIP_AFTER_TICKS: u64 = 10;
/// Largest read per syscall, bytes; the loop reads until the pty is empty (bounded).
const READ_CHUNK: usize = 256;
const MAX_READS_PER_TICK: usize = 16;

/// Why the plant could not run.
#[derive(Debug, thiserror::Error)]
pub enum HilError {
    #[error("{0}")]
    Config(#[from] SimConfigError),
    #[error("plant: {0}")]
    Plant(#[from] PlantError),
    #[error("emulated hardware: {0}")]
    Emulator(#[from] crate::emulator::EmulatorError),
    #[error("vehicle bus: {0}")]
    Bus(#[from] BusError),
    #[error(
        "cannot publish on {service} (is another scomber-plant hil running on this prefix?): {source}"
    )]
    Truth { service: String, source: BusError },
    #[error("cannot {what} {path}: {source}")]
    Io {
        what: &'static str,
        path: String,
        source: std::io::Error,
    },
}

fn io_error(what: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> HilError {
    let path = path.display().to_string();
    move |source| HilError::Io { what, path, source }
}

/// Counters for the status line (reset at each line) and the first-error warnings.
#[derive(Debug, Default)]
struct Health {
    late_ticks: u64,
    skipped_ticks: u64,
    max_late_ns: u64,
    dropped_s: f64,
    read_errors: u64,
    write_errors: u64,
    publish_errors: u64,
}

/// Runs the plant until SIGTERM/SIGINT (installs the tracing subscriber if none is). Errors
/// are start-up failures; once running, I/O trouble is logged and the loop goes on.
pub fn run_hil(config_path: &Path) -> Result<(), HilError> {
    // Journal-friendly (no colour or timestamps off a terminal); RUST_LOG overrides; a no-op
    // if the caller installed a subscriber already.
    scomber_daemon::service::logging::init("info");
    let cfg = SimConfig::load(config_path)?;
    let supply_v = cfg.vehicle.fin_motor.supply_voltage_v;
    if (cfg.plant.battery_v - supply_v).abs() > 0.01 * supply_v {
        tracing::warn!(
            battery_v = cfg.plant.battery_v,
            supply_v,
            "plant.battery_v differs from the vehicle's fin_motor.supply_voltage_v: the driver \
             reports plant.battery_v, the physics uses the vehicle's"
        );
    }
    signals::install().map_err(io_error(
        "install signal handlers for",
        Path::new("SIGTERM"),
    ))?;
    match cleanup_stale_resources::<Ipc>() {
        Ok(r) if r.cleaned > 0 || r.failed > 0 => {
            tracing::info!(?r, "cleaned shared memory left by dead processes")
        }
        Ok(_) => {}
        Err(e) => tracing::warn!("stale shared-memory cleanup failed: {e}"),
    }
    let mut core = HilCore::new(&cfg)?;
    let prefix = &cfg.daemon.bus.prefix;
    let mut imu_sink = ImuSink::open(&cfg)?;
    // One truth publisher per prefix: a second plant stops here, before touching the pty or
    // the counter files of the first.
    let mut truth_bus =
        TruthPublisher::<Ipc>::open(prefix, "scomber-plant-truth").map_err(|source| {
            HilError::Truth {
                service: truth_service_name(prefix),
                source,
            }
        })?;
    let files = &cfg.daemon.encoder_files;
    let counters = CounterWriter::start(
        &files.fin_count_path,
        &files.tail_count_path,
        cfg.plant.counter_write_hz,
    )
    .map_err(io_error("create counter files at", &files.fin_count_path))?;
    let device = &cfg.daemon.link.device_path;
    let port = EmulatedPort::create(device).map_err(io_error("create the pty at", device))?;
    tracing::info!(
        config = %cfg.path.display(),
        vehicle = %cfg.vehicle_path.display(),
        device = %device.display(),
        pty = %port.slave_path().display(),
        fin_count = %counters.fin_path().display(),
        tail_count = %counters.tail_path().display(),
        imu = %imu_sink.describe(prefix),
        truth = %truth_service_name(prefix),
        step_s = cfg.plant.step_s,
        "scomber-plant hil running"
    );

    let step_ns = (cfg.plant.step_s * 1e9).round() as u64;
    let start_ns = monotonic_ns();
    let mut fix_out = if cfg.plant.position_fix.enabled {
        let out = FixOut::open(&cfg, start_ns)?;
        tracing::info!(
            "position fixes every {} s at {} m 1 sigma on {}",
            cfg.plant.position_fix.period_s,
            cfg.plant.position_fix.sigma_m,
            out.describe(prefix)
        );
        Some(out)
    } else {
        None
    };
    let mut deadline_ns = start_ns;
    let mut next_status_s = STATUS_EVERY_S;
    let mut health = Health::default();
    let mut port = Some(port);
    let mut rx = [0u8; READ_CHUNK];
    let mut replies = Vec::with_capacity(256);
    while !signals::stop_requested() {
        deadline_ns += step_ns;
        sleep_until_ns(deadline_ns);
        let woke_ns = monotonic_ns();
        let late_ns = woke_ns.saturating_sub(deadline_ns);
        if late_ns > step_ns {
            health.late_ticks += 1;
        }
        health.max_late_ns = health.max_late_ns.max(late_ns);
        if late_ns > SKIP_AFTER_TICKS * step_ns {
            health.skipped_ticks += late_ns / step_ns;
            deadline_ns = woke_ns;
        }
        let now_s = woke_ns.saturating_sub(start_ns) as f64 * 1e-9;

        if signals::take_cable_toggle() {
            port = toggle_cable(port, device);
        }
        replies.clear();
        for _ in 0..MAX_READS_PER_TICK {
            let Some(p) = port.as_mut() else { break };
            match p.read_available(&mut rx) {
                Ok(0) => break,
                Ok(n) => core.receive(&rx[..n], now_s, &mut replies),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => break,
                Err(e) => {
                    if health.read_errors == 0 {
                        tracing::warn!("pty read failed: {e}");
                    }
                    health.read_errors += 1;
                    break;
                }
            }
        }
        if !replies.is_empty()
            && let Some(p) = port.as_mut()
            && let Err(e) = p.write_all(&replies)
        {
            if health.write_errors == 0 {
                tracing::warn!("pty write failed: {e}");
            }
            health.write_errors += 1;
        }

        let out = core.tick(now_s);
        health.dropped_s += out.dropped_s;
        if let Some(r) = out.imu
            && let Err(e) = imu_sink.send(woke_ns, &r)
        {
            if health.publish_errors == 0 {
                tracing::warn!("IMU output failed: {e}");
            }
            health.publish_errors += 1;
        }
        if let (Some(f), Some(sink)) = (out.position_fix, fix_out.as_mut())
            && let Err(e) = sink.send(&f)
        {
            if health.publish_errors == 0 {
                tracing::warn!("position fix output failed: {e}");
            }
            health.publish_errors += 1;
        }
        if let Some((fin, tail)) = out.counters {
            counters.update(fin, tail);
        }
        if let Some(mut truth) = out.truth {
            truth.stamp_ns = woke_ns;
            if let Err(e) = truth_bus.publish(&truth) {
                if health.publish_errors == 0 {
                    tracing::warn!("truth publish failed: {e}");
                }
                health.publish_errors += 1;
            }
        }
        if now_s >= next_status_s {
            next_status_s += STATUS_EVERY_S;
            log_status(
                &core,
                now_s,
                &health,
                imu_sink.sent(),
                counters.stats(),
                step_ns,
            );
            health = Health::default();
        }
    }
    tracing::info!("signal received: removing the emulated hardware");
    drop(port);
    drop(counters);
    drop(truth_bus);
    drop(imu_sink);
    if let Some(f) = fix_out {
        tracing::info!(fixes = f.sent(), "position fixes published");
    }
    tracing::info!("scomber-plant hil stopped");
    Ok(())
}

/// Pulls the cable (drops the pty, its symlink vanishes) or plugs it (a new pty at `device`).
fn toggle_cable(port: Option<EmulatedPort>, device: &Path) -> Option<EmulatedPort> {
    match port {
        Some(p) => {
            tracing::warn!(device = %device.display(), "SIGUSR1: serial cable pulled (pty removed)");
            drop(p);
            None
        }
        None => match EmulatedPort::create(device) {
            Ok(p) => {
                tracing::warn!(
                    device = %device.display(),
                    pty = %p.slave_path().display(),
                    "SIGUSR1: serial cable plugged (new pty)"
                );
                Some(p)
            }
            Err(e) => {
                tracing::error!(device = %device.display(), "SIGUSR1: cannot create the pty: {e}");
                None
            }
        },
    }
}

fn log_status(
    core: &HilCore,
    now_s: f64,
    h: &Health,
    imu_published: u64,
    (counter_writes, counter_errors): (u64, u64),
    step_ns: u64,
) {
    let s = core.vehicle().state();
    let d = core.driver();
    let stats = d.stats();
    tracing::info!(
        "t={now_s:.1}s sim={:.1}s x={:.2}m y={:.2}m heading={:.1}deg surge={:.3}m/s \
         fin_hz={:.2} tail_hz={:.2} frames={} timeouts={} timed_out={} imu={} \
         counter_writes={counter_writes} counter_errors={counter_errors} \
         late_ticks={} max_late_ms={:.2} skipped={} dropped_s={:.3} io_errors={}",
        s.time_s,
        s.x_m,
        s.y_m,
        crate::physics::imu::wrap_pi(s.heading_rad).to_degrees(),
        s.surge_m_s,
        s.fin_crank_rate_rad_s / std::f64::consts::TAU,
        s.tail_crank_rate_rad_s / std::f64::consts::TAU,
        stats.accepted,
        stats.serial_timeouts,
        d.is_timed_out(),
        imu_published,
        h.late_ticks,
        h.max_late_ns as f64 * 1e-6,
        h.skipped_ticks,
        h.dropped_s,
        h.read_errors + h.write_errors + h.publish_errors,
    );
    if h.late_ticks > 0 {
        tracing::warn!(
            late_ticks = h.late_ticks,
            max_late_ms = h.max_late_ns as f64 * 1e-6,
            step_ms = step_ns as f64 * 1e-6,
            "fell behind real time in the last {STATUS_EVERY_S} s"
        );
    }
}
