//! The 20-cell manoeuvring map: the calibration cell, and the trends of the paper (radius falls
//! with motor frequency, rises with speed).

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use scomber_plant::physics::params::VehicleParams;
use scomber_plant::studies::sweep::{self, PAPER_MOTOR_HZ, PAPER_SPEED_BL_S, SweepSettings};

#[test]
fn full_map_has_20_cells_calibration_cell_and_monotone_trends() {
    let p = VehicleParams::default_vehicle().expect("default params");
    let cells = sweep::run_sweep(
        &p,
        &PAPER_MOTOR_HZ,
        &PAPER_SPEED_BL_S,
        &SweepSettings::default(),
        2,
    )
    .expect("sweep");
    assert_eq!(cells.len(), 20);
    let at = |m: f64, s: f64| {
        cells
            .iter()
            .find(|c| c.motor_hz == m && c.speed_bl_s == s)
            .map(|c| c.radius_bl)
            .expect("cell present")
    };
    let cal = at(1.0, 0.25);
    assert!((cal / 3.15 - 1.0).abs() < 0.05, "calibration cell {cal} BL");
    for &s in &PAPER_SPEED_BL_S {
        for w in PAPER_MOTOR_HZ.windows(2) {
            assert!(
                at(w[1], s) < at(w[0], s),
                "radius must fall with motor Hz at {s} BL/s"
            );
        }
    }
    for &m in &PAPER_MOTOR_HZ {
        for w in PAPER_SPEED_BL_S.windows(2) {
            assert!(
                at(m, w[1]) > at(m, w[0]),
                "radius must rise with speed at {m} Hz"
            );
        }
    }
    // The turn is held at the cell's swimming speed.
    for c in &cells {
        let v = c.speed_bl_s * p.body.body_length_m;
        assert!((c.turn_speed_m_s / v - 1.0).abs() < 0.03, "{c:?}");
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
