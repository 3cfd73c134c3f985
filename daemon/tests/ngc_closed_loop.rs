//! Closed-loop tests of the NGC core against the simple test plant (`ngc::sim_test`):
//! heading steps over a grid of speeds, heading hold under the tail-beat ripple, waypoints.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use scomber_daemon::ngc::sim_test::{Harness, SimPlant, SimPlantParams};
use scomber_daemon::ngc::table::wrap_pi;
use scomber_daemon::ngc::{BODY_LENGTH_M, Command, Core, NgcConfig, Waypoint};
use scomber_daemon::vocabulary::Mode;

#[derive(serde::Deserialize)]
struct File {
    ngc: NgcConfig,
}

fn config() -> NgcConfig {
    let text = include_str!("../../configs/ngc.toml");
    let f: File = toml::from_str(text).expect("example config parses");
    f.ngc.validate().expect("example config valid");
    let c = scomber_daemon::ngc::sim_test::test_plant_config(&f.ngc);
    c.validate().expect("test-plant config valid");
    c
}

const DT: f64 = 0.01;

/// Cruise at `speed_bl_s` holding heading 0 until steady.
fn cruising(params: SimPlantParams, speed_bl_s: f64) -> Harness {
    let core = Core::new(&config()).unwrap();
    let mut h = Harness::new(core, SimPlant::new(params, 0.0), DT);
    h.step();
    h.core.command(Command::SetSpeed { speed_bl_s }).unwrap();
    h.core
        .command(Command::SetHeading { heading_rad: 0.0 })
        .unwrap();
    h.run_for(20.0, |_, _| {});
    h
}

#[derive(Debug)]
#[allow(dead_code)] // fields are read through Debug in failure messages
struct StepResult {
    settle_s: Option<f64>,
    overshoot_deg: f64,
    engagements: u32,
    /// Shortest time between two engagements, s (infinite if fewer than two).
    min_gap_s: f64,
    horizon_s: f64,
    final_err_deg: f64,
    min_time_s: f64,
}

fn heading_step(params: SimPlantParams, speed_bl_s: f64, delta_deg: f64) -> StepResult {
    let mut h = cruising(params, speed_bl_s);
    let min_time_s =
        h.plant
            .min_turn_time_s(delta_deg.to_radians(), h.core.config().fin_drive.max_hz, DT);
    let psi0 = h.plant.psi_rad;
    let target = psi0 + delta_deg.to_radians();
    let e0 = h.last.telemetry.fin_engagements;
    h.core
        .command(Command::SetHeading {
            heading_rad: wrap_pi(target),
        })
        .unwrap();
    let sgn = delta_deg.signum();
    let mut overshoot: f64 = 0.0;
    let mut last_outside = 0.0;
    let mut t = 0.0;
    let horizon = 30.0 + 4.0 * min_time_s;
    let mut last_count = e0;
    let mut last_engage_t = f64::NEG_INFINITY;
    let mut min_gap_s = f64::INFINITY;
    h.run_for(horizon, |p, out| {
        t += DT;
        if out.telemetry.fin_engagements != last_count {
            last_count = out.telemetry.fin_engagements;
            min_gap_s = min_gap_s.min(t - last_engage_t);
            last_engage_t = t;
        }
        let err = wrap_pi(p.psi_rad - target);
        overshoot = overshoot.max(sgn * err);
        if err.abs() > 5f64.to_radians() {
            last_outside = t;
        }
    });
    let final_err = wrap_pi(h.plant.psi_rad - target).to_degrees();
    StepResult {
        settle_s: (last_outside < horizon - 10.0).then_some(last_outside),
        overshoot_deg: overshoot.to_degrees(),
        engagements: h.last.telemetry.fin_engagements - e0,
        min_gap_s,
        horizon_s: horizon,
        final_err_deg: final_err,
        min_time_s,
    }
}

#[test]
fn heading_steps_converge_without_chatter_over_speeds() {
    for speed in [0.125, 0.25, 0.5, 1.0] {
        for delta in [30.0, -30.0, 90.0, -90.0, 170.0, -170.0] {
            let r = heading_step(SimPlantParams::default(), speed, delta);
            println!("speed {speed} BL/s step {delta} deg: {r:?}");
            let settle = r
                .settle_s
                .unwrap_or_else(|| panic!("did not settle: {speed} {delta} {r:?}"));
            assert!(r.final_err_deg.abs() < 3.0, "{speed} {delta} {r:?}");
            assert!(r.overshoot_deg < 5.0, "{speed} {delta} {r:?}");
            // No chatter: engagements are seconds apart, and few (the low-damping body
            // coasts after a release and drifts back out of the deadband now and then).
            assert!(r.min_gap_s > 3.0, "chatter: {speed} {delta} {r:?}");
            let allowed = 2 + (r.horizon_s / 8.0) as u32;
            assert!(r.engagements <= allowed, "chatter: {speed} {delta} {r:?}");
            assert!(settle < 3.0 * r.min_time_s + 5.0, "{speed} {delta} {r:?}");
        }
    }
}

