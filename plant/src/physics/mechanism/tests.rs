use std::f64::consts::{FRAC_PI_2, PI, TAU};

use super::*;

pub(crate) fn paper_params() -> MechanismParams {
    MechanismParams {
        yaw_sweep_deg: 90.0,
        quick_return_ratio: 3.0,
        glyph_pivot_distance_m: 0.03,
        geneva_slots: 4,
        geneva_pins: 2,
        crank_offset_deg: 0.0,
        crank_inertia_kg_m2: 2e-5,
    }
}

fn mech() -> Mechanism {
    Mechanism::new(&paper_params()).expect("paper mechanism builds")
}

#[test]
fn table1_phase_boundary_yaw_angles_within_half_degree() {
    let m = mech();
    let bounds = m.phase_boundaries_crank_rad();
    let expected_deg = [45.0, 135.0, 108.5, 71.5];
    for (crank, want) in bounds.iter().zip(expected_deg) {
        let got = m.kinematics(*crank, 1.0, 0.0).yaw_rad.to_degrees();
        assert!(
            (got - want).abs() < 0.5,
            "γ at {crank} rad: {got} deg, Table 1 {want} deg"
        );
    }
    // The four phases have equal duration (a quarter turn each), §2.2.
    for i in 0..4 {
        let span = wrap_tau(bounds[(i + 1) % 4] - bounds[i]);
        assert!(
            (span - FRAC_PI_2).abs() < 1e-9,
            "phase {} spans {span} rad",
            i + 1
        );
    }
    // The phase in the middle of each interval is the one Table 1 names.
    let names = [
        BeatPhase::Power,
        BeatPhase::Feathering,
        BeatPhase::Recovery,
        BeatPhase::Unfeathering,
    ];
    for (i, name) in names.iter().enumerate() {
        let mid = bounds[i] + 0.25 * PI;
        assert_eq!(m.kinematics(mid, 1.0, 0.0).phase, *name, "phase {}", i + 1);
    }
}

#[test]
fn glyph_ratio_comes_from_sweep_and_inconsistent_ratio_is_rejected() {
    let g = GlyphGeometry::from_sweep_and_ratio(FRAC_PI_2, 3.0, 0.03).expect("consistent");
    assert!((g.crank_radius_b_m / g.pivot_distance_h_m - 0.5_f64.sqrt()).abs() < 1e-12);
    assert!((g.sweep_rad() - FRAC_PI_2).abs() < 1e-12);
    assert!((g.quick_return_ratio() - 3.0).abs() < 1e-12);
    assert!(matches!(
        GlyphGeometry::from_sweep_and_ratio(FRAC_PI_2, 2.0, 0.03),
        Err(MechanismError::InconsistentQuickReturn { .. })
    ));
    assert!(GlyphGeometry::from_sweep_and_ratio(f64::NAN, 3.0, 0.03).is_err());
    assert!(GlyphGeometry::from_sweep_and_ratio(FRAC_PI_2, 3.0, -1.0).is_err());
}

#[test]
fn sampled_sweep_is_90_deg_and_fast_stroke_takes_a_quarter_turn() {
    let m = mech();
    let n = 36_000;
    let (mut lo, mut hi, mut fast) = (f64::MAX, f64::MIN, 0usize);
    for i in 0..n {
        let k = m.kinematics(TAU * i as f64 / n as f64, 1.0, 0.0);
        lo = lo.min(k.yaw_rad);
        hi = hi.max(k.yaw_rad);
        if k.yaw_rate_rad_s > 0.0 {
            fast += 1;
        }
    }
    assert!(
        ((hi - lo).to_degrees() - 90.0).abs() < 0.01,
        "sweep {}",
        (hi - lo).to_degrees()
    );
    assert!((lo.to_degrees() - 45.0).abs() < 0.01 && (hi.to_degrees() - 135.0).abs() < 0.01);
    let fast_fraction = fast as f64 / n as f64;
    assert!(
        (fast_fraction - 0.25).abs() < 1e-3,
        "fast stroke fraction {fast_fraction}"
    );
    let slow_over_fast = (1.0 - fast_fraction) / fast_fraction;
    assert!(
        (slow_over_fast - 3.0).abs() < 0.01,
        "quick return {slow_over_fast}"
    );
}

