//! The control loop makes no system-allocator call in steady state: the rig's counting global
//! allocator (installed by the `scomber-bench` binary, in front of scomberd's own allocator)
//! counts allocations that reached the system allocator on the calling thread while it drives
//! the daemon's real shell tick, `ControlLoop::<Ipc>::tick` (IMU receive from the bus, two
//! counter-file reads, link status copy, command service, `Core::step`, duty hand-over to a real
//! `LinkHandle`, state translation and publish), in heading hold against the bench's weaving IMU
//! ([`super::weave`], which the daemon's IMU plausibility checks accept), after a warm-up, with
//! the thread's allocation pool serving it as scomberd's control thread's does
//! (`service::rt_alloc`: iceoryx2's per-sample state); and, as the baseline, `Core::step`
//! alone on the same inputs (tests/ngc_alloc.rs asserts 0 there).
//! Times are simulated (`now_ns` advances 10 ms per tick, no sleeping).

use std::time::Duration;

use scomber_daemon::bus::{
    CommandRequest, DaemonBus, ImuPublisherBus, ImuSample, Ipc, MonitorBus, VehicleState,
};
use scomber_daemon::ngc::{Core, CoreInput, EncoderReading, ImuMeasurement};
use scomber_daemon::sabertooth::LinkHandle;
use scomber_daemon::sabertooth::MotorDuties;
use scomber_daemon::service::bus_world::BusWorld;
use scomber_daemon::service::config::DaemonConfig;
use scomber_daemon::service::control_thread::ControlLoop;
use scomber_daemon::service::encoder_file::{EncoderFile, write_count};
use scomber_daemon::service::rt_alloc;
use scomber_daemon::vocabulary::Mode;

use super::table::{Row, Value};
use scomber_rig::alloc::count;
use scomber_rig::procs::TempDir;

/// System-allocator allocations made by `f` on this thread (the rig's counting allocator,
/// which the `scomber-bench` binary installs), with the thread's pool serving it as it serves
/// scomberd's control thread: (system allocations, pool allocations).
pub fn count_allocations(f: impl FnOnce()) -> (u64, u64) {
    let pool0 = rt_alloc::stats().pool_allocs;
    rt_alloc::serve_this_thread();
    let (_, system) = count(f);
    rt_alloc::stop_serving_this_thread();
    (system, rt_alloc::stats().pool_allocs - pool0)
}

const TICK_NS: u64 = 10_000_000;

/// (allocations in `ticks` shell ticks, allocations in `ticks` core steps).
pub fn measure(ticks: usize) -> Result<(u64, u64), String> {
    let dir = TempDir::new("alloc").map_err(|e| e.to_string())?;
    let paths = super::daemon::write_config(dir.path(), "alloc", |_| {})?;
    let cfg = DaemonConfig::load(&paths.config).map_err(|e| e.to_string())?;
    let link = LinkHandle::spawn(cfg.link.clone()).map_err(|e| e.to_string())?;
    let mut control = ControlLoop::<BusWorld<Ipc>>::open(&cfg, link.duty_sender(), link.status())
        .map_err(|e| e.to_string())?;
    let mut imu =
        ImuPublisherBus::<Ipc>::open(&paths.prefix, "alloc-imu").map_err(|e| e.to_string())?;
    let mut monitor =
        MonitorBus::<Ipc>::open(&paths.prefix, "alloc-monitor").map_err(|e| e.to_string())?;
    let mut core = Core::new(&cfg.ngc).map_err(|e| e.to_string())?;
    let m = super::sensor_actuator::IdealMotors::from_config(&cfg);
    let (mut fin, mut tail) = (0.0f64, 0.0f64);
    let mut duties = (0.0f64, 0.0f64);
    let mut now = 1_000_000_000u64;
    let mut shell_allocs = 0;
    let mut core_allocs = 0;
    let warm = 500;
    for k in 0..warm + ticks {
        // The plant's part, outside the counted window.
        fin += duties.0 * m.fin_hz_per_duty * m.fin_counts_per_rev * 0.01;
        tail += duties.1 * m.tail_hz_per_duty * m.tail_counts_per_rev * 0.01;
        write_count(&paths.fin_count, fin.round() as i64).map_err(|e| e.to_string())?;
        write_count(&paths.tail_count, tail.round() as i64).map_err(|e| e.to_string())?;
        // A weave the IMU checks accept; the fin reverses every half period (3 s).
        let (heading, rate) = super::weave::at(k as f64 * TICK_NS as f64 * 1e-9);
        imu.publish(&ImuSample::new(now, heading, rate, true))
            .map_err(|e| e.to_string())?;
        if k == 5 || k == 7 {
            // Served by the tick (the reply is lost: nobody waits, the tick runs later).
            let req = if k == 5 {
                CommandRequest::set_mode(Mode::HeadingHold)
            } else {
                CommandRequest::set_heading(0.0)
            };
            let _ = monitor.send_command(&req, Duration::from_micros(1));
        }
        let input = CoreInput {
            now_s: now as f64 * 1e-9,
            imu: Some(ImuMeasurement {
                stamp_s: now as f64 * 1e-9,
                heading_rad: heading,
                yaw_rate_rad_s: rate,
                valid: true,
                sequence: 0,
            }),
            position_fix: None,
            fin_encoder: EncoderReading::Count(fin.round() as i64),
            tail_encoder: EncoderReading::Count(tail.round() as i64),
            link_up: true,
            battery_v: Some(12.0),
            driver_temperature_c: Some(30.0),
        };
        if k < warm {
            control.tick(now);
            core.step(&input, 0.01);
        } else {
            shell_allocs += count_allocations(|| control.tick(now)).0;
            core_allocs += count_allocations(|| {
                core.step(&input, 0.01);
            })
            .0;
        }
        if let Ok(Some(s)) = monitor.latest_state() {
            duties = (s.fin_duty, s.tail_duty);
            if k == warm && s.mode != Mode::HeadingHold as u32 {
                return Err(format!(
                    "allocation check: daemon loop not in heading hold (mode {})",
                    s.mode
                ));
            }
        }
        now += TICK_NS;
    }
    drop(control);
    drop(link);
    Ok((shell_allocs, core_allocs))
}

