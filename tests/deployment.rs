//! Deployment artefacts: the systemd units verify, the plant and the daemon agree on the fin's
//! feathered crank angle.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

mod common;

#[test]
fn systemd_units_pass_systemd_analyze_verify() {
    let script = common::repo().join("systemd/verify.sh");
    let out = std::process::Command::new("bash")
        .arg(&script)
        .output()
        .expect("run systemd/verify.sh (needs systemd-analyze)");
    assert!(
        out.status.success(),
        "systemd-analyze verify failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn daemon_parks_the_fins_where_the_plant_feathers_them() {
    let cfg = common::sim_config();
    let vehicle = scomber_plant::physics::vehicle::Vehicle::new(&cfg.vehicle).unwrap();
    let plant_park = vehicle.fin_drive().mechanism.parking_crank_rad();
    let daemon_park = cfg.daemon.ngc.fin_drive.park_crank_rad;
    let diff = scomber_daemon::ngc::table::wrap_pi(plant_park - daemon_park);
    assert!(
        diff.abs() < 0.01,
        "plant parks at {plant_park} rad, daemon at {daemon_park} rad"
    );
}
