use std::f64::consts::{FRAC_PI_2, PI, TAU};

use super::*;
use crate::physics::mechanism::{BeatPhase, Mechanism};

const RHO: f64 = 998.0;

pub(crate) fn paper_fin() -> FinParams {
    FinParams {
        span_m: 0.090,
        tip_chord_m: 0.100,
        outer_to_inner_chord_ratio: 2.0,
        root_offset_m: 0.0,
        structural_yaw_inertia_kg_m2: 1.1e-4,
    }
}

fn fins() -> Fins {
    Fins::new(&paper_fin(), RHO).expect("paper fins build")
}

fn mech() -> Mechanism {
    Mechanism::new(&crate::physics::mechanism::tests::paper_params()).expect("builds")
}

fn kin(yaw_deg: f64, rate: f64, accel: f64, pitch_rad: f64) -> FinKinematics {
    FinKinematics {
        yaw_rad: yaw_deg.to_radians(),
        yaw_rate_rad_s: rate,
        yaw_accel_rad_s2: accel,
        pitch_rad,
        pitch_rate_rad_s: 0.0,
        dyaw_dtheta: 1.0,
        d2yaw_dtheta2: 0.0,
        phase: BeatPhase::Power,
        glyph_length_over_pivot: 1.0,
    }
}

/// Beat-averaged per-element moments at constant crank rate (rad/s) and surge speed (m/s).
fn beat_mean(f: &Fins, m: &Mechanism, crank_rate: f64, surge: f64) -> ([f64; 3], f64) {
    let n = 7200;
    let mut per = [0.0; 3];
    let mut total = 0.0;
    for i in 0..n {
        let k = m.kinematics(TAU * (i as f64 + 0.5) / n as f64, crank_rate, 0.0);
        let l = f.loads(&k, surge, 0.0);
        for (acc, e) in per.iter_mut().zip(l.per_element_moment_nm) {
            *acc += e / n as f64;
        }
        total += l.yaw_moment_nm / n as f64;
    }
    (per, total)
}

#[test]
fn element_geometry_is_the_papers_trapezoid() {
    let e = fins().elements;
    let r: Vec<f64> = e.iter().map(|e| e.radius_m).collect();
    assert_eq!(r, vec![0.015, 0.045, 0.075]);
    assert!(
        (e[2].chord_m / e[0].chord_m - 2.0).abs() < 1e-12,
        "outer twice inner"
    );
    // Linear chord: extrapolating the element chords to r = 90 mm gives the 100 mm tip.
    let slope = (e[2].chord_m - e[1].chord_m) / 0.03;
    assert!((e[2].chord_m + slope * 0.015 - 0.100).abs() < 1e-12);
    assert!((e[1].chord_m - 0.5 * (e[0].chord_m + e[2].chord_m)).abs() < 1e-12);
    for e in e {
        assert!((e.area_m2 - 0.03 * e.chord_m).abs() < 1e-15);
    }
}

#[test]
fn cn_is_continuous_at_40_deg_flat_above_and_symmetric() {
    let c = Fins::normal_force_coefficient;
    let at = |deg: f64| c(deg.to_radians());
    assert!(
        (at(40.0 - 1e-6) - 1.1).abs() < 1e-9,
        "continuous at 40° from below"
    );
    assert!((at(40.0 + 1e-6) - 1.1).abs() < 1e-12);
    for deg in [40.0, 60.0, 90.0, 130.0, 140.0] {
        assert_eq!(at(deg), 1.1, "plateau at {deg}°");
    }
    assert_eq!(at(0.0), 0.0);
    assert!(at(20.0) > 0.0 && at(20.0) < 1.1);
    let mut prev = -1.0;
    for i in 0..=400 {
        let deg = 0.1 * i as f64;
        assert!(at(deg) >= prev, "nondecreasing below 40°");
        prev = at(deg);
        assert!((at(-deg) - at(deg)).abs() < 1e-12, "even in α");
        assert!(
            (at(180.0 - deg) - at(deg)).abs() < 1e-9,
            "symmetric about 90°"
        );
    }
    assert_eq!(c(f64::NAN), 0.0);
}

#[test]
fn feathered_fin_produces_no_normal_force() {
    let f = fins();
    for surge in [0.0, 0.2, 0.8] {
        let l = f.loads(&kin(80.0, 12.0, 0.0, 0.0), surge, 0.1);
        assert_eq!(l.yaw_moment_nm, 0.0);
        assert_eq!(l.surge_force_n, 0.0);
        assert_eq!(l.sway_force_n, 0.0);
    }
    let l = f.loads(&kin(80.0, 12.0, 0.0, FRAC_PI_2), 0.2, 0.0);
    assert!(l.yaw_moment_nm > 0.0);
    // In the mechanism's phase 3 the moment is exactly zero at any speed.
    let m = mech();
    let [_, _, p3, _] = m.phase_boundaries_crank_rad();
    let k = m.kinematics(p3 + 0.5, 8.0, 3.0);
    assert_eq!(f.loads(&k, 0.4, 0.0).yaw_moment_nm, 0.0);
}

