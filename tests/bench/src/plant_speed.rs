//! Scenario 4: how fast the physics runs. Simulated seconds per wall second of the full
//! vehicle model (`Vehicle::step` in motor mode, both gearmotors driven, at the model's own
//! step size), against real time; and the Table 3 sweep's wall time single-threaded against
//! the same sweep on every core (`sweep::run_sweep`).

use std::time::Instant;

use super::Sizes;
use super::table::{Row, Value};
use scomber_plant::physics::params::VehicleParams;
use scomber_plant::physics::vehicle::{FinDriveMode, PlantInput, TailDriveMode, Vehicle};
use scomber_plant::studies::sweep::{self, SweepSettings};

/// Simulated seconds per wall second over `sim_s` simulated seconds.
pub fn real_time_factor(params: &VehicleParams, sim_s: f64) -> Result<f64, String> {
    let mut v = Vehicle::new(params).map_err(|e| e.to_string())?;
    v.set_fin_mode(FinDriveMode::Motor);
    v.set_tail_mode(TailDriveMode::Motor);
    let dt = v.step_size_s();
    let steps = (sim_s / dt).ceil().max(1.0) as usize;
    let input = PlantInput {
        fin_duty: 0.75,
        tail_duty: 0.5,
    };
    let t0 = Instant::now();
    for _ in 0..steps {
        v.step(&input, dt);
    }
    let wall = t0.elapsed().as_secs_f64();
    Ok(steps as f64 * dt / wall.max(1e-9))
}

pub fn run(sizes: &Sizes) -> Result<Vec<Row>, String> {
    let params = VehicleParams::default_vehicle().map_err(|e| e.to_string())?;
    let rtf = real_time_factor(&params, sizes.plant_sim_s)?;
    let mut rows = vec![Row {
        figure: "vehicle model (Vehicle::step, motor mode) speed".into(),
        value: Value::Scalar(rtf),
        baseline_name: "real time".into(),
        baseline: Value::Scalar(1.0),
        unit: "sim-s per wall-s",
        note: format!("{} s simulated at the model's step", sizes.plant_sim_s),
    }];
    let motor: &[f64] = if sizes.full_sweep {
        &sweep::PAPER_MOTOR_HZ
    } else {
        &sweep::PAPER_MOTOR_HZ[..1]
    };
    let speeds: &[f64] = if sizes.full_sweep {
        &sweep::PAPER_SPEED_BL_S
    } else {
        &sweep::PAPER_SPEED_BL_S[..2]
    };
    let settings = SweepSettings::default();
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    let time = |threads: usize| -> Result<f64, String> {
        let t0 = Instant::now();
        sweep::run_sweep(&params, motor, speeds, &settings, threads).map_err(|e| e.to_string())?;
        Ok(t0.elapsed().as_secs_f64())
    };
    let parallel = time(cores)?;
    let single = time(1)?;
    rows.push(Row {
        figure: format!(
            "Table 3 sweep ({} cells) wall time, {cores} threads",
            motor.len() * speeds.len()
        ),
        value: Value::Scalar(parallel),
        baseline_name: "the same sweep, 1 thread".into(),
        baseline: Value::Scalar(single),
        unit: "s",
        note: "ratio < 1 = parallel speed-up".into(),
    });
    Ok(rows)
}
