//! Issue #16 step 3 in lockstep: position fixes from the emulated source (`[plant.position_fix]`)
//! correct scomberd's dead reckoning, judged on the truth.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

mod common;

use scomber_daemon::mission_file::Mission;
use scomber_daemon::ngc::{Command, PositionFixMeasurement, Waypoint};
use scomber_daemon::vocabulary::Mode;
use scomber_plant::lockstep::{Lockstep, LockstepSetup};
use scomber_plant::physics::fix_source::FixModel;
use scomber_plant::studies::mission_run::run_mission;

/// sim.toml with fixes every 10 s at 0.5 m 1σ (its `[plant.position_fix]` values: 0.2 s latency).
fn setup_with_fixes() -> LockstepSetup {
    let mut setup = common::setup();
    setup.hardware.position_fix = FixModel {
        enabled: true,
        period_s: 10.0,
        sigma_m: 0.5,
        ..setup.hardware.position_fix
    };
    setup
}

/// The target: the square with a fix every 10 s at 0.5 m σ ends within 0.5 m of its
/// last waypoint by the truth, both turn directions (without fixes the same runs end 0.19 /
/// 0.35 m away: tests/lockstep_suite.rs).
#[test]
fn the_square_with_a_fix_every_10_s_at_half_a_metre_ends_within_half_a_metre_by_the_truth() {
    let with_fixes = setup_with_fixes();
    let without = common::setup();
    assert!(
        !without.hardware.position_fix.enabled,
        "sim.toml ships with fixes off"
    );
    let ccw = std::fs::read_to_string(common::mission_path("square.toml")).unwrap();
    let cw = ccw
        .replace("name = \"square\"", "name = \"square-cw\"")
        .replace("y_m = 8.0", "y_m = -8.0");
    for text in [ccw, cw] {
        let mission = Mission::parse(&text, "square").unwrap();
        let (r, _) = run_mission(&with_fixes, &mission, 1, |_| {}).unwrap();
        println!("{}", serde_json::to_string(&r).unwrap());
        let (dr, _) = run_mission(&without, &mission, 1, |_| {}).unwrap();
        println!(
            "dead reckoning only: {}",
            serde_json::to_string(&dr).unwrap()
        );
        assert!(r.mission_complete, "{r:?}");
        assert_eq!(r.waypoints_reached_true, r.waypoints_total, "{r:?}");
        let final_error = r.final_position_error_m.unwrap();
        assert!(
            final_error <= 0.5,
            "{}: ended {final_error:.2} m from the last waypoint by the truth",
            r.mission
        );
        // One fix per 10 s of the plan, none refused.
        assert!(
            f64::from(r.position_fixes_accepted) >= (r.sim_time_s / 10.0).floor() - 1.0,
            "{r:?}"
        );
        assert_eq!(r.position_fixes_rejected, 0, "{r:?}");
        // The estimate is within its own 3σ of the truth. (Not "better than dead reckoning":
        // on the plant, whose dead-reckoning maps and sideslip are its own, dead reckoning
        // alone ends 0.09 / 0.17 m off, below what 0.5 m fixes every 10 s reach; the filter's
        // unit tests show the fixes correcting a wrong speed scale.)
        assert!(
            r.position_estimate_error_m <= 3.0 * r.position_sigma_m,
            "{:.2} m off with 1σ {:.2} m",
            r.position_estimate_error_m,
            r.position_sigma_m
        );
        assert_eq!(dr.position_fixes_accepted, 0);
    }
}

/// A mission in the lockstep, fixes on, until `t_end_s` of simulated time, with `edit` changing
/// the fix the loop is handed each period.
fn run_straight(
    setup: &LockstepSetup,
    t_end_s: f64,
    mut edit: impl FnMut(f64, &mut Option<PositionFixMeasurement>),
) -> Lockstep {
    let mut sim = Lockstep::new(setup).unwrap();
    sim.step();
    sim.command(Command::UploadMission {
        waypoints: vec![Waypoint {
            x_m: 60.0,
            y_m: 0.0,
        }],
    })
    .unwrap();
    sim.command(Command::SetSpeed { speed_bl_s: 0.5 }).unwrap();
    sim.command(Command::SetMode(Mode::Mission)).unwrap();
    while sim.time_s() < t_end_s {
        let t = sim.time_s();
        sim.step_with(|s| edit(t, &mut s.position_fix));
    }
    sim
}

/// A fix 30 m off (a tracker's wrong tag) is refused by the gate and counted; the estimate
/// does not jump. NaN and stale fixes are refused too; good fixes around them are used.
#[test]
fn outliers_nan_and_stale_fixes_are_refused_and_counted_in_lockstep() {
    let setup = setup_with_fixes();
    // Fixes arrive at 10.2, 20.2, 30.2 and 40.2 s (0.2 s latency): good, 30 m off, NaN, stale.
    let sim = run_straight(&setup, 45.0, |t, fix| {
        if let Some(f) = fix.as_mut() {
            match (t / 10.0).round() as u32 {
                2 => f.x_m += 30.0,
                3 => f.y_m = f64::NAN,
                4 => f.stamp_s -= 5.0,
                _ => {}
            }
        }
    });
    let tel = sim.output().telemetry;
    assert_eq!(tel.position_fixes_accepted, 1, "{tel:?}");
    assert_eq!(tel.position_fixes_rejected, 3, "{tel:?}");
    let truth = sim.plant();
    let err = (tel.x_m - truth.com_x_m).hypot(tel.y_m - truth.com_y_m);
    assert!(err < 1.0, "estimate {err:.2} m off after the bad fixes");
    assert!(tel.position_sigma_x_m.is_finite() && tel.position_sigma_y_m.is_finite());
}

/// Without fixes (a dive) the position's σ grows; the next fix shrinks it.
#[test]
fn sigma_grows_during_an_outage_and_shrinks_at_the_next_fix() {
    let mut setup = setup_with_fixes();
    setup.hardware.position_fix.period_s = 1.0;
    setup.hardware.position_fix.latency_s = 0.0;
    // Fixes only in the first 10 s of every 40 s.
    setup.hardware.position_fix.outage_every_s = 40.0;
    setup.hardware.position_fix.outage_s = 30.0;
    // At the end of the first surface interval (fixes every second) ...
    let mut sim = run_straight(&setup, 10.5, |_, _| {});
    let sigma_m = |sim: &Lockstep| {
        let t = sim.output().telemetry;
        t.position_sigma_x_m.hypot(t.position_sigma_y_m)
    };
    let at_surface_end = sigma_m(&sim);
    // ... after 30 s under water, and after the first fix at the next surfacing (40 s).
    let mut sigma = Vec::new();
    while sim.time_s() < 39.9 {
        sim.step();
    }
    sigma.push(sigma_m(&sim));
    while sim.time_s() < 41.5 {
        sim.step();
    }
    sigma.push(sigma_m(&sim));
    assert!(
        sigma[0] > 1.5 * at_surface_end,
        "after 30 s under water {:.3} m, at the surface {at_surface_end:.3} m",
        sigma[0]
    );
    assert!(sigma[1] < sigma[0], "{sigma:?}");
}
