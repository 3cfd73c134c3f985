//! Straight cruise: the simulated speed matches the analytic thrust–drag balance, and the
//! trim reaches the commanded speed with the full undulating tail.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use scomber_plant::physics::model::Profile;
use scomber_plant::physics::params::VehicleParams;
use scomber_plant::physics::vehicle::{FinDriveMode, PlantInput, TailDriveMode, Vehicle};

/// Mean surge speed over whole tail beats after settling.
fn settled_speed(v: &mut Vehicle, tail_hz: f64, settle_s: f64) -> f64 {
    let input = PlantInput::default();
    v.step(&input, settle_s);
    let beats = (5.0 * tail_hz).ceil().max(5.0);
    let t = beats / tail_hz;
    let x0 = (v.state().com_x_m, v.state().com_y_m);
    v.step(&input, t);
    let x1 = (v.state().com_x_m, v.state().com_y_m);
    (x1.0 - x0.0).hypot(x1.1 - x0.1) / t
}

#[test]
fn cruise_speed_matches_analytic_thrust_drag_balance() {
    // Thin tail links (1 mm radius): their own drag and reactive forces vanish, so the balance
    // is mean Eq. 13 thrust K_T ρ A0² f² B c / 2 = Σ X_u|u| U², i.e. U = f sqrt(T₁ / D₁).
    // Without the links' damping the Munk moment would make straight swimming unstable (the
    // fish spirals), so it is switched off here.
    let mut p = VehicleParams::default_vehicle().expect("default params");
    p.body.tail_link_radii_m = [0.001; 3];
    p.body.munk_moment_factor = 0.0;
    // The corrected profile's Kirchhoff coupling conserves energy, so recoil can only cost
    // speed; Eq. 12's printed coupling terms (paper profile) feed the sway back into surge and
    // gain ~0.2 % here instead.
    p.model.profile = Profile::Corrected;
    // The caudal fin's lateral force and moment shake the chain sideways (recoil); that costs
    // speed through cross-flow drag, which the analytic balance leaves out: first without them.
    let mut p_axial = p.clone();
    p_axial.caudal_fin.lateral_coefficient = 0.0;
    p_axial.caudal_fin.moment_coefficient = 0.0;
    let exact = straight_speed(&p_axial);
    assert!(
        (exact.0 / exact.1 - 1.0).abs() < 0.01,
        "sim {} vs analytic {} m/s",
        exact.0,
        exact.1
    );
    let with_recoil = straight_speed(&p);
    assert!(
        with_recoil.0 < with_recoil.1,
        "recoil must cost speed: {with_recoil:?}"
    );
    assert!(with_recoil.0 > 0.85 * with_recoil.1, "{with_recoil:?}");
}

/// (simulated, analytic) straight cruise speed (m/s) at 2 Hz.
fn straight_speed(p: &VehicleParams) -> (f64, f64) {
    let mut v = Vehicle::new(p).expect("vehicle");
    v.set_fin_mode(FinDriveMode::ConstantCrankRate {
        crank_rate_rad_s: 0.0,
    });
    let tail_hz = 2.0;
    v.set_tail_mode(TailDriveMode::ConstantFrequency { tail_hz });
    let thrust_n = v.caudal_fin().mean_thrust_n(tail_hz);
    let drag_per_speed2 = v.straight_drag_n(1.0);
    let analytic_m_s = (thrust_n / drag_per_speed2).sqrt();
    (settled_speed(&mut v, tail_hz, 40.0), analytic_m_s)
}

#[test]
fn trim_reaches_the_commanded_speed_with_the_undulating_tail() {
    let p = VehicleParams::default_vehicle().expect("default params");
    let mut v = Vehicle::new(&p).expect("vehicle");
    v.set_fin_mode(FinDriveMode::ConstantCrankRate {
        crank_rate_rad_s: 0.0,
    });
    v.set_tail_mode(TailDriveMode::ConstantFrequency { tail_hz: 1.0 });
    let target = 0.4;
    let tail_hz = v.trim_cruise(target).expect("trim");
    assert!(tail_hz > v.analytic_cruise_tail_hz(target) * 0.5);
    let sim_m_s = settled_speed(&mut v, tail_hz, 10.0);
    assert!((sim_m_s / target - 1.0).abs() < 0.03, "{sim_m_s}");
}

#[test]
fn trim_rejects_bad_speeds() {
    let p = VehicleParams::default_vehicle().expect("default params");
    let mut v = Vehicle::new(&p).expect("vehicle");
    assert!(v.trim_cruise(f64::NAN).is_err());
    assert!(v.trim_cruise(-0.1).is_err());
    assert!(v.trim_cruise(100.0).is_err());
}