#[test]
fn yaw_rate_matches_numerical_derivative_and_eq9_with_c_equal_s() {
    let m = mech();
    let g = *m.glyph();
    let d = 1e-6;
    for omega in [-18.85, -2.0, 6.0, 18.85] {
        for i in 0..360 {
            let th = (i as f64 + 0.37).to_radians();
            let k = m.kinematics(th, omega, 0.0);
            let numeric = (g.yaw_rad(th + d) - g.yaw_rad(th - d)) / (2.0 * d) * omega;
            assert!(
                (k.yaw_rate_rad_s - numeric).abs() < 1e-6 * (1.0 + numeric.abs()),
                "θ={th}: analytic {} numeric {numeric}",
                k.yaw_rate_rad_s
            );
            let eq9 = g.eq9_yaw_rate_rad_s(th, omega);
            assert!(
                (eq9 - numeric).abs() < 1e-6 * (1.0 + numeric.abs()),
                "Eq. 9 {eq9}"
            );
        }
    }
}

#[test]
fn yaw_acceleration_matches_numerical_second_derivative_in_time() {
    let m = mech();
    let dt = 1e-4;
    for (omega, accel) in [(6.0, 0.0), (18.85, -40.0), (-9.0, 25.0)] {
        for i in 0..72 {
            let th0 = (5.0 * i as f64 + 1.3).to_radians();
            let th = |t: f64| th0 + omega * t + 0.5 * accel * t * t;
            let gam = |t: f64| m.kinematics(th(t), 0.0, 0.0).yaw_rad;
            let numeric = (gam(dt) - 2.0 * gam(0.0) + gam(-dt)) / (dt * dt);
            let k = m.kinematics(th0, omega, accel);
            assert!(
                (k.yaw_accel_rad_s2 - numeric).abs() < 1e-3 * (1.0 + numeric.abs()),
                "θ={th0}: analytic {} numeric {numeric}",
                k.yaw_accel_rad_s2
            );
        }
    }
}

#[test]
fn pitch_follows_table1_and_geneva_rate_matches_numerical_derivative() {
    let m = mech();
    let [p1, p2, p3, p4] = m.phase_boundaries_crank_rad();
    for f in [0.01, 0.5, 0.99] {
        let k1 = m.kinematics(p1 + f * FRAC_PI_2, 1.0, 0.0);
        assert_eq!(k1.pitch_rad, FRAC_PI_2, "phase 1 locked perpendicular");
        let k3 = m.kinematics(p3 + f * FRAC_PI_2, 1.0, 0.0);
        assert_eq!(k3.pitch_rad, 0.0, "phase 3 locked flat");
    }
    let pitch = |c: f64| m.kinematics(c, 1.0, 0.0).pitch_rad;
    // Phase 2: 90° → 0°, phase 4: 0° → 90°, monotonic, continuous at the ends.
    assert!((pitch(p2) - FRAC_PI_2).abs() < 1e-9 && pitch(p3).abs() < 1e-9);
    assert!(pitch(p4).abs() < 1e-9 && (pitch(p1 + TAU) - FRAC_PI_2).abs() < 1e-9);
    let d = 1e-6;
    for i in 1..90 {
        let c2 = p2 + (i as f64).to_radians();
        let c4 = p4 + (i as f64).to_radians();
        assert!(pitch(c2 + 0.01) < pitch(c2), "phase 2 decreasing");
        assert!(pitch(c4 + 0.01) > pitch(c4), "phase 4 increasing");
        for c in [c2, c4] {
            let numeric = (pitch(c + d) - pitch(c - d)) / (2.0 * d) * 3.0;
            let k = m.kinematics(c, 3.0, 0.0);
            assert!((k.pitch_rate_rad_s - numeric).abs() < 1e-5, "φ̇ at {c}");
        }
    }
    // The Geneva starts and stops at zero speed.
    for c in [p2 + 1e-9, p3 - 1e-9, p4 + 1e-9, p1 - 1e-9] {
        assert!(m.kinematics(c, 10.0, 0.0).pitch_rate_rad_s.abs() < 1e-6);
    }
}