#[test]
fn ninety_degree_step_at_quarter_bl_s_is_near_the_physical_minimum() {
    for delta in [90.0, -90.0] {
        let r = heading_step(SimPlantParams::default(), 0.25, delta);
        println!(
            "90 deg at 0.25 BL/s: {r:?}, ratio {:?}",
            r.settle_s.map(|s| s / r.min_time_s)
        );
        let settle = r.settle_s.expect("settles");
        assert!(settle <= 1.5 * r.min_time_s, "{r:?}");
        assert!(r.overshoot_deg <= 5.0, "{r:?}");
    }
}

#[test]
fn heading_hold_under_tail_ripple_rarely_engages() {
    for speed in [0.125, 0.25, 1.0] {
        let params = SimPlantParams {
            ripple_deg: 4.0,
            // A small steady yaw disturbance (e.g. an asymmetric tail) needing occasional trims.
            // 0.0005 N m drifts the body at ~0.5 deg/s at 0.125 BL/s.
            disturbance_n_m: 0.0005,
            ..SimPlantParams::default()
        };
        let mut h = cruising(params, speed);
        let (mut n, mut engaged, mut sq) = (0usize, 0usize, 0.0);
        let e0 = h.last.telemetry.fin_engagements;
        h.run_for(120.0, |p, out| {
            n += 1;
            if out.telemetry.fin_engaged {
                engaged += 1;
            }
            sq += wrap_pi(p.psi_rad).powi(2);
        });
        let rms_deg = (sq / n as f64).sqrt().to_degrees();
        let frac = engaged as f64 / n as f64;
        let engagements = h.last.telemetry.fin_engagements - e0;
        println!(
            "hold at {speed} BL/s: rms {rms_deg:.2} deg, engaged {frac:.3}, {engagements} engagements"
        );
        assert!(rms_deg < 2.0, "rms {rms_deg}");
        assert!(frac < 0.2, "engaged fraction {frac}");
        assert!(engagements < 40, "engagements {engagements}");
    }
}

#[test]
fn heading_hold_without_disturbance_never_engages() {
    let params = SimPlantParams {
        ripple_deg: 5.0,
        ..SimPlantParams::default()
    };
    let mut h = cruising(params, 0.25);
    let e0 = h.last.telemetry.fin_engagements;
    let mut parked_at_end = false;
    h.run_for(60.0, |_, out| parked_at_end = out.telemetry.fin_parked);
    assert_eq!(
        h.last.telemetry.fin_engagements, e0,
        "chased the tail ripple"
    );
    assert!(parked_at_end);
    assert_eq!(h.last.fin_duty, 0.0);
}

#[test]
fn square_mission_completes() {
    let core = Core::new(&config()).unwrap();
    let mut h = Harness::new(core, SimPlant::new(SimPlantParams::default(), 0.0), DT);
    h.step();
    let side = 10.0;
    let wps = vec![
        Waypoint {
            x_m: side,
            y_m: 0.0,
        },
        Waypoint {
            x_m: side,
            y_m: side,
        },
        Waypoint {
            x_m: 0.0,
            y_m: side,
        },
        Waypoint { x_m: 0.0, y_m: 0.0 },
    ];
    h.core
        .command(Command::UploadMission { waypoints: wps })
        .unwrap();
    h.core
        .command(Command::SetSpeed { speed_bl_s: 0.25 })
        .unwrap();
    h.core.command(Command::SetMode(Mode::Mission)).unwrap();
    let mut max_index = 0;
    let mut t_done = None;
    let mut t = 0.0;
    h.run_for(900.0, |_, out| {
        t += DT;
        max_index = max_index.max(out.telemetry.waypoint_index);
        if out.telemetry.mission_complete && t_done.is_none() {
            t_done = Some(t);
        }
    });
    let tel = h.last.telemetry;
    println!(
        "square: done at {t_done:?} s, plant at ({:.2}, {:.2}), estimate ({:.2}, {:.2})",
        h.plant.x_m, h.plant.y_m, tel.x_m, tel.y_m
    );
    assert!(tel.mission_complete, "index {max_index}");
    assert_eq!(tel.mode, Mode::Idle, "end of mission action idle");
    // The estimate ended within the acceptance radius of the last waypoint (0, 0)
    // (plus the coasting distance after the tail stops).
    assert!(tel.x_m.hypot(tel.y_m) < 2.0, "{tel:?}");
    // Dead reckoning with a 5 % speed-map error: the plant is within a few BL of it.
    assert!(
        (h.plant.x_m - tel.x_m).hypot(h.plant.y_m - tel.y_m) < 4.0 * BODY_LENGTH_M,
        "dead-reckoning error"
    );
}

