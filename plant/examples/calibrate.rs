//! Measure the controller's maps on the simulated plant and print them as configs/ngc.toml
//! rows: `cargo run -p scomber-plant --example calibrate [configs/vehicle.toml]`.
//! (Provenance of the `[ngc.*]` maps; on the vehicle they come from trials.)

use scomber_plant::physics::params::VehicleParams;
use scomber_plant::studies::calibration::{
    Channel, crank_hz_per_duty, cruise_tail_hz, steady_turn_rate_rad_s, steady_turn_speed_m_s,
    yaw_accel_rad_s2,
};

const BL_M: f64 = 0.8;

fn main() {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "configs/vehicle.toml".to_string());
    let p = match VehicleParams::load(&path) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("{path}: {e}");
            std::process::exit(2);
        }
    };
    let fail = |e: scomber_plant::physics::vehicle::PlantError| -> ! {
        eprintln!("calibration failed: {e}");
        std::process::exit(1)
    };
    println!(
        "# gear ratios (vehicle.toml): fin {} tail {}",
        p.fin_motor.gear_ratio, p.tail_motor.gear_ratio
    );
    let speeds_bl = [0.0625, 0.125, 0.25, 0.375, 0.5, 0.75, 1.0, 1.25];
    let mut tail = vec![0.0];
    let mut speed = vec![0.0];
    for s in speeds_bl {
        let v = s * BL_M;
        tail.push(cruise_tail_hz(&p, v).unwrap_or_else(|e| fail(e)));
        speed.push(v);
    }
    let row = |xs: &[f64]| {
        xs.iter()
            .map(|x| format!("{x:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "[ngc.navigation.cruise_map]\ntail_hz   = [{}]\nspeed_m_s = [{}]",
        row(&tail),
        row(&speed)
    );
    println!(
        "[ngc.tail]\nspeed_m_s = [{}]\ntail_hz   = [{}]",
        row(&speed),
        row(&tail)
    );
    let motor_hz = [0.5, 1.0, 1.5, 2.0, 3.0];
    let map_speeds_bl = [0.125, 0.25, 0.5, 1.0];
    println!(
        "[ngc.heading_control.manoeuvring_map]\nmotor_hz  = [{}]",
        row(&motor_hz)
    );
    println!(
        "speed_m_s = [{}]\nturn_rate_rad_s = [",
        row(&map_speeds_bl.map(|s| s * BL_M))
    );
    for s in map_speeds_bl {
        let rates: Vec<f64> = motor_hz
            .iter()
            .map(|&f| {
                steady_turn_rate_rad_s(&p, f, s * BL_M, 15.0, 10.0).unwrap_or_else(|e| fail(e))
            })
            .collect();
        println!("  [{}],", row(&rates));
    }
    println!("]\nturn_speed_factor = [");
    for s in map_speeds_bl {
        let v = s * BL_M;
        let factors: Vec<f64> = motor_hz
            .iter()
            .map(|&f| steady_turn_speed_m_s(&p, f, v, 30.0, 20.0).unwrap_or_else(|e| fail(e)) / v)
            .collect();
        println!("  [{}],", row(&factors));
    }
    println!("]");
    // The map is used for both directions; the starboard (reversed crank) rate at 3 Hz:
    for s in map_speeds_bl {
        let port =
            steady_turn_rate_rad_s(&p, 3.0, s * BL_M, 15.0, 10.0).unwrap_or_else(|e| fail(e));
        let stbd =
            steady_turn_rate_rad_s(&p, -3.0, s * BL_M, 15.0, 10.0).unwrap_or_else(|e| fail(e));
        println!("# 3 Hz at {s} BL/s: port {port:.4} rad/s, starboard {stbd:.4} rad/s");
    }
    for s in map_speeds_bl {
        for w in [0.5, 1.0, 2.0] {
            let a = yaw_accel_rad_s2(&p, 3.0, s * BL_M, w).unwrap_or_else(|e| fail(e));
            println!("# yaw accel at 3 Hz, {s} BL/s, first {w} s: {a:.3} rad/s^2");
        }
    }
    for d in [0.5, 0.75, 1.0] {
        let f = crank_hz_per_duty(&p, Channel::Fin, d, 0.2, 3.0, 5.0).unwrap_or_else(|e| fail(e));
        let t = crank_hz_per_duty(&p, Channel::Tail, d, 0.2, 3.0, 5.0).unwrap_or_else(|e| fail(e));
        println!("# hz_per_duty at duty {d}: fin {f:.3} tail {t:.3}");
    }
}
