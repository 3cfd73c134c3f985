//! The fin motor, transmission and fins as one crank degree of freedom.
//!
//! Motor output shaft = crank (1:1: one crank revolution is one fin beat, DESIGN.md). With
//! `γ = g(θ)`, `g' = dγ/dθ`, `g'' = d²γ/dθ²`, fin yaw inertia `I(φ) = I_s + I_a(φ)`
//! (structural + Eq. 5 added mass) and the hydrodynamic normal-force moment `M_n` on the body,
//! virtual work on the crank gives
//!
//! `J_eff(θ) θ̈ = τ_motor(d, ω) − g' M_n(θ, ω, V) − I(φ) g' g'' ω²`,
//! `J_eff(θ) = J_crank + J_rotor N² + I(φ) g'²`,
//!
//! so the crank slows on each power stroke (large `g'`, large drag, large reflected inertia)
//! and the motor's speed ripples over a beat. The added-mass inertia enters as Eq. 6 gives it
//! (force `m_a r γ̈`); its `dI_a/dθ` term (the pitch changing the added mass) is neglected, as
//! are hydrodynamic and inertial loads on the pitch axis (the Geneva's load).

use thiserror::Error;

use crate::physics::fin::{FinError, FinLaw, FinLoads, FinParams, Fins};
use crate::physics::mechanism::{Mechanism, MechanismError, MechanismParams};
use crate::physics::motor::{Gearmotor, GearmotorParams, MotorError};
use crate::physics::params::WaterParams;

