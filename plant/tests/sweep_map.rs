//! The 20-cell manoeuvring map: every cell settles under both profiles, the calibration cell of
//! the paper profile, the paper's trends (radius falls with motor frequency, rises with speed),
//! the circle fit against the kinematic radius.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use scomber_plant::physics::model::Profile;
use scomber_plant::physics::params::VehicleParams;
use scomber_plant::studies::sweep::{
    self, CellResult, PAPER_MOTOR_HZ, PAPER_SPEED_BL_S, SweepSettings,
};

fn sweep(profile: Profile) -> Vec<CellResult> {
    let mut p = VehicleParams::default_vehicle().expect("default params");
    p.model.profile = profile;
    sweep::run_sweep(
        &p,
        &PAPER_MOTOR_HZ,
        &PAPER_SPEED_BL_S,
        &SweepSettings::default(),
        2,
    )
    .expect("sweep")
}

fn radius(cells: &[CellResult], m: f64, s: f64) -> f64 {
    cells
        .iter()
        .find(|c| c.motor_hz == m && c.speed_bl_s == s)
        .and_then(|c| c.radius_bl)
        .expect("cell present with a radius")
}

/// Every cell has a radius; the circle fit agrees with the kinematic radius within 2 %, or
/// the cell says why not (then within `max_disagreement`).
fn check_complete_and_monotone(cells: &[CellResult], max_disagreement: f64) {
    assert_eq!(cells.len(), 20);
    for c in cells {
        assert!(c.radius_bl.is_some(), "{c:?}");
        let (fit, kin) = (
            c.radius_bl.unwrap_or(0.0),
            c.kinematic_radius_bl.unwrap_or(0.0),
        );
        let d = (fit / kin - 1.0).abs();
        assert_eq!(d > 0.02, !c.note.is_empty(), "{c:?}");
        assert!(d <= max_disagreement, "{c:?}");
    }
    for &s in &PAPER_SPEED_BL_S {
        for w in PAPER_MOTOR_HZ.windows(2) {
            assert!(
                radius(cells, w[1], s) < radius(cells, w[0], s),
                "radius must fall with motor Hz at {s} BL/s"
            );
        }
    }
    for &m in &PAPER_MOTOR_HZ {
        for w in PAPER_SPEED_BL_S.windows(2) {
            assert!(
                radius(cells, m, w[1]) > radius(cells, m, w[0]),
                "radius must rise with speed at {m} Hz"
            );
        }
    }
}

#[test]
fn paper_profile_map_is_complete_with_the_calibration_cell() {
    let cells = sweep(Profile::Paper);
    check_complete_and_monotone(&cells, 0.02);
    for c in &cells {
        assert!(c.arc_rad > 0.5, "{c:?}");
    }
    let cal = radius(&cells, 1.0, 0.25);
    assert!((cal / 3.15 - 1.0).abs() < 0.02, "calibration cell {cal} BL");
    // The fins are a pure couple: the turn keeps nearly the cruise speed (measured 0.89 in the
    // tightest turn, 3 Hz / 0.125 BL/s, where the tail links' cross-flow drag grows, and up to
    // 1.03 elsewhere, the printed coupling terms feeding sway into surge).
    for c in &cells {
        assert!((c.turn_speed_ratio - 1.0).abs() < 0.15, "{c:?}");
    }
}

#[test]
fn corrected_profile_map_is_complete_and_the_fins_slow_the_turn() {
    let cells = sweep(Profile::Corrected);
    check_complete_and_monotone(&cells, 0.1);
    // The fins' drag slows the fish, most where f/V is large.
    for c in &cells {
        assert!(c.turn_speed_ratio < 1.0, "{c:?}");
    }
}

#[test]
fn single_and_parallel_runs_agree() {
    let p = VehicleParams::default_vehicle().expect("default params");
    let s = SweepSettings::default();
    let a = sweep::run_sweep(&p, &[2.0, 3.0], &[0.5], &s, 1).expect("sweep");
    let b = sweep::run_sweep(&p, &[2.0, 3.0], &[0.5], &s, 2).expect("sweep");
    assert_eq!(a, b);
}

#[test]
fn an_unsettled_cell_is_reported_not_an_abort() {
    let p = VehicleParams::default_vehicle().expect("default params");
    // Too little time to settle: every cell comes back, without a radius and with the reason.
    let s = SweepSettings {
        max_time_s: 1.0,
        ..SweepSettings::default()
    };
    let cells = sweep::run_sweep(&p, &[1.0, 3.0], &[0.25], &s, 1).expect("sweep");
    assert_eq!(cells.len(), 2);
    for c in &cells {
        assert!(c.radius_bl.is_none(), "{c:?}");
        assert!(c.note.contains("no steady turn"), "{c:?}");
    }
}