#[test]
fn motor_driven_vehicle_swims_and_counts_encoder_and_energy() {
    let p = VehicleParams::default_vehicle().expect("default params");
    let mut v = Vehicle::new(&p).expect("vehicle");
    let input = PlantInput {
        fin_duty: 0.0,
        tail_duty: 0.6,
    };
    v.step(&input, 5.0);
    let s = *v.state();
    assert!(s.tail_crank_rate_rad_s > 1.0, "{s:?}");
    assert!(s.surge_m_s > 0.02, "{s:?}");
    assert!(
        s.tail_encoder_count > 0 && s.electrical_energy_j > 0.0,
        "{s:?}"
    );
    assert!(s.tail_motor_current_a > 0.0);
    // NaN duty is treated as zero, never panics or poisons the state.
    v.step(
        &PlantInput {
            fin_duty: f64::NAN,
            tail_duty: f64::NAN,
        },
        0.5,
    );
    assert!(v.state().x_m.is_finite());
    // Fin motor forward turns the vehicle counter-clockwise (port).
    let mut w = Vehicle::new(&p).expect("vehicle");
    w.step(
        &PlantInput {
            fin_duty: 0.8,
            tail_duty: 0.0,
        },
        6.0,
    );
    assert!(w.state().heading_rad > 0.05, "{:?}", w.state());
}

/// Mean yaw rates (rad/s) over 0–50 s and 250–300 s of straight cruise at 0.4 m/s after a
/// 0.1 rad/s yaw kick.
fn yaw_after_kick(p: &VehicleParams) -> (f64, f64) {
    let mut v = Vehicle::new(p).expect("vehicle");
    v.set_fin_mode(FinDriveMode::ConstantCrankRate {
        crank_rate_rad_s: 0.0,
    });
    v.set_tail_mode(TailDriveMode::ConstantFrequency { tail_hz: 1.0 });
    v.trim_cruise(0.4).expect("trim");
    let s = *v.state();
    v.set_body_velocity(s.surge_m_s, s.sway_m_s, s.yaw_rate_rad_s + 0.1);
    let mut mean_yaw = |from_s: f64| {
        let now = v.state().time_s - s.time_s;
        v.step(&PlantInput::default(), from_s - now);
        let h0 = v.state().heading_rad;
        v.step(&PlantInput::default(), 50.0);
        (v.state().heading_rad - h0) / 50.0
    };
    let early = mean_yaw(0.0);
    let late = mean_yaw(250.0);
    (early, late)
}

#[test]
fn straight_swimming_is_directionally_stable_in_both_shipped_profiles() {
    // [5]'s robot swims straight: a yaw disturbance must die out without fin input.
    let shipped = VehicleParams::default_vehicle().expect("p");
    for profile in [Profile::Paper, Profile::Corrected] {
        let mut p = shipped.clone();
        p.model.profile = profile;
        let (early, late) = yaw_after_kick(&p);
        eprintln!("{profile:?}: early {early} late {late} rad/s");
        assert!(
            late.abs() < 0.3 * early.abs(),
            "{profile:?}: no decay: {early} -> {late} rad/s"
        );
        assert!(
            late.abs() < 0.002,
            "{profile:?}: mean yaw rate {late} rad/s"
        );
    }
    // The check can fail: with the full ideal-flow Munk moment the fish spirals.
    let mut ideal = shipped;
    ideal.model.profile = Profile::Corrected;
    ideal.body.munk_moment_factor = 1.0;
    let (_, ideal_late) = yaw_after_kick(&ideal);
    assert!(ideal_late.abs() > 0.05, "mean yaw rate {ideal_late} rad/s");
}

#[test]
fn bad_step_intervals_do_nothing_and_odd_intervals_are_exact() {
    let p = VehicleParams::default_vehicle().expect("default params");
    let mut v = Vehicle::new(&p).expect("vehicle");
    let input = PlantInput {
        fin_duty: 0.2,
        tail_duty: 0.5,
    };
    for dt in [f64::NAN, -1.0, 0.0, f64::INFINITY] {
        v.step(&input, dt);
        assert_eq!(v.state().time_s, 0.0, "dt {dt}");
    }
    // 0.0123 s is not a multiple of the 8 ms step: time must still advance exactly.
    for _ in 0..10 {
        v.step(&input, 0.0123);
    }
    assert!(
        (v.state().time_s - 0.123).abs() < 1e-12,
        "{}",
        v.state().time_s
    );
}
