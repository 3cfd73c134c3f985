//! Integrator convergence with step size on the full plant (turning, tail beating): the error
//! against a fine reference falls at RK4's order, and the configured step is well converged.
//!
//! The paper profile's fin force is switched on and off at the power stroke's ends (C_n = 1.1
//! in phase 1, 0 otherwise, as §3.2 prints it), a jump in the forcing that fixed-step RK4
//! integrates at first order; the running-fin trajectory test below therefore uses the
//! corrected profile (continuous forcing with kinks), and the paper profile is checked on what
//! the sweep reports.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use scomber_plant::physics::model::Profile;
use scomber_plant::physics::params::VehicleParams;
use scomber_plant::physics::vehicle::{FinDriveMode, PlantInput, TailDriveMode, Vehicle};
use scomber_plant::studies::sweep::{SweepSettings, run_cell};

fn run(step_s: f64, duration_s: f64) -> [f64; 3] {
    run_with(step_s, duration_s, 2.0)
}

/// Straight start, tail at 1.7 Hz, fin crank at `fin_hz` (0 = parked: smooth forcing, the
/// shipped paper profile; running fins: the corrected profile, whose fin forcing is continuous).
fn run_with(step_s: f64, duration_s: f64, fin_hz: f64) -> [f64; 3] {
    let mut p = VehicleParams::default_vehicle().expect("default params");
    p.model.profile = if fin_hz == 0.0 {
        Profile::Paper
    } else {
        Profile::Corrected
    };
    let mut v = Vehicle::new(&p).expect("vehicle");
    v.set_step_size_s(step_s);
    v.set_fin_mode(FinDriveMode::ConstantCrankRate {
        crank_rate_rad_s: std::f64::consts::TAU * fin_hz,
    });
    v.set_tail_mode(TailDriveMode::ConstantFrequency { tail_hz: 1.7 });
    v.step(&PlantInput::default(), duration_s);
    let s = v.state();
    [s.x_m, s.y_m, s.heading_rad]
}

fn err(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (0.8 * (a[2] - b[2])).powi(2)).sqrt()
}

#[test]
fn smooth_forcing_converges_at_fourth_order() {
    // Fins parked: the tail's forcing is smooth, so RK4 shows its order.
    let reference = run_with(0.5e-3, 3.0, 0.0);
    let e1 = err(run_with(0.02, 3.0, 0.0), reference);
    let e2 = err(run_with(0.01, 3.0, 0.0), reference);
    let order = (e1 / e2).log2();
    eprintln!("smooth: errors {e1:e} {e2:e}, order {order:.2}");
    assert!((order - 4.0).abs() < 0.6, "observed order {order:.2}");
}

/// With the fins running, the Geneva's pitch-rate jumps and the Cn(α) kink make the forcing
/// non-smooth, so the order drops once the step resolves them; the error at the configured
/// step must still be tiny.
#[test]
fn error_falls_with_step_size_and_configured_step_is_converged() {
    let duration = 3.0;
    let reference = run(0.25e-3, duration);
    let configured = VehicleParams::default_vehicle().expect("p").sim.step_s;
    let steps = [0.02, 0.01, 0.005];
    let errors: Vec<f64> = steps
        .iter()
        .map(|&h| err(run(h, duration), reference))
        .collect();
    // Observed order between successive halvings.
    let order = (errors[0] / errors[1]).log2();
    eprintln!("errors {errors:?}, order {order:.2}");
    assert!(errors[0] > errors[1] && errors[1] > errors[2], "{errors:?}");
    assert!(order > 2.5, "observed order {order:.2} (errors {errors:?})");
    // The configured step (8 ms) is converged to a hundredth of a millimetre over 3 s.
    assert!(configured <= 0.01, "configured step {configured} s");
    let at_configured = err(run(configured, duration), reference);
    assert!(
        at_configured < 1e-5,
        "error {at_configured} m at the configured step"
    );
}

/// Paper profile: the calibration cell's radius at the configured step is within 1.5 % of the
/// radius at a quarter of it (measured: 3.152 BL at 8 ms, 3.176 BL at 2 ms).
#[test]
fn paper_profile_calibration_cell_is_converged_at_the_configured_step() {
    let p = VehicleParams::default_vehicle().expect("default params");
    let mut fine = p.clone();
    fine.sim.step_s = p.sim.step_s / 4.0;
    let s = SweepSettings::default();
    let r = |p: &VehicleParams| {
        run_cell(p, 1.0, 0.25, &s)
            .expect("cell")
            .radius_bl
            .expect("radius")
    };
    let (coarse_bl, fine_bl) = (r(&p), r(&fine));
    assert!(
        (coarse_bl / fine_bl - 1.0).abs() < 0.015,
        "{coarse_bl} BL at {} s vs {fine_bl} BL at {} s",
        p.sim.step_s,
        fine.sim.step_s
    );
}