/// A fin drive that cannot be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FinDriveError {
    #[error("mechanism: {0}")]
    Mechanism(#[from] MechanismError),
    #[error("fin: {0}")]
    Fin(#[from] FinError),
    #[error("fin_motor: {0}")]
    Motor(#[from] MotorError),
    #[error("water: {0}")]
    Water(#[from] crate::physics::params::ParamError),
}

/// Everything the crank equation produced at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FinDriveEval {
    /// θ̈ (rad/s²).
    pub crank_accel_rad_s2: f64,
    /// Loads on the body, consistent with `crank_accel_rad_s2`.
    pub loads: FinLoads,
    /// Motor output torque (N m).
    pub motor_torque_nm: f64,
    /// Motor current (A).
    pub motor_current_a: f64,
    /// J_eff(θ) (kg m²).
    pub effective_inertia_kg_m2: f64,
}

/// Fin motor + mechanism + fins.
#[derive(Debug, Clone, PartialEq)]
pub struct FinDrive {
    pub mechanism: Mechanism,
    pub fins: Fins,
    pub motor: Gearmotor,
}

impl FinDrive {
    /// Builds the drive from its four sections (each validated), with the corrected fin law.
    pub fn new(
        mechanism: &MechanismParams,
        fin: &FinParams,
        motor: &GearmotorParams,
        water: &WaterParams,
    ) -> Result<Self, FinDriveError> {
        Self::with_law(mechanism, fin, motor, water, FinLaw::corrected())
    }

    /// Builds the drive with a given fin law (`[model]`).
    pub fn with_law(
        mechanism: &MechanismParams,
        fin: &FinParams,
        motor: &GearmotorParams,
        water: &WaterParams,
        law: FinLaw,
    ) -> Result<Self, FinDriveError> {
        water.validate("water")?;
        Ok(FinDrive {
            mechanism: Mechanism::new(mechanism)?,
            fins: Fins::with_law(fin, water.density_kg_m3, law)?,
            motor: Gearmotor::new(motor, "fin_motor")?,
        })
    }

    /// J_eff(θ) (kg m²) at crank angle θ.
    pub fn effective_inertia_kg_m2(&self, crank_rad: f64) -> f64 {
        let kin = self.mechanism.kinematics(crank_rad, 0.0, 0.0);
        self.inertia_at(&kin)
    }

    fn inertia_at(&self, kin: &crate::physics::mechanism::FinKinematics) -> f64 {
        let fin_inertia =
            self.fins.structural_yaw_inertia_kg_m2() + self.fins.added_yaw_inertia_at_kg_m2(kin);
        let g1 = kin.dyaw_dtheta;
        self.mechanism.crank_inertia_kg_m2()
            + self.motor.reflected_inertia_kg_m2()
            + fin_inertia * g1 * g1
    }

    /// Full evaluation of the crank equation at crank state (θ, ω), motor duty (clamped,
    /// NaN → 0), surge speed `surge_m_s` and body yaw rate `yaw_rate_rad_s`.
    pub fn evaluate(
        &self,
        crank_rad: f64,
        crank_rate_rad_s: f64,
        duty: f64,
        surge_m_s: f64,
        yaw_rate_rad_s: f64,
    ) -> FinDriveEval {
        // With θ̈ = 0 the kinematics carry γ̈ = g'' ω², so the fin loads contain the
        // added-mass ω² term; the structural one is added here.
        let kin0 = self.mechanism.kinematics(crank_rad, crank_rate_rad_s, 0.0);
        // The drag does not depend on the crank acceleration: evaluated once for both passes.
        let drag = self.fins.drag(&kin0, surge_m_s, yaw_rate_rad_s);
        let loads0 = self.fins.loads_with(&drag, &kin0);
        let j_eff = self.inertia_at(&kin0);
        let motor_torque_nm = self.motor.output_torque_nm(duty, crank_rate_rad_s);
        let structural_coupling = self.fins.structural_yaw_inertia_kg_m2()
            * kin0.dyaw_dtheta
            * kin0.d2yaw_dtheta2
            * crank_rate_rad_s
            * crank_rate_rad_s;
        let crank_accel_rad_s2 =
            (motor_torque_nm - loads0.crank_load_torque_nm - structural_coupling) / j_eff;
        let kin = kin0.at_crank_accel(crank_rate_rad_s, crank_accel_rad_s2);
        let loads = self.fins.loads_with(&drag, &kin);
        FinDriveEval {
            crank_accel_rad_s2,
            loads,
            motor_torque_nm,
            motor_current_a: self.motor.current_a(duty, crank_rate_rad_s),
            effective_inertia_kg_m2: j_eff,
        }
    }

    /// Crank angular acceleration (rad/s²) for a motor duty at crank state (θ, ω), surge speed
    /// and body yaw rate (see the module docs for the equation).
    pub fn crank_acceleration_rad_s2(
        &self,
        crank_rad: f64,
        crank_rate_rad_s: f64,
        duty: f64,
        surge_m_s: f64,
        yaw_rate_rad_s: f64,
    ) -> f64 {
        self.evaluate(crank_rad, crank_rate_rad_s, duty, surge_m_s, yaw_rate_rad_s)
            .crank_accel_rad_s2
    }

    /// Loads on the body at this crank state (Mechanism::kinematics then Fins::loads).
    pub fn loads(
        &self,
        crank_rad: f64,
        crank_rate_rad_s: f64,
        crank_accel_rad_s2: f64,
        surge_m_s: f64,
        yaw_rate_rad_s: f64,
    ) -> FinLoads {
        let kin = self
            .mechanism
            .kinematics(crank_rad, crank_rate_rad_s, crank_accel_rad_s2);
        self.fins.loads(&kin, surge_m_s, yaw_rate_rad_s)
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::TAU;

    use super::*;

    fn drive() -> FinDrive {
        let motor = crate::physics::motor::tests::fin_motor();
        FinDrive::new(
            &crate::physics::mechanism::tests::paper_params(),
            &crate::physics::fin::tests::paper_fin(),
            &motor,
            &WaterParams {
                density_kg_m3: 998.0,
            },
        )
        .expect("paper drive builds")
    }

    /// RK4 on (θ, ω) at constant duty; returns per-step (θ, ω, yaw moment) after `settle_s`.
    fn run(d: &FinDrive, duty: f64, surge: f64, settle_s: f64, record_s: f64) -> Vec<[f64; 3]> {
        let dt = 2e-4;
        let (mut th, mut w) = (1.0_f64, 0.0_f64);
        let acc = |th: f64, w: f64| d.crank_acceleration_rad_s2(th, w, duty, surge, 0.0);
        let mut out = Vec::new();
        let n_settle = (settle_s / dt) as usize;
        for i in 0..n_settle + (record_s / dt) as usize {
            let (k1t, k1w) = (w, acc(th, w));
            let (k2t, k2w) = (
                w + 0.5 * dt * k1w,
                acc(th + 0.5 * dt * k1t, w + 0.5 * dt * k1w),
            );
            let (k3t, k3w) = (
                w + 0.5 * dt * k2w,
                acc(th + 0.5 * dt * k2t, w + 0.5 * dt * k2w),
            );
            let (k4t, k4w) = (w + dt * k3w, acc(th + dt * k3t, w + dt * k3w));
            th += dt / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t);
            w += dt / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
            if i >= n_settle {
                let e = d.evaluate(th, w, duty, surge, 0.0);
                out.push([th, w, e.loads.yaw_moment_nm]);
            }
        }
        out
    }

    #[test]
    fn one_drag_evaluation_gives_the_bits_of_two_full_load_evaluations() {
        // `evaluate` loads the fin state at two crank accelerations from one drag
        // evaluation; the result must be bit for bit the two full `Fins::loads` calls it
        // replaced (the lockstep's results depend on it), for both laws.
        for law in [FinLaw::corrected(), FinLaw::paper()] {
            let d = FinDrive::with_law(
                &crate::physics::mechanism::tests::paper_params(),
                &crate::physics::fin::tests::paper_fin(),
                &crate::physics::motor::tests::fin_motor(),
                &WaterParams {
                    density_kg_m3: 998.0,
                },
                law,
            )
            .expect("drive builds");
            for k in 0..400 {
                let th = f64::from(k) * 0.0731 - 3.0;
                let w = f64::from(k % 37) * 1.3 - 20.0;
                let duty = f64::from(k % 11) / 5.0 - 1.0;
                let (surge, r) = (f64::from(k % 7) * 0.05, f64::from(k % 5) * 0.1 - 0.2);
                let e = d.evaluate(th, w, duty, surge, r);
                let kin0 = d.mechanism.kinematics(th, w, 0.0);
                let loads0 = d.fins.loads(&kin0, surge, r);
                let motor = d.motor.output_torque_nm(duty, w);
                let coupling = d.fins.structural_yaw_inertia_kg_m2()
                    * kin0.dyaw_dtheta
                    * kin0.d2yaw_dtheta2
                    * w
                    * w;
                let accel = (motor - loads0.crank_load_torque_nm - coupling) / d.inertia_at(&kin0);
                assert_eq!(
                    e.crank_accel_rad_s2.to_bits(),
                    accel.to_bits(),
                    "θ {th} ω {w}"
                );
                assert_eq!(e.loads, d.loads(th, w, accel, surge, r), "θ {th} ω {w}");
            }
        }
    }

    #[test]
    fn crank_equation_conserves_energy_in_the_inertia_terms() {
        let d = drive();
        let [p1, _, p3, _] = d.mechanism.phase_boundaries_crank_rad();
        let h = 1e-6;
        // Phase 3 (flat fin, no hydrodynamics) and phase 1 (perpendicular, constant added
        // mass): motor power = d/dt(½ J_eff ω²) + drag power, J_eff' from a numerical derivative.
        for (th, w, duty) in [
            (p3 + 0.3, 7.0, 0.6),
            (p3 + 1.2, -12.0, -0.2),
            (p1 + 0.4, 9.0, 0.8),
            (p1 + 1.1, -15.0, 0.3),
        ] {
            let e = d.evaluate(th, w, duty, 0.0, 0.0);
            let dj =
                (d.effective_inertia_kg_m2(th + h) - d.effective_inertia_kg_m2(th - h)) / (2.0 * h);
            let mut kin = d.mechanism.kinematics(th, w, 0.0);
            kin.yaw_accel_rad_s2 = 0.0;
            let drag = d.fins.loads(&kin, 0.0, 0.0).crank_load_torque_nm;
            let lhs = e.motor_torque_nm * w;
            let rhs = e.effective_inertia_kg_m2 * w * e.crank_accel_rad_s2
                + 0.5 * dj * w * w * w
                + drag * w;
            assert!(
                (lhs - rhs).abs() < 1e-6 * (1.0 + lhs.abs()),
                "θ={th}: {lhs} vs {rhs}"
            );
        }
    }

    #[test]
    fn full_duty_reaches_3_hz_in_still_water_and_speed_ripples_over_a_beat() {
        let d = drive();
        let rec = run(&d, 1.0, 0.0, 3.0, 1.0);
        let mean_hz = (rec[rec.len() - 1][0] - rec[0][0]) / TAU / 1.0;
        assert!(
            mean_hz > 3.0,
            "mean crank frequency {mean_hz} Hz at full duty"
        );
        let (lo, hi) = rec
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, h), r| (l.min(r[1]), h.max(r[1])));
        let ripple = (hi - lo) / (TAU * mean_hz);
        println!("full duty: {mean_hz:.3} Hz, ω {lo:.2}..{hi:.2} rad/s, ripple {ripple:.3}");
        assert!(ripple > 0.1 && lo > 0.0, "ripple {ripple}, min ω {lo}");
        assert!(
            mean_hz < d.motor.no_load_speed_rad_s() / TAU,
            "loaded below no-load speed"
        );
    }

    #[test]
    fn reversed_duty_runs_backwards_and_turns_the_other_way() {
        let d = drive();
        for duty in [0.35, 1.0] {
            let fwd = run(&d, duty, 0.0, 2.0, 2.0);
            let rev = run(&d, -duty, 0.0, 2.0, 2.0);
            let mean =
                |r: &[[f64; 3]], k: usize| r.iter().map(|x| x[k]).sum::<f64>() / r.len() as f64;
            let (wf, wr) = (mean(&fwd, 1), mean(&rev, 1));
            let (mf, mr) = (mean(&fwd, 2), mean(&rev, 2));
            println!("duty ±{duty}: ω {wf:.3} / {wr:.3} rad/s, moment {mf:.5} / {mr:.5} N m");
            assert!(wf > 0.0 && wr < 0.0);
            assert!(
                mf > 0.0 && mr < 0.0,
                "forward duty = positive (port) yaw moment"
            );
            // Not exactly mirrored dynamically (the ω² inertia terms are even in ω), but close.
            assert!(((wf + wr) / wf).abs() < 0.02 && ((mf + mr) / mf).abs() < 0.05);
        }
    }

    #[test]
    fn nan_duty_is_treated_as_zero() {
        let d = drive();
        assert_eq!(
            d.crank_acceleration_rad_s2(0.3, 2.0, f64::NAN, 0.1, 0.0),
            d.crank_acceleration_rad_s2(0.3, 2.0, 0.0, 0.1, 0.0)
        );
    }
}