#[test]
fn moment_matches_hand_computed_eq4_and_eq6_at_rest_water() {
    let f = fins();
    // Chords 44.4, 66.7, 88.9 mm (linear taper, tip 100 mm), elements 30 mm, r = 15/45/75 mm.
    let chords = [0.1 / 2.25, 0.1 / 1.5, 0.2 / 2.25];
    let rs = [0.015, 0.045, 0.075];
    let rate = 10.0;
    let hand_normal: f64 = 2.0
        * chords
            .iter()
            .zip(rs)
            .map(|(c, r)| 0.5 * RHO * (rate * r) * (rate * r) * c * 0.03 * 1.1 * r)
            .sum::<f64>();
    let l = f.loads(&kin(90.0, rate, 0.0, FRAC_PI_2), 0.0, 0.0);
    assert!(
        (l.yaw_moment_nm - hand_normal).abs() < 1e-12,
        "{l:?} vs {hand_normal}"
    );
    let accel = 100.0;
    let hand_added: f64 = 2.0
        * chords
            .iter()
            .zip(rs)
            .map(|(c, r)| RHO * PI * (c / 2.0) * (c / 2.0) * 0.03 * r * r * accel)
            .sum::<f64>();
    let l = f.loads(&kin(90.0, 0.0, accel, FRAC_PI_2), 0.0, 0.0);
    assert!((l.yaw_moment_nm - hand_added).abs() < 1e-12);
    assert!((f.added_yaw_inertia_kg_m2(FRAC_PI_2) * accel - hand_added).abs() < 1e-12);
    // Crank load = moment × dγ/dθ.
    let mut k = kin(90.0, rate, 0.0, FRAC_PI_2);
    k.dyaw_dtheta = 2.0;
    let l = f.loads(&k, 0.0, 0.0);
    assert!((l.crank_load_torque_nm - 2.0 * hand_normal).abs() < 1e-12);
}

#[test]
fn outermost_element_carries_over_80_percent_of_the_steering_torque() {
    let f = fins();
    let m = mech();
    // Still water: every element sees v = γ̇ r, so the share is r³A of the outer element over
    // Σ r³A, with A ∝ chord ∝ 2 : 3 : 4 — the added mass averages out over a beat.
    let hand =
        75f64.powi(3) * 4.0 / (15f64.powi(3) * 2.0 + 45f64.powi(3) * 3.0 + 75f64.powi(3) * 4.0);
    let (per, total) = beat_mean(&f, &m, TAU, 0.0);
    assert!(
        (per[2] / total - hand).abs() < 1e-6,
        "{} vs {hand}",
        per[2] / total
    );
    // §4's claim over the conditions of Fig. 10 (V up to 0.5 BL/s) at the design frequencies.
    // It fails only where the swimming speed dominates the fin speed of the inner elements:
    // 0.5 Hz at 0.5 BL/s (78.9 %) and 1 BL/s at 0.5–1 Hz (77.5–78.9 %).
    for hz in [0.5, 1.0, 1.5, 2.0, 3.0] {
        for bl_s in [0.0, 0.125, 0.25, 0.5] {
            if hz < 1.0 && bl_s > 0.25 {
                continue;
            }
            let (per, total) = beat_mean(&f, &m, TAU * hz, 0.8 * bl_s);
            let share = per[2] / total;
            assert!(
                share > 0.8,
                "{hz} Hz, {bl_s} BL/s: outer share {share}, {per:?}"
            );
            assert!((per.iter().sum::<f64>() - total).abs() < 1e-12);
        }
    }
}

#[test]
fn reversed_motor_flips_the_beat_mean_moment_with_equal_magnitude_at_rest() {
    let f = fins();
    let m = mech();
    for hz in [0.5, 1.0, 2.0, 3.0] {
        let (_, fwd) = beat_mean(&f, &m, TAU * hz, 0.0);
        let (_, rev) = beat_mean(&f, &m, -TAU * hz, 0.0);
        assert!(
            fwd > 0.0,
            "forward motor turns the body counter-clockwise (port)"
        );
        assert!(rev < 0.0);
        assert!(((fwd + rev) / fwd).abs() < 1e-9, "{hz} Hz: {fwd} vs {rev}");
    }
    // Moment grows with the square of the motor frequency (DESIGN.md).
    let (_, one) = beat_mean(&f, &m, TAU, 0.0);
    let (_, two) = beat_mean(&f, &m, 2.0 * TAU, 0.0);
    assert!((two / one - 4.0).abs() < 1e-9);
    // Swimming, the moment keeps the motor's sign (Eq. 8 makes it larger: the forward-moving
    // fin gains more than the backward-moving one loses), and reversal still mirrors its sign.
    let (_, swim) = beat_mean(&f, &m, TAU, 0.4);
    let (_, swim_rev) = beat_mean(&f, &m, -TAU, 0.4);
    assert!(swim > 0.0 && swim_rev < 0.0, "{swim} vs {swim_rev}");
    // At a constant crank rate the left/right mirror makes the reversed beat exactly opposite.
    assert!(
        ((swim + swim_rev) / swim).abs() < 1e-9,
        "{swim} vs {swim_rev}"
    );
    assert!(
        swim > one,
        "Eq. 8: the forward-moving fin gains more than the other loses"
    );
}

