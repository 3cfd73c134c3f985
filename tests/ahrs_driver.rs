//! `scomber-ahrs` as a process: sentences written on a pty (as the sensor's USB adapter would
//! deliver them) come out as `ImuSample`s on the bus, in the bus frames; damaged sentences are
//! dropped without losing step; the line vanishing and returning is survived; SIGTERM exits 0.
//! And the vehicle's whole chain as separate processes: `scomber-plant hil` presenting its IMU
//! as a serial AHRS on a pty → `scomber-ahrs` → bus → `scomberd` → serial → the emulated
//! Sabertooth: a commanded heading is reached by the truth, and killing the driver raises the
//! daemon's IMU fault (the heading came through it, nowhere else).

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use std::f64::consts::FRAC_PI_2;
use std::time::{Duration, Instant};

use scomber_daemon::ahrs::line::sentence;
use scomber_daemon::ahrs::nmea0183::{encode_hdt, encode_rot};
use scomber_daemon::ahrs::vectornav::{Ymr, encode};
use scomber_daemon::bus::CommandRequest;
use scomber_daemon::bus::node::create_node;
use scomber_daemon::bus::services::IMU_QOS;
use scomber_daemon::bus::{ImuSample, Ipc, ServiceNames, TopicSubscriber};
use scomber_daemon::ngc::table::wrap_pi;
use scomber_daemon::time::monotonic_ns;
use scomber_daemon::vocabulary::{Fault, Mode};
use scomber_plant::hil::pty::EmulatedPort;
use scomber_rig::{Proc, Rig, SensorSetup, angle_diff, bin_dir, configs_dir};

/// A driver test's directory: `scomber-ahrs` reading its device with a 400 ms stale timeout.
fn setup(tag: &str) -> SensorSetup {
    SensorSetup::new("ahrs", tag, "ttyAHRS", |device| {
        format!(
            "[ahrs]\ndevice_path = {:?}\nstale_timeout_ms = 400\nreconnect_ms = 50\n",
            device.display().to_string()
        )
    })
}

fn start_ahrs(setup: &SensorSetup) -> Proc {
    Proc::spawn(
        "scomber-ahrs",
        &bin_dir().join("scomber-ahrs"),
        &["--config", &setup.config.display().to_string()],
        setup.dir.join("ahrs.log"),
    )
}

/// Writes `lines` every 20 ms until a sample satisfying `want` arrives (or 5 s pass).
fn feed_until(
    port: &mut EmulatedPort,
    imu: &mut TopicSubscriber<Ipc, ImuSample>,
    lines: &[String],
    want: impl Fn(&ImuSample) -> bool,
) -> ImuSample {
    let end = Instant::now() + Duration::from_secs(5);
    let mut seen = Vec::new();
    while Instant::now() < end {
        for l in lines {
            port.write_all(l.as_bytes()).unwrap();
        }
        std::thread::sleep(Duration::from_millis(20));
        let mut found = None;
        imu.drain(|s| {
            if want(&s) {
                found = Some(s);
            }
            seen.push(s);
        })
        .unwrap();
        if let Some(s) = found {
            return s;
        }
    }
    panic!(
        "no wanted sample within 5 s; last seen: {:?}",
        seen.iter().rev().take(3).collect::<Vec<_>>()
    );
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    wrap_pi(a - b).abs() < tol
}

#[test]
fn sentences_on_the_serial_line_become_imu_samples_on_the_bus() {
    let setup = setup("chain");
    let mut port = EmulatedPort::create(&setup.device).unwrap();
    let mut ahrs = start_ahrs(&setup);
    let node = create_node::<Ipc>("ahrs-test-monitor").unwrap();
    let names = ServiceNames::new(&setup.prefix).unwrap();
    let mut imu = TopicSubscriber::<Ipc, ImuSample>::open(&node, &names.imu, &IMU_QOS).unwrap();

    // VN-100: yaw 30° (clockwise from north), turning 0.1 rad/s clockwise, level.
    let ymr = Ymr {
        yaw_deg: 30.0,
        pitch_deg: 0.0,
        roll_deg: 0.0,
        mag_gauss: [0.2, 0.0, 0.4],
        accel_m_s2: [0.0, 0.0, -9.81],
        gyro_rad_s: [0.0, 0.0, 0.1],
    };
    // Damage around it: noise, a sentence with a wrong checksum, one cut short.
    let mut bad = sentence("VNYMR,+090.000,+000.000,+000.000,0,0,0,0,0,0,0,0,0");
    bad.replace_range(bad.len() - 4..bad.len() - 2, "00");
    let lines = vec![
        "\u{1}\u{7f}noise".to_string(),
        bad,
        "$VNYMR,+090.0".to_string(),
        encode(&ymr),
    ];
    let s = feed_until(&mut port, &mut imu, &lines, |s| s.is_usable());
    assert!(
        close(s.heading_rad, FRAC_PI_2 - 30f64.to_radians(), 1e-6),
        "{s:?}"
    );
    assert!((s.yaw_rate_rad_s + 0.1).abs() < 1e-6, "{s:?}");
    assert!(s.stamp_ns > 0 && s.sequence > 0);

    // A compass/gyro unit on NMEA 0183: heading due west, turning 60 deg/min to port.
    let nmea = vec![encode_rot(-60.0), encode_hdt(270.0)];
    let s = feed_until(&mut port, &mut imu, &nmea, |s| {
        s.is_usable() && close(s.heading_rad, std::f64::consts::PI, 1e-3)
    });
    assert!((s.yaw_rate_rad_s - 1f64.to_radians()).abs() < 1e-6, "{s:?}");

    // The cable pulled and plugged back: the driver reopens and carries on.
    drop(port);
    std::thread::sleep(Duration::from_millis(300));
    let mut port = EmulatedPort::create(&setup.device).unwrap();
    let east = Ymr {
        yaw_deg: 90.0,
        ..ymr
    };
    let s = feed_until(&mut port, &mut imu, &[encode(&east)], |s| {
        s.is_usable() && close(s.heading_rad, 0.0, 1e-6)
    });
    assert!(s.is_usable());

    ahrs.signal(libc::SIGTERM);
    let status = ahrs
        .wait_exit(Duration::from_secs(2))
        .expect("scomber-ahrs exits on SIGTERM");
    assert!(status.success(), "{status}");
    let log = std::fs::read_to_string(setup.dir.join("ahrs.log")).unwrap();
    assert!(log.contains("reopening"), "{log}");
    assert!(
        log.contains("checksum errors") && !log.contains(", 0 checksum errors"),
        "{log}"
    );
}