#[test]
fn robust_to_a_mismatched_plant() {
    // The manoeuvring map and braking acceleration in config are assumptions; the plant's
    // fin moment and damping may differ. Steps must still converge without chatter.
    for (k, c) in [(0.7, 1.0), (1.4, 1.0), (1.0, 3.0), (1.6, 3.0)] {
        let base = SimPlantParams::default();
        let params = SimPlantParams {
            fin_moment_n_m_per_hz2: base.fin_moment_n_m_per_hz2 * k,
            yaw_speed_damping_n_s: base.yaw_speed_damping_n_s * c,
            ..base
        };
        for speed in [0.125, 0.25, 1.0] {
            for delta in [30.0, -90.0] {
                let r = heading_step(params.clone(), speed, delta);
                println!("moment x{k} damping x{c} speed {speed} step {delta}: {r:?}");
                let settle = r.settle_s.unwrap_or_else(|| panic!("{r:?}"));
                assert!(r.overshoot_deg < 5.0, "{r:?}");
                assert!(r.min_gap_s > 3.0, "{r:?}");
                assert!(settle < 2.0 * r.min_time_s + 3.0, "{r:?}");
            }
        }
    }
}

#[test]
fn noisy_biased_imu_still_converges_and_holds() {
    // IMU noise 0.5 deg / 0.5 deg/s (1 sigma) and a 0.3 deg/s gyro bias.
    let noisy = |seed| SimPlantParams {
        heading_noise_deg: 0.5,
        gyro_noise_deg_s: 0.5,
        gyro_bias_deg_s: 0.3,
        seed,
        ..SimPlantParams::default()
    };
    for (seed, speed, delta) in [
        (1, 0.25, 90.0),
        (2, 0.25, -90.0),
        (3, 0.125, 30.0),
        (4, 1.0, -170.0),
    ] {
        let r = heading_step(noisy(seed), speed, delta);
        println!("noisy step {speed} {delta}: {r:?}");
        let settle = r.settle_s.unwrap_or_else(|| panic!("{r:?}"));
        assert!(r.overshoot_deg < 5.0, "{r:?}");
        assert!(r.min_gap_s > 3.0, "{r:?}");
        assert!(settle < 2.0 * r.min_time_s + 3.0, "{r:?}");
    }
    let mut h = cruising(
        SimPlantParams {
            disturbance_n_m: 0.0005,
            ..noisy(5)
        },
        0.25,
    );
    let e0 = h.last.telemetry.fin_engagements;
    let (mut n, mut engaged, mut sq) = (0usize, 0usize, 0.0);
    h.run_for(120.0, |p, out| {
        n += 1;
        engaged += usize::from(out.telemetry.fin_engaged);
        sq += wrap_pi(p.psi_rad).powi(2);
    });
    let rms_deg = (sq / n as f64).sqrt().to_degrees();
    let frac = engaged as f64 / n as f64;
    let engagements = h.last.telemetry.fin_engagements - e0;
    println!("noisy hold: rms {rms_deg:.2} deg, engaged {frac:.3}, {engagements} engagements");
    assert!(engagements > 0, "the disturbance needs trims");
    assert!(rms_deg < 2.0 && frac < 0.2, "rms {rms_deg} engaged {frac}");
}

#[test]
fn least_squares_fit_filter_also_closes_the_loop() {
    let mut cfg = config();
    cfg.navigation.heading_filter = scomber_daemon::ngc::config::HeadingFilterKind::Fit;
    for delta in [90.0_f64, -90.0] {
        let mut h = Harness::new(
            Core::new(&cfg).unwrap(),
            SimPlant::new(SimPlantParams::default(), 0.0),
            DT,
        );
        h.step();
        h.core
            .command(Command::SetSpeed { speed_bl_s: 0.25 })
            .unwrap();
        h.core
            .command(Command::SetHeading { heading_rad: 0.0 })
            .unwrap();
        h.run_for(20.0, |_, _| {});
        let target: f64 = delta.to_radians();
        h.core
            .command(Command::SetHeading {
                heading_rad: target,
            })
            .unwrap();
        let (mut t, mut last_outside, mut overshoot) = (0.0, 0.0, 0.0_f64);
        h.run_for(40.0, |p, _| {
            t += DT;
            let e = wrap_pi(p.psi_rad - target);
            overshoot = overshoot.max(delta.signum() * e);
            if e.abs() > 5f64.to_radians() {
                last_outside = t;
            }
        });
        let min_time = h.plant.min_turn_time_s(target, 3.0, DT);
        println!("fit filter {delta}: settle {last_outside:.2} s, min {min_time:.2} s");
        assert!(
            last_outside <= 1.5 * min_time,
            "{last_outside} vs {min_time}"
        );
        assert!(overshoot.to_degrees() < 5.0);
    }
}
