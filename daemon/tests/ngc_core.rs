//! NGC core: command validation, failsafes, encoder faults, manual drive, parking, bad `dt`.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use scomber_daemon::ngc::sim_test::{Harness, SimPlant, SimPlantParams};
use scomber_daemon::ngc::table::wrap_pi;
use scomber_daemon::ngc::{Command, Core, CoreInput, EncoderReading, NgcConfig, Waypoint};
use scomber_daemon::vocabulary::{Fault, FinDirection, Mode, RejectReason};

#[derive(serde::Deserialize)]
struct File {
    ngc: NgcConfig,
}

fn config() -> NgcConfig {
    let f: File = toml::from_str(include_str!("../../configs/ngc.toml")).unwrap();
    // The maps of configs/ngc.toml describe the physics plant; these tests run the simple one.
    scomber_daemon::ngc::sim_test::test_plant_config(&f.ngc)
}

const DT: f64 = 0.01;

fn harness_with(cfg: &NgcConfig, params: SimPlantParams) -> Harness {
    let mut h = Harness::new(Core::new(cfg).unwrap(), SimPlant::new(params, 0.0), DT);
    h.step();
    h
}

fn cruising(speed_bl_s: f64) -> Harness {
    let mut h = harness_with(&config(), SimPlantParams::default());
    h.core.command(Command::SetSpeed { speed_bl_s }).unwrap();
    h.core
        .command(Command::SetHeading { heading_rad: 0.0 })
        .unwrap();
    h.run_for(10.0, |_, _| {});
    h
}

/// Step the harness with a hook that edits the input first.
fn step_with(h: &mut Harness, edit: impl Fn(&mut CoreInput)) -> scomber_daemon::ngc::CoreOutput {
    let mut input = h.plant.input();
    edit(&mut input);
    let out = h.core.step(&input, DT);
    h.plant.step(out.fin_duty, out.tail_duty, DT);
    h.last = out;
    out
}

fn assert_rejected_unchanged(h: &Harness, cmd: Command, reason: RejectReason) {
    let mut a = h.core.clone();
    let mut b = h.core.clone();
    let err = a.command(cmd.clone()).expect_err("must be rejected");
    assert_eq!(err.reason, reason, "{cmd:?}: {}", err.message);
    assert!(!err.message.is_empty());
    // Nothing changed: both cores produce identical outputs on the same inputs.
    let mut plant = h.plant.clone();
    for _ in 0..200 {
        let input = plant.input();
        let oa = a.step(&input, DT);
        let ob = b.step(&input, DT);
        assert_eq!(oa, ob, "{cmd:?} changed the core");
        plant.step(oa.fin_duty, oa.tail_duty, DT);
    }
}

#[test]
fn non_finite_and_out_of_range_commands_are_rejected_with_nothing_changed() {
    let h = cruising(0.25);
    use Command::*;
    use RejectReason::*;
    let cases = [
        (
            SetHeading {
                heading_rad: f64::NAN,
            },
            NotFinite,
        ),
        (
            SetHeading {
                heading_rad: f64::INFINITY,
            },
            NotFinite,
        ),
        (SetHeading { heading_rad: 1e9 }, OutOfRange),
        (
            SetSpeed {
                speed_bl_s: f64::NAN,
            },
            NotFinite,
        ),
        (
            SetSpeed {
                speed_bl_s: f64::NEG_INFINITY,
            },
            NotFinite,
        ),
        (SetSpeed { speed_bl_s: -0.1 }, OutOfRange),
        (SetSpeed { speed_bl_s: 5.0 }, OutOfRange),
        (
            Manual {
                fin_hz_signed: f64::NAN,
                tail_hz: 1.0,
            },
            NotFinite,
        ),
        (
            Manual {
                fin_hz_signed: 1.0,
                tail_hz: f64::INFINITY,
            },
            NotFinite,
        ),
        (
            Manual {
                fin_hz_signed: 0.2,
                tail_hz: 1.0,
            },
            OutOfRange,
        ),
        (
            Manual {
                fin_hz_signed: -4.0,
                tail_hz: 1.0,
            },
            OutOfRange,
        ),
        (
            Manual {
                fin_hz_signed: 1.0,
                tail_hz: 9.0,
            },
            OutOfRange,
        ),
        (UploadMission { waypoints: vec![] }, BadMission),
        (
            UploadMission {
                waypoints: vec![Waypoint { x_m: 0.0, y_m: 0.0 }; 257],
            },
            BadMission,
        ),
        (
            UploadMission {
                waypoints: vec![Waypoint {
                    x_m: f64::NAN,
                    y_m: 0.0,
                }],
            },
            NotFinite,
        ),
        (
            UploadMission {
                waypoints: vec![Waypoint { x_m: 1e6, y_m: 0.0 }],
            },
            OutOfRange,
        ),
        (SetMode(Mode::Mission), BadMission),
    ];
    for (cmd, reason) in cases {
        assert_rejected_unchanged(&h, cmd, reason);
    }
}