#[test]
fn fin_forces_cancel_in_still_water_but_not_when_swimming() {
    let f = fins();
    let k = kin(70.0, 12.0, 30.0, FRAC_PI_2);
    let still = f.loads(&k, 0.0, 0.0);
    assert!(still.surge_force_n.abs() < 1e-12 && still.sway_force_n.abs() < 1e-12);
    let swim = f.loads(&k, 0.4, 0.0);
    assert!(swim.surge_force_n.abs() > 1e-3, "{swim:?}");
    // A perpendicular fin held still in a stream only sees drag: the body
    // is pushed backwards.
    let held = f.loads(&kin(90.0, 0.0, 0.0, FRAC_PI_2), 0.4, 0.0);
    assert!(held.surge_force_n < 0.0, "{held:?}");
}

#[test]
fn body_yaw_rate_reduces_the_relative_fin_speed() {
    let f = fins();
    let k = kin(90.0, 10.0, 0.0, FRAC_PI_2);
    let base = f.loads(&k, 0.0, 0.0).yaw_moment_nm;
    let turning = f.loads(&k, 0.0, 2.0).yaw_moment_nm;
    assert!((turning / base - 0.64).abs() < 1e-12, "(10 − 2)² / 10²");
}

#[test]
fn bad_fin_params_name_key_value_and_range() {
    let mut p = paper_fin();
    p.outer_to_inner_chord_ratio = 7.0;
    let e = Fins::new(&p, RHO).unwrap_err().to_string();
    assert!(
        e.contains("fin.outer_to_inner_chord_ratio") && e.contains('7') && e.contains("[1, 4]"),
        "{e}"
    );
    let e = Fins::new(&paper_fin(), 1.0).unwrap_err().to_string();
    assert!(e.contains("water.density_kg_m3"), "{e}");
}

/// Every field of a load, as bits (so +0 and −0 differ).
fn load_bits(l: &FinLoads) -> Vec<u64> {
    let mut bits = vec![
        l.yaw_moment_nm.to_bits(),
        l.surge_force_n.to_bits(),
        l.sway_force_n.to_bits(),
        l.crank_load_torque_nm.to_bits(),
        l.fin_inertia_reaction_nm.to_bits(),
    ];
    bits.extend(l.per_element_moment_nm.iter().map(|m| m.to_bits()));
    bits
}

#[test]
fn closed_gate_gives_the_bits_of_the_element_loop() {
    // The lockstep's and the sweep's results depend on it: with the gate closed, `loads`
    // must return exactly what evaluating every element would, for every fin reading.
    let mut laws = vec![FinLaw::paper(), FinLaw::corrected()];
    for base in [FinLaw::paper(), FinLaw::corrected()] {
        laws.push(FinLaw {
            net_force: !base.net_force,
            ..base
        });
        laws.push(FinLaw {
            body_yaw_rate: !base.body_yaw_rate,
            ..base
        });
        laws.push(FinLaw {
            eq9_rate: Eq9Rate::PivotDistance,
            force: FinForce::SignedNormal,
            ..base
        });
        laws.push(FinLaw {
            cn: FinCn::AlphaRamp,
            added_mass: FinAddedMass::None,
            ..base
        });
    }
    let m = mech();
    let (mut closed, mut open) = (0, 0);
    for law in laws {
        let f = Fins::with_law(&paper_fin(), RHO, law).expect("fins build");
        for k in 0..720 {
            let theta = f64::from(k) * 0.0173 - 1.0;
            let w = f64::from(k % 13) * 2.1 - 12.0;
            let accel = f64::from(k % 9) * 40.0 - 160.0;
            let kin = m.kinematics(theta, w, accel);
            let (surge, r) = (f64::from(k % 7) * 0.1 - 0.2, f64::from(k % 5) * 0.3 - 0.6);
            let fast = f.loads(&kin, surge, r);
            let gate = f.gate(&kin);
            let full = f.loads_with(
                &f.element_drag(&kin, gate, f.relative_rate(&kin, r), surge),
                &kin,
            );
            assert_eq!(
                load_bits(&fast),
                load_bits(&full),
                "{law:?} θ {theta} ω {w}"
            );
            if gate == 0.0 {
                closed += 1;
            } else {
                open += 1;
            }
        }
    }
    // Both paths were exercised.
    assert!(closed > 1000 && open > 1000, "closed {closed}, open {open}");
}