/// Allocations per call of the pieces a tick is made of, each called `calls` times on its own
/// (a separate bus prefix): a text for the row's note.
pub fn breakdown(calls: usize) -> Result<String, String> {
    let dir = TempDir::new("alloc-parts").map_err(|e| e.to_string())?;
    let paths = super::daemon::write_config(dir.path(), "parts", |_| {})?;
    let cfg = DaemonConfig::load(&paths.config).map_err(|e| e.to_string())?;
    write_count(&paths.fin_count, 42).map_err(|e| e.to_string())?;
    let mut bus =
        DaemonBus::<Ipc>::open(&paths.prefix, "parts-daemon").map_err(|e| e.to_string())?;
    let mut imu =
        ImuPublisherBus::<Ipc>::open(&paths.prefix, "parts-imu").map_err(|e| e.to_string())?;
    let _monitor =
        MonitorBus::<Ipc>::open(&paths.prefix, "parts-monitor").map_err(|e| e.to_string())?;
    let link = LinkHandle::spawn(cfg.link.clone()).map_err(|e| e.to_string())?;
    let duties = link.duty_sender();
    let mut enc = EncoderFile::new(&paths.fin_count);
    let n = calls.max(1);
    let per = |total: u64| total as f64 / n as f64;
    let (mut a_enc, mut a_imu, mut a_pub, mut a_cmd, mut a_clean, mut a_duty) = (0, 0, 0, 0, 0, 0);
    let mut pooled_pub = 0;
    for k in 0..n + 100 {
        imu.publish(&ImuSample::new(k as u64 + 1, 0.0, 0.0, true))
            .map_err(|e| e.to_string())?;
        let warm = k < 100;
        let c = |f: &mut dyn FnMut()| {
            if warm {
                f();
                (0, 0)
            } else {
                count_allocations(f)
            }
        };
        a_enc += c(&mut || drop(enc.read_count())).0;
        a_imu += c(&mut || drop(bus.latest_imu())).0;
        let (system, pooled) = c(&mut || drop(bus.publish_state(&VehicleState::default())));
        a_pub += system;
        pooled_pub += pooled;
        a_cmd += c(&mut || drop(bus.serve_commands(|_| Default::default()))).0;
        a_clean += c(&mut || {
            let _ = bus.cleanup_dead_nodes();
        })
        .0;
        a_duty += c(&mut || {
            duties.set_duties(MotorDuties {
                channel_1: 0.1,
                channel_2: 0.0,
            })
        })
        .0;
        std::thread::sleep(Duration::from_micros(200));
    }
    drop(link);
    Ok(format!(
        "system allocations per call: encoder read {:.2}, latest_imu {:.2}, publish_state {:.2} (pool {:.2}), serve_commands {:.2}, cleanup_dead_nodes {:.2}, set_duties {:.2}",
        per(a_enc),
        per(a_imu),
        per(a_pub),
        per(pooled_pub),
        per(a_cmd),
        per(a_clean),
        per(a_duty)
    ))
}

pub fn run(ticks: usize) -> Result<Vec<Row>, String> {
    if !scomber_rig::alloc::installed() {
        return Err("the counting allocator is not installed".into());
    }
    let (shell, core) = measure(ticks)?;
    let parts = breakdown(ticks.min(1000)).unwrap_or_else(|e| format!("breakdown failed: {e}"));
    Ok(vec![Row {
        figure: format!(
            "system-allocator calls in {ticks} ControlLoop::tick calls (heading hold, after 500 warm-up)"
        ),
        value: Value::Scalar(shell as f64),
        baseline_name: format!("Core::step alone, {ticks} steps"),
        baseline: Value::Scalar(core as f64),
        unit: "allocations",
        note: format!(
            "{:.2} per tick; system-allocator calls (the pool serving this thread, as scomberd's control thread), this thread only; real LinkHandle without a device (link down); {parts}",
            shell as f64 / ticks.max(1) as f64
        ),
    }])
}
