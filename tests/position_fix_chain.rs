//! Position fixes across processes: `scomber-gnss` turning a receiver's NMEA on a pty into
//! `PositionFix`es on the bus (and nothing for sentences without a fix); `scomber-plant hil`'s
//! emulated fixes on `<prefix>/position_fix` reaching `scomberd`, whose state shows them fused.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use std::time::{Duration, Instant};

use scomber_daemon::ahrs::line::sentence;
use scomber_daemon::bus::CommandRequest;
use scomber_daemon::bus::node::create_node;
use scomber_daemon::bus::services::POSITION_FIX_QOS;
use scomber_daemon::bus::{
    FixSource, Ipc, PositionFix, ServiceNames, TopicSubscriber, VehicleState,
};
use scomber_daemon::gnss::LocalFrame;
use scomber_daemon::gnss::nmea_fix::encode_gga;
use scomber_daemon::time::monotonic_ns;
use scomber_plant::hil::pty::EmulatedPort;
use scomber_rig::{Proc, Rig, SensorSetup, bin_dir};

const ORIGIN: (f64, f64) = (54.3233, 10.1394);
const UERE_M: f64 = 0.7;

/// A driver test's directory: `scomber-gnss` reading its device, origin [`ORIGIN`].
fn setup(tag: &str) -> SensorSetup {
    SensorSetup::new("gnss", tag, "ttyGNSS", |device| {
        format!(
            "[gnss]\ndevice_path = {:?}\norigin_lat_deg = {}\norigin_lon_deg = {}\n\
             uere_m = {UERE_M}\nreconnect_ms = 50\n",
            device.display().to_string(),
            ORIGIN.0,
            ORIGIN.1
        )
    })
}

/// Writes `lines` every 50 ms for `for_time`, collecting the fixes published meanwhile.
fn feed(
    port: &mut EmulatedPort,
    fixes: &mut TopicSubscriber<Ipc, PositionFix>,
    lines: &[String],
    for_time: Duration,
    stop_at_first: bool,
) -> Vec<PositionFix> {
    let end = Instant::now() + for_time;
    let mut got = Vec::new();
    while Instant::now() < end {
        for l in lines {
            port.write_all(l.as_bytes()).unwrap();
        }
        std::thread::sleep(Duration::from_millis(50));
        fixes.drain(|f| got.push(f)).unwrap();
        if stop_at_first && !got.is_empty() {
            break;
        }
    }
    got
}

#[test]
fn scomber_gnss_publishes_gga_fixes_in_the_world_frame_and_nothing_without_a_fix() {
    let setup = setup("chain");
    let mut port = EmulatedPort::create(&setup.device).unwrap();
    let mut gnss = Proc::spawn(
        "scomber-gnss",
        &bin_dir().join("scomber-gnss"),
        &["--config", &setup.config.display().to_string()],
        setup.dir.join("gnss.log"),
    );
    let node = create_node::<Ipc>("gnss-test-monitor").unwrap();
    let names = ServiceNames::new(&setup.prefix).unwrap();
    let mut fixes =
        TopicSubscriber::<Ipc, PositionFix>::open(&node, &names.position_fix, &POSITION_FIX_QOS)
            .unwrap();

    // A receiver still searching: GGA quality 0, and a void RMC. Nothing is published.
    let searching = vec![
        sentence("GPGGA,120000.00,,,,,0,00,99.9,,M,,M,,"),
        sentence("GPRMC,120000.00,V,,,,,,,151226,,,N"),
    ];
    let none = feed(
        &mut port,
        &mut fixes,
        &searching,
        Duration::from_secs(2),
        false,
    );
    assert!(none.is_empty(), "{none:?}");

    // A valid fix 12 m east and 7.5 m south of the origin, HDOP 1.4, with damage around it.
    let frame = LocalFrame::new(ORIGIN.0, ORIGIN.1).unwrap();
    let (lat, lon) = frame.to_geodetic(12.0, -7.5);
    let good = encode_gga(43_200.0, lat, lon, 1.4);
    let mut bad = good.clone();
    bad.replace_range(bad.len() - 4..bad.len() - 2, "00");
    let lines = vec![
        sentence("GPRMC,120001.00,A,5419.3980,N,01008.3640,E,0.1,0.0,151226,,,A"),
        "\u{1}garbage".to_string(),
        bad,
        good,
    ];
    let sent_ns = monotonic_ns();
    let got = feed(&mut port, &mut fixes, &lines, Duration::from_secs(5), true);
    let f = got.first().copied().expect("a fix within 5 s");
    assert!(f.is_usable(), "{f:?}");
    assert_eq!(f.source(), Some(FixSource::Gnss));
    // 4 decimals of a minute: 0.19 m of latitude, 0.11 m of longitude here.
    assert!(
        (f.x_m - 12.0).abs() < 0.1 && (f.y_m + 7.5).abs() < 0.2,
        "{f:?}"
    );
    assert!(
        (f.sigma_m - UERE_M * 1.4 / 2f64.sqrt()).abs() < 1e-6,
        "{f:?}"
    );
    assert!(f.stamp_ns >= sent_ns && f.sequence >= 1, "{f:?}");

    gnss.signal(libc::SIGTERM);
    let status = gnss
        .wait_exit(Duration::from_secs(2))
        .expect("scomber-gnss exits on SIGTERM");
    assert!(status.success(), "{status}");
    let log = std::fs::read_to_string(setup.dir.join("gnss.log")).unwrap();
    assert!(log.contains("no fix published"), "{log}");
    assert!(!log.contains(", 0 checksum errors"), "{log}");
}