#[test]
fn imu_stale_enters_failsafe_parks_fins_and_stops_tail() {
    let mut h = cruising(0.25);
    // Start a turn so the fins are driven when the IMU goes away.
    h.core
        .command(Command::SetHeading { heading_rad: 1.5 })
        .unwrap();
    h.run_for(1.0, |_, _| {});
    assert!(h.last.telemetry.fin_engaged);
    assert!(h.last.tail_duty.abs() > 0.01);
    h.plant.imu_dropout = true;
    let mut t_failsafe = None;
    let mut t = 0.0;
    h.run_for(5.0, |_, out| {
        t += DT;
        if out.telemetry.mode == Mode::Failsafe && t_failsafe.is_none() {
            t_failsafe = Some(t);
            // Tail stopped at once.
            assert_eq!(out.tail_duty, 0.0);
        }
        if t_failsafe.is_some() {
            assert_eq!(out.tail_duty, 0.0);
            assert!(!out.telemetry.fin_engaged);
        }
    });
    let t_fs = t_failsafe.expect("failsafe entered");
    let stale_s = h.core.config().navigation.imu_stale_s;
    assert!(
        t_fs > stale_s - 0.02 && t_fs < stale_s + 0.05,
        "after {t_fs} s"
    );
    let tel = h.last.telemetry;
    assert!(tel.faults.contains(Fault::ImuStale));
    assert!(tel.fin_parked, "fins parked: {tel:?}");
    assert_eq!(h.last.fin_duty, 0.0);
    let park = h.core.config().fin_drive.park_crank_rad;
    assert!(
        wrap_pi(tel.fin_crank_rad - park).abs() < 0.15,
        "crank {}",
        tel.fin_crank_rad
    );
    // Leaving failsafe for a heading mode is refused while the IMU is stale.
    let err = h
        .core
        .command(Command::SetMode(Mode::HeadingHold))
        .unwrap_err();
    assert_eq!(err.reason, RejectReason::FaultActive);
    // The IMU comes back: the fault clears, the mode stays Failsafe until commanded.
    h.plant.imu_dropout = false;
    h.run_for(3.0, |_, _| {});
    assert!(!h.last.telemetry.faults.contains(Fault::ImuStale));
    assert_eq!(h.last.telemetry.mode, Mode::Failsafe);
    h.core.command(Command::SetMode(Mode::HeadingHold)).unwrap();
    assert_eq!(h.core.mode(), Mode::HeadingHold);
}

#[test]
fn imu_invalid_flag_enters_failsafe() {
    let mut h = cruising(0.25);
    for _ in 0..5 {
        step_with(&mut h, |i| {
            if let Some(m) = i.imu.as_mut() {
                m.valid = false;
            }
        });
    }
    assert_eq!(h.last.telemetry.mode, Mode::Failsafe);
    assert!(h.last.telemetry.faults.contains(Fault::ImuInvalid));
    assert_eq!(h.last.tail_duty, 0.0);
    // A NaN heading is invalid too.
    let mut h = cruising(0.25);
    step_with(&mut h, |i| {
        if let Some(m) = i.imu.as_mut() {
            m.heading_rad = f64::NAN;
        }
    });
    assert!(h.last.telemetry.faults.contains(Fault::ImuInvalid));
    assert!(h.last.telemetry.heading_est_rad.is_finite());
}