#[test]
fn a_missing_ahrs_table_or_a_bad_value_is_refused_before_anything_opens() {
    let setup = setup("config");
    let run = |text: String| {
        std::fs::write(&setup.config, text).unwrap();
        std::process::Command::new(bin_dir().join("scomber-ahrs"))
            .args(["--check", "--config"])
            .arg(&setup.config)
            .output()
            .unwrap()
    };
    // onboard.toml without its [ahrs] table (the last one), its include made absolute.
    let text = std::fs::read_to_string(configs_dir().join("onboard.toml")).unwrap();
    let without = &text[..text.find("\n[ahrs]").expect("onboard.toml has [ahrs]")];
    let ngc = configs_dir().join("ngc.toml").display().to_string();
    let out = run(without.replace("include = [\"ngc.toml\"]", &format!("include = [{ngc:?}]")));
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no [ahrs] table"));
    let onboard = configs_dir().join("onboard.toml").display().to_string();
    let out = run(format!("include = [{onboard:?}]\n[ahrs]\nbaud = 1234\n"));
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("ahrs.baud = 1234"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = run(format!("include = [{onboard:?}]\n"));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The daemon steers the plant by the plant's emulated serial AHRS, read by scomber-ahrs.
fn heading_reached_through_the_serial_ahrs(imu_output: &str) {
    let reached = 5f64.to_radians();
    let mut rig = Rig::with_imu_output(&format!("chain-{imu_output}"), imu_output);
    rig.start_plant();
    rig.start_ahrs();
    rig.start_daemon();
    let commanded_ns = monotonic_ns();
    rig.command(CommandRequest::set_speed(0.25), Duration::from_secs(5));
    rig.command(
        CommandRequest::set_heading(FRAC_PI_2),
        Duration::from_secs(5),
    );
    let state = rig.wait_state(Duration::from_secs(40), "the estimate at 90°", |s| {
        s.stamp_ns > commanded_ns
            && s.mode() == Some(Mode::HeadingHold)
            && angle_diff(s.heading_rad, FRAC_PI_2).abs() < reached
    });
    let imu_faults =
        Fault::ImuStale as u32 | Fault::ImuInvalid as u32 | Fault::ImuExtraPublisher as u32;
    assert_eq!(state.fault_flags & imu_faults, 0, "{state:?}");
    rig.wait_truth(Duration::from_secs(10), "the true heading at 90°", |t| {
        t.stamp_ns > state.stamp_ns && angle_diff(t.heading_rad, FRAC_PI_2).abs() < reached
    });
    // The only IMU publisher is the driver: without it the daemon has no heading.
    rig.ahrs
        .as_ref()
        .expect("scomber-ahrs running")
        .signal(libc::SIGKILL);
    rig.ahrs.as_mut().unwrap().wait_exit(Duration::from_secs(2));
    rig.ahrs = None;
    let killed_ns = monotonic_ns();
    rig.wait_state(Duration::from_secs(5), "the IMU-stale fault", |s| {
        s.stamp_ns > killed_ns && s.fault_flags & Fault::ImuStale as u32 != 0
    });
}

#[test]
fn the_daemon_steers_by_an_emulated_vn100_through_scomber_ahrs() {
    heading_reached_through_the_serial_ahrs("vectornav");
}

#[test]
fn the_daemon_steers_by_an_emulated_nmea_compass_through_scomber_ahrs() {
    heading_reached_through_the_serial_ahrs("nmea");
}
