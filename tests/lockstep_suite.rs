//! The lockstep suite: the daemon's core against the full plant, in virtual time.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

mod common;

use scomber_daemon::mission_file::Mission;
use scomber_plant::studies::mission_run::run_mission;
use scomber_plant::studies::step_response::run_step;

#[test]
fn every_shipped_mission_completes() {
    let setup = common::setup();
    for path in common::missions() {
        let mission = Mission::load(&path).unwrap();
        let (report, _) = run_mission(&setup, &mission, 1, |_| {}).unwrap();
        println!(
            "{}: {}",
            common::name(&path),
            serde_json::to_string(&report).unwrap()
        );
        assert!(
            report.mission_complete,
            "{} did not complete: {report:?}",
            common::name(&path)
        );
        assert!(
            report.faults.is_empty(),
            "{} raised faults: {:?}",
            common::name(&path),
            report.faults
        );
        assert_eq!(report.waypoints_reached, report.waypoints_total);
    }
}

#[test]
fn ninety_degree_step_at_quarter_body_length_settles_near_the_physical_limit_both_ways() {
    let setup = common::setup();
    for heading_deg in [90.0, -90.0] {
        let r = run_step(&setup, heading_deg, 0.25, 60.0).unwrap();
        println!("{}", serde_json::to_string(&r).unwrap());
        let settle = r
            .settling_time_s
            .unwrap_or_else(|| panic!("{heading_deg}° step never settled: {r:?}"));
        let min = r
            .min_time_s
            .unwrap_or_else(|| panic!("no minimum time for {heading_deg}°: {r:?}"));
        assert!(
            settle <= 1.5 * min,
            "{heading_deg}°: settled in {settle:.2} s, limit {min:.2} s (ratio {:.2} > 1.5)",
            settle / min
        );
        assert!(
            r.overshoot_deg <= 5.0,
            "{heading_deg}°: overshoot {:.2}° > 5°",
            r.overshoot_deg
        );
    }
}

#[test]
fn straight_cruise_heading_hold_is_tight_and_leaves_the_fins_mostly_parked() {
    let setup = common::setup();
    let mission = Mission::parse(
        "name = 'straight'\nspeed_bl_s = 0.25\ntime_limit_s = 200\n[[heading_leg]]\nheading_deg = 0.0\nuntil = 'elapsed'\nhold_s = 120.0\n",
        "straight",
    )
    .unwrap();
    let (r, _) = run_mission(&setup, &mission, 7, |_| {}).unwrap();
    println!("{}", serde_json::to_string(&r).unwrap());
    assert!(r.mission_complete);
    assert!(
        r.heading_rmse_deg < 2.0,
        "heading RMS {:.2}° ≥ 2°",
        r.heading_rmse_deg
    );
    assert!(
        r.fin_duty < 0.20,
        "fins engaged {:.1} % of the time ≥ 20 %",
        100.0 * r.fin_duty
    );
}

#[test]
fn the_same_seed_gives_the_same_report_bit_for_bit() {
    let setup = common::setup();
    let mission = Mission::load(&common::mission_path("zigzag.toml")).unwrap();
    let (a, ta) = run_mission(&setup, &mission, 42, |_| {}).unwrap();
    let (b, tb) = run_mission(&setup, &mission, 42, |_| {}).unwrap();
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    assert_eq!(ta.samples.len(), tb.samples.len());
    assert!(
        ta.samples
            .iter()
            .zip(&tb.samples)
            .all(|(x, y)| x.x_m.to_bits() == y.x_m.to_bits()
                && x.heading_rad.to_bits() == y.heading_rad.to_bits())
    );
    let (c, _) = run_mission(&setup, &mission, 43, |_| {}).unwrap();
    assert_ne!(
        a.heading_rmse_deg.to_bits(),
        c.heading_rmse_deg.to_bits(),
        "another seed must change the noise"
    );
}