#[test]
fn fin_encoder_frozen_while_driven_stops_fin_motor_and_latches() {
    let mut h = cruising(0.25);
    h.core
        .command(Command::SetHeading { heading_rad: 1.5 })
        .unwrap();
    h.run_for(0.5, |_, _| {});
    assert!(h.last.fin_duty.abs() > 0.3);
    h.plant.fin_encoder_frozen = true;
    h.run_for(1.0, |_, _| {});
    let tel = h.last.telemetry;
    assert!(tel.faults.contains(Fault::FinEncoderFrozen), "{tel:?}");
    assert_eq!(h.last.fin_duty, 0.0);
    // Reaction is stop_motor: the mode and the tail carry on.
    assert_eq!(tel.mode, Mode::HeadingHold);
    assert!(h.last.tail_duty.abs() > 0.01);
    // Latched even when the encoder moves again, until the operator changes mode.
    h.plant.fin_encoder_frozen = false;
    h.run_for(0.5, |_, _| {});
    assert!(h.last.telemetry.faults.contains(Fault::FinEncoderFrozen));
    assert_eq!(h.last.fin_duty, 0.0);
    h.core.command(Command::SetMode(Mode::HeadingHold)).unwrap();
    h.run_for(0.5, |_, _| {});
    assert!(!h.last.telemetry.faults.contains(Fault::FinEncoderFrozen));
}

#[test]
fn encoder_read_errors_stop_that_motor_until_readings_return() {
    let mut h = cruising(0.25);
    for _ in 0..10 {
        step_with(&mut h, |i| i.tail_encoder = EncoderReading::ReadError);
        assert_eq!(h.last.tail_duty, 0.0);
        assert!(h.last.telemetry.faults.contains(Fault::TailEncoderRead));
    }
    h.run_for(2.0, |_, _| {});
    assert!(!h.last.telemetry.faults.contains(Fault::TailEncoderRead));
    assert!(h.last.tail_duty.abs() > 0.01);
    assert!((h.last.telemetry.tail_hz_measured - 1.0).abs() < 0.2);
}

#[test]
fn battery_low_reacts_and_link_down_zeroes_duties() {
    let mut h = cruising(0.25);
    step_with(&mut h, |i| i.battery_v = Some(9.0));
    assert!(h.last.telemetry.faults.contains(Fault::BatteryLow));
    assert_eq!(h.last.telemetry.mode, Mode::Failsafe);

    let mut h = cruising(0.25);
    for _ in 0..20 {
        step_with(&mut h, |i| i.link_up = false);
        assert!(h.last.telemetry.faults.contains(Fault::LinkDown));
        assert_eq!((h.last.fin_duty, h.last.tail_duty), (0.0, 0.0));
    }
    assert_eq!(h.last.telemetry.mode, Mode::HeadingHold, "link_down = warn");
    h.run_for(3.0, |_, _| {});
    assert!(!h.last.telemetry.faults.contains(Fault::LinkDown));
    assert!(h.last.tail_duty.abs() > 0.01);
}

#[test]
fn bad_dt_is_safe_and_changes_nothing() {
    let mut h = cruising(0.25);
    let before = h.last;
    let input = h.plant.input();
    let mut c = h.core.clone();
    for dt in [0.0, -0.01, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(h.core.step(&input, dt), before);
    }
    assert_eq!(h.core.step(&input, DT), c.step(&input, DT));
    // A huge dt is clamped, not integrated blindly.
    let out = h.core.step(&input, 1e6);
    assert!(out.fin_duty.is_finite() && out.tail_duty.is_finite());
    assert!(out.telemetry.x_m.is_finite());
}

#[test]
fn manual_drive_runs_fin_in_the_commanded_direction() {
    let mut h = harness_with(&config(), SimPlantParams::default());
    for (f, dir) in [(2.0, FinDirection::Port), (-1.5, FinDirection::Starboard)] {
        h.core
            .command(Command::Manual {
                fin_hz_signed: f,
                tail_hz: 1.0,
            })
            .unwrap();
        h.run_for(3.0, |_, _| {});
        let tel = h.last.telemetry;
        assert_eq!(tel.mode, Mode::Manual);
        assert_eq!(tel.fin_direction, dir);
        assert!((tel.fin_hz_measured - f).abs() < 0.1, "{tel:?}");
        assert!((tel.tail_hz_measured - 1.0).abs() < 0.1, "{tel:?}");
        assert!((h.plant.fin_hz - f).abs() < 0.1);
    }
    // Stop: tail winds down, fins park feathered, duties reach exactly 0.
    h.core.command(Command::Stop).unwrap();
    h.run_for(6.0, |_, _| {});
    let tel = h.last.telemetry;
    assert_eq!(tel.mode, Mode::Idle);
    assert!(tel.fin_parked);
    assert_eq!((h.last.fin_duty, h.last.tail_duty), (0.0, 0.0));
    let park = h.core.config().fin_drive.park_crank_rad;
    let tol = h.core.config().fin_drive.park_tolerance_rad;
    assert!(wrap_pi(tel.fin_crank_rad - park).abs() <= 3.0 * tol);
}