#[test]
fn reversed_motor_runs_the_mirrored_beat() {
    let m = mech();
    let [p1, ..] = m.phase_boundaries_crank_rad();
    // Forward, the power stroke sweeps 45° → 135°; reversed it runs 135° → 45° on the same crank
    // interval with the fin perpendicular.
    let mid = p1 + 0.25 * PI;
    let fwd = m.kinematics(mid, 5.0, 0.0);
    let rev = m.kinematics(mid, -5.0, 0.0);
    assert!(fwd.yaw_rate_rad_s > 0.0 && rev.yaw_rate_rad_s < 0.0);
    assert_eq!(fwd.yaw_rate_rad_s, -rev.yaw_rate_rad_s);
    assert_eq!(
        fwd.yaw_accel_rad_s2, rev.yaw_accel_rad_s2,
        "γ̈ ∝ ω² is even in ω"
    );
    assert_eq!(rev.pitch_rad, FRAC_PI_2);
}

#[test]
fn parking_angle_is_flat_locked_and_robust_to_45_deg_errors() {
    let m = mech();
    let park = m.parking_crank_rad();
    assert!(
        (park - FRAC_PI_2).abs() < 1e-12,
        "θ = 90° in the Eq. 9 frame"
    );
    for err_deg in [-44.0, 0.0, 44.0] {
        let k = m.kinematics(park + f64::to_radians(err_deg), 1.0, 0.0);
        assert_eq!(k.phase, BeatPhase::Recovery);
        assert_eq!(k.pitch_rad, 0.0);
        assert_eq!(k.pitch_rate_rad_s, 0.0);
    }
    // An encoder offset moves every encoder-side angle but not the physics.
    let mut p = paper_params();
    p.crank_offset_deg = 30.0;
    let shifted = Mechanism::new(&p).expect("builds");
    assert!((shifted.parking_crank_rad() - (FRAC_PI_2 - 30f64.to_radians())).abs() < 1e-12);
    assert_eq!(
        shifted
            .kinematics(shifted.parking_crank_rad(), 1.0, 0.0)
            .yaw_rad,
        m.kinematics(park, 1.0, 0.0).yaw_rad
    );
}

#[test]
fn bad_params_are_errors_naming_the_key() {
    let mut p = paper_params();
    p.geneva_slots = 6;
    let e = Mechanism::new(&p).unwrap_err().to_string();
    assert!(
        e.contains("mechanism.geneva_slots") && e.contains('6'),
        "{e}"
    );
    let mut p = paper_params();
    p.quick_return_ratio = 2.5;
    let e = Mechanism::new(&p).unwrap_err().to_string();
    assert!(
        e.contains("mechanism.quick_return_ratio") && e.contains("2.5"),
        "{e}"
    );
    let mut p = paper_params();
    p.yaw_sweep_deg = 80.0;
    p.quick_return_ratio = 260.0 / 100.0;
    assert!(matches!(
        Mechanism::new(&p),
        Err(MechanismError::GenevaMismatch { .. })
    ));
    let mut p = paper_params();
    p.glyph_pivot_distance_m = f64::NAN;
    let e = Mechanism::new(&p).unwrap_err().to_string();
    assert!(
        e.contains("glyph_pivot_distance_m") && e.contains("NaN"),
        "{e}"
    );
}

#[test]
fn wrap_tau_gives_the_bits_of_rem_euclid() {
    let reference = |x: f64| {
        let w = x.rem_euclid(TAU);
        if w >= TAU { 0.0 } else { w }
    };
    let below = |x: f64| f64::from_bits(x.to_bits() - 1);
    let mut xs = vec![
        0.0,
        -0.0,
        TAU,
        below(TAU),
        2.0 * TAU,
        below(2.0 * TAU),
        -TAU,
        below(-TAU),
        -1e-300,
        -f64::EPSILON,
        1e300,
        -1e300,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    xs.extend((-4000..4000).map(|k| f64::from(k) * 0.00731 + 0.5e-3));
    for x in xs {
        let (got, want) = (wrap_tau(x), reference(x));
        assert!(
            got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
            "wrap_tau({x:e}) = {got:e}, rem_euclid {want:e}"
        );
    }
}