#[test]
fn a_missing_gnss_table_or_a_bad_origin_is_refused_by_check() {
    let setup = setup("config");
    let check = || {
        std::process::Command::new(bin_dir().join("scomber-gnss"))
            .args(["--check", "--config"])
            .arg(&setup.config)
            .output()
            .unwrap()
    };
    let out = check();
    assert!(out.status.success(), "{out:?}");
    let text = std::fs::read_to_string(&setup.config).unwrap();
    std::fs::write(
        &setup.config,
        text.replace(
            &format!("origin_lat_deg = {}", ORIGIN.0),
            "origin_lat_deg = 95.0",
        ),
    )
    .unwrap();
    let out = check();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("gnss.origin_lat_deg"),
        "{out:?}"
    );
}

#[test]
fn the_plants_fixes_on_the_bus_are_fused_by_scomberd() {
    let mut rig = Rig::with_config(
        "fixes",
        "bus",
        "[plant.position_fix]\nenabled = true\nperiod_s = 1.0\nsigma_m = 0.3\nlatency_s = 0.1\n",
    );
    rig.start_plant();
    rig.start_daemon();
    let state = rig.wait_state(
        Duration::from_secs(20),
        "three position fixes accepted",
        |s| s.position_fixes_accepted >= 3,
    );
    eprintln!("[fixes] {state:?}");
    // At rest at the start pose: fixes every second at 0.3 m pin the estimate near the truth,
    // with a σ well below what the dead reckoning alone would grow to.
    assert_fused(&state, &rig, 0.3);
}

/// No fix gated out, the fused σ per axis below `fix_sigma_m` (the fixes were used), and the
/// estimate within 1 m of the newest truth.
fn assert_fused(state: &VehicleState, rig: &Rig, fix_sigma_m: f64) {
    assert_eq!(state.position_fixes_rejected, 0, "{state:?}");
    assert!(
        state.position_sigma_x_m < fix_sigma_m && state.position_sigma_y_m < fix_sigma_m,
        "{state:?}"
    );
    let truth = rig.last_truth.expect("truth seen");
    assert!(
        (state.x_m - truth.x_m).hypot(state.y_m - truth.y_m) < 1.0,
        "estimate ({}, {}), truth ({}, {})",
        state.x_m,
        state.y_m,
        truth.x_m,
        truth.y_m
    );
}

/// The vehicle's whole fix chain as processes: `scomber-plant hil`'s emulated receiver writes
/// `GGA` on a pty → `scomber-gnss` → `<prefix>/position_fix` → `scomberd`. The fish swims, so a
/// fix in the wrong place (a swapped axis, a sign, the wrong frame) would be gated out against
/// the dead reckoning: none is, and the fused σ shows the fixes were used.
#[test]
fn the_plants_nmea_receiver_through_scomber_gnss_is_fused_by_scomberd() {
    let mut rig = Rig::with_config(
        "nmea-fixes",
        "bus",
        "fix_output = \"nmea\"\n[plant.position_fix]\nenabled = true\nperiod_s = 1.0\n\
         sigma_m = 0.5\nlatency_s = 0.1\n",
    );
    rig.start_plant();
    rig.start_gnss();
    rig.start_daemon();
    rig.command(CommandRequest::set_speed(0.5), Duration::from_secs(5));
    rig.command(CommandRequest::set_heading(0.0), Duration::from_secs(5));
    let commanded_ns = monotonic_ns();
    rig.wait_truth(
        Duration::from_secs(40),
        "the fish 3 m from the start",
        |t| t.stamp_ns > commanded_ns && t.x_m.hypot(t.y_m) > 3.0,
    );
    let moved_ns = monotonic_ns();
    let state = rig.wait_state(
        Duration::from_secs(10),
        "two fixes accepted after the fish moved",
        |s| s.stamp_ns > moved_ns + 2_000_000_000,
    );
    eprintln!("[nmea fixes] {state:?}");
    assert!(state.position_fixes_accepted >= 5, "{state:?}");
    assert_fused(&state, &rig, 0.5);
}