#[test]
fn encoder_counter_wrap_is_seamless() {
    let mut cfg = config();
    cfg.encoders.fin.counter_modulus = 1 << 14; // wraps every ~3 s at 3 Hz (1920 counts/rev)
    cfg.encoders.tail.counter_modulus = 1 << 14;
    let params = SimPlantParams {
        counter_modulus: 1 << 14,
        ..SimPlantParams::default()
    };
    let mut h = harness_with(&cfg, params);
    h.core
        .command(Command::Manual {
            fin_hz_signed: 3.0,
            tail_hz: 2.0,
        })
        .unwrap();
    h.run_for(2.0, |_, _| {});
    h.run_for(20.0, |p, out| {
        assert!((out.telemetry.fin_hz_measured - p.fin_hz).abs() < 0.2);
        assert!((out.telemetry.tail_hz_measured - p.tail_hz).abs() < 0.2);
    });
}

#[test]
fn mission_end_hold_heading_keeps_swimming_on_the_last_leg() {
    let mut cfg = config();
    cfg.guidance.end_of_mission = scomber_daemon::ngc::config::EndOfMission::HoldHeading;
    let mut h = harness_with(&cfg, SimPlantParams::default());
    h.core
        .command(Command::UploadMission {
            waypoints: vec![Waypoint { x_m: 0.0, y_m: 6.0 }],
        })
        .unwrap();
    h.core
        .command(Command::SetSpeed { speed_bl_s: 0.5 })
        .unwrap();
    h.core.command(Command::SetMode(Mode::Mission)).unwrap();
    h.run_for(120.0, |_, _| {});
    let tel = h.last.telemetry;
    assert!(tel.mission_complete);
    assert_eq!(tel.mode, Mode::HeadingHold);
    assert!((tel.heading_setpoint_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    assert!(h.last.tail_duty.abs() > 0.01);
}

/// A 300 ms stall of the loop with the fin motor running at +1 Hz: the motors keep turning
/// (the driver holds its last duty), the next step sees the whole stall's count change. The
/// speed must come from the time that really elapsed, so the fin demand never reverses; the
/// stall is a loop-overrun fault.
#[test]
fn a_stall_of_the_loop_does_not_reverse_the_fin_motor_and_raises_loop_overrun() {
    let cfg = config();
    assert!(
        0.3 > cfg.rates.max_step_s,
        "the stall must exceed max_step_s"
    );
    let mut h = harness_with(&cfg, SimPlantParams::default());
    h.core
        .command(Command::Manual {
            fin_hz_signed: 1.0,
            tail_hz: 1.0,
        })
        .unwrap();
    h.run_for(3.0, |_, _| {});
    let before = h.last;
    assert!(before.fin_duty > 0.0 && before.tail_duty > 0.0);
    assert!(!before.telemetry.faults.contains(Fault::LoopOverrun));
    // The stall: the plant runs on with the last duties; the core is not stepped.
    for _ in 0..30 {
        h.plant.step(before.fin_duty, before.tail_duty, DT);
    }
    let input = h.plant.input();
    let out = h.core.step(&input, 0.3 + DT);
    assert!(out.telemetry.faults.contains(Fault::LoopOverrun));
    assert!((out.telemetry.loop_overrun_s - (0.3 + DT)).abs() < 1e-12);
    assert!(
        out.telemetry.fin_hz_measured > 0.5 && out.telemetry.fin_hz_measured < 1.5,
        "fin speed over the stall: {} Hz",
        out.telemetry.fin_hz_measured
    );
    h.plant.step(out.fin_duty, out.tail_duty, DT);
    let mut min_fin = out.fin_duty;
    let mut min_tail = out.tail_duty;
    h.run_for(0.5, |_, o| {
        min_fin = min_fin.min(o.fin_duty);
        min_tail = min_tail.min(o.tail_duty);
    });
    assert!(
        min_fin > 0.0,
        "fin duty reversed after the stall: min {min_fin} (before {})",
        before.fin_duty
    );
    assert!(
        min_tail > 0.5 * before.tail_duty,
        "tail duty collapsed after the stall: min {min_tail} (before {})",
        before.tail_duty
    );
    // Held, then cleared; the warn reaction keeps the mode.
    assert!(h.last.telemetry.faults.contains(Fault::LoopOverrun));
    assert_eq!(h.core.mode(), Mode::Manual);
    h.run_for(cfg.failsafe.loop_overrun_hold_s + 0.1, |_, _| {});
    assert!(!h.last.telemetry.faults.contains(Fault::LoopOverrun));
}

#[test]
fn loop_overrun_with_the_failsafe_reaction_stops_the_vehicle() {
    let mut cfg = config();
    cfg.failsafe.loop_overrun = scomber_daemon::ngc::config::Reaction::Failsafe;
    let mut h = harness_with(&cfg, SimPlantParams::default());
    h.core
        .command(Command::Manual {
            fin_hz_signed: 1.0,
            tail_hz: 1.0,
        })
        .unwrap();
    h.run_for(2.0, |_, _| {});
    let input = h.plant.input();
    let out = h.core.step(&input, 0.5);
    assert_eq!(out.telemetry.mode, Mode::Failsafe);
    assert_eq!(out.tail_duty, 0.0, "tail stopped");
    assert!(
        !out.telemetry.fin_engaged,
        "fin drive released (it parks the fins)"
    );
}

#[test]
fn driver_over_temperature_is_raised_from_the_read_back() {
    let cfg = config();
    let mut h = harness_with(&cfg, SimPlantParams::default());
    h.core
        .command(Command::Manual {
            fin_hz_signed: 1.0,
            tail_hz: 1.0,
        })
        .unwrap();
    h.run_for(1.0, |_, _| {});
    let hot = cfg.failsafe.driver_temperature_max_c + 10.0;
    let out = step_with(&mut h, |i| i.driver_temperature_c = Some(hot));
    assert!(out.telemetry.faults.contains(Fault::DriverOverTemperature));
    assert_eq!(
        out.telemetry.mode,
        Mode::Failsafe,
        "configs/ngc.toml: failsafe"
    );
}

#[test]
fn implausible_imu_data_is_named_and_not_steered_on() {
    // A yaw rate no fin stroke can drive.
    let mut h = cruising(0.25);
    for _ in 0..3 {
        step_with(&mut h, |i| {
            if let Some(m) = i.imu.as_mut() {
                m.yaw_rate_rad_s = 19.0;
            }
        });
    }
    assert!(
        h.last
            .telemetry
            .faults
            .contains(Fault::ImuYawRateImplausible)
    );
    assert_eq!(h.last.telemetry.mode, Mode::Failsafe);
    assert_eq!(h.last.tail_duty, 0.0);

    // A heading flipping between 0 and π each sample, the gyro saying nothing turns.
    let mut h = cruising(0.25);
    for k in 0..10 {
        step_with(&mut h, |i| {
            if let Some(m) = i.imu.as_mut() {
                m.heading_rad = if k % 2 == 0 {
                    0.0
                } else {
                    std::f64::consts::PI
                };
                m.yaw_rate_rad_s = 0.0;
            }
        });
    }
    assert!(
        h.last
            .telemetry
            .faults
            .contains(Fault::ImuHeadingInconsistent)
    );
    assert_eq!(h.last.telemetry.mode, Mode::Failsafe);

    // A second publisher and a 10 kHz feed.
    let mut h = cruising(0.25);
    let t = h.plant.input().now_s;
    h.core.observe_imu_feed(t, 1, 0);
    h.core.observe_imu_feed(t + 1.0, 2, 10_000);
    step_with(&mut h, |_| {});
    let faults = h.last.telemetry.faults;
    assert!(faults.contains(Fault::ImuExtraPublisher), "{faults:?}");
    assert!(faults.contains(Fault::ImuSampleRate), "{faults:?}");
    assert_eq!(h.last.telemetry.mode, Mode::Failsafe);
}
