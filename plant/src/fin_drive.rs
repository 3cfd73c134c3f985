//! The fin motor, transmission and fins as one crank degree of freedom (issue 2 item 4).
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

use crate::fin::{FinError, FinLoads, FinParams, Fins};
use crate::mechanism::{Mechanism, MechanismError, MechanismParams};
use crate::motor::{Gearmotor, GearmotorParams, MotorError};
use crate::params::WaterParams;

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
    Water(#[from] crate::params::ParamError),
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
    /// Builds the drive from its four sections (each validated).
    pub fn new(
        mechanism: &MechanismParams,
        fin: &FinParams,
        motor: &GearmotorParams,
        water: &WaterParams,
    ) -> Result<Self, FinDriveError> {
        water.validate("water")?;
        Ok(FinDrive {
            mechanism: Mechanism::new(mechanism)?,
            fins: Fins::new(fin, water.density_kg_m3)?,
            motor: Gearmotor::new(motor, "fin_motor")?,
        })
    }

    /// J_eff(θ) (kg m²) at crank angle θ.
    pub fn effective_inertia_kg_m2(&self, crank_rad: f64) -> f64 {
        let kin = self.mechanism.kinematics(crank_rad, 0.0, 0.0);
        self.inertia_at(kin.pitch_rad, kin.dyaw_dtheta)
    }

    fn inertia_at(&self, pitch_rad: f64, g1: f64) -> f64 {
        let fin_inertia =
            self.fins.structural_yaw_inertia_kg_m2() + self.fins.added_yaw_inertia_kg_m2(pitch_rad);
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
        let loads0 = self.fins.loads(&kin0, surge_m_s, yaw_rate_rad_s);
        let j_eff = self.inertia_at(kin0.pitch_rad, kin0.dyaw_dtheta);
        let motor_torque_nm = self.motor.output_torque_nm(duty, crank_rate_rad_s);
        let structural_coupling = self.fins.structural_yaw_inertia_kg_m2()
            * kin0.dyaw_dtheta
            * kin0.d2yaw_dtheta2
            * crank_rate_rad_s
            * crank_rate_rad_s;
        let crank_accel_rad_s2 =
            (motor_torque_nm - loads0.crank_load_torque_nm - structural_coupling) / j_eff;
        let loads = self.loads(
            crank_rad,
            crank_rate_rad_s,
            crank_accel_rad_s2,
            surge_m_s,
            yaw_rate_rad_s,
        );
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
