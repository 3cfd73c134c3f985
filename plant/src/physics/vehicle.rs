//! The assembled plant: body chain + tail (cam wave, caudal fin, tail gearmotor) + fin drive
//! (mechanism, fins, fin gearmotor), integrated together in one state vector by fixed-step RK4.
//!
//! State: forebody-centre position X, Y (m) and heading ψ (rad) in the world frame, forebody
//! surge u, sway v (m/s) and yaw rate r (rad/s), fin crank θ_f, θ̇_f, tail crank φ, φ̇ (rad,
//! rad/s) and the integrated electrical energy of both motors (J). Equations: [`crate::physics::body`]
//! (Eq. 11–12 on the chain), [`crate::physics::tail`] (Eq. 13), [`crate::physics::fin_drive`] (Eq. 1–9, 14).
//!
//! Drive modes: `Motor` integrates the crank from its gearmotor's torque at the commanded duty;
//! the prescribed modes (used by the sweep) hold the crank rate constant; the motor current is
//! then reported as zero and no electrical energy is integrated (the motor is not simulated).
//! The fin drive's crank equation is [`FinDrive::evaluate`] (body coupling: surge and
//! yaw rate enter the fin loads; the fin loads enter the body as a surge/sway force and M_PF on
//! the forebody).

use std::f64::consts::TAU;

use crate::physics::body::{Chain, ChainPose, Cylinder, ExternalLoads, TailDof};
use crate::physics::fin::FinLaw;
use crate::physics::fin_drive::{FinDrive, FinDriveError};
use crate::physics::integrator::{rk4_step, split_interval};
use crate::physics::model::{DampingLength, ModelOptions};
use crate::physics::motor::{Gearmotor, MotorError};
use crate::physics::params::VehicleParams;
use crate::physics::tail::{CaudalFin, TailError, TailWave};

/// Motor-driver command, one duty per channel in [−1, 1] (sign = direction).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantInput {
    /// Fin motor duty (+ = forward = port turn).
    pub fin_duty: f64,
    /// Tail motor duty (+ = forward swimming).
    pub tail_duty: f64,
}

/// How the fin crank is driven.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FinDriveMode {
    /// By the fin gearmotor at `PlantInput::fin_duty`.
    Motor,
    /// Prescribed constant crank rate (rad/s, sign = direction); the sweep uses this.
    ConstantCrankRate { crank_rate_rad_s: f64 },
}

/// How the tail crank is driven.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TailDriveMode {
    /// By the tail gearmotor at `PlantInput::tail_duty`.
    Motor,
    /// Prescribed constant tail-beat frequency (Hz).
    ConstantFrequency { tail_hz: f64 },
}

/// Everything the emulated sensors and reports need.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantState {
    /// Simulated time (s).
    pub time_s: f64,
    /// Forebody centre, world frame (m).
    pub x_m: f64,
    pub y_m: f64,
    /// Forebody heading, counter-clockwise from +x (rad, unwrapped).
    pub heading_rad: f64,
    /// Forebody surge and sway (m/s), yaw rate (rad/s, + counter-clockwise).
    pub surge_m_s: f64,
    pub sway_m_s: f64,
    pub yaw_rate_rad_s: f64,
    /// Centre of mass of the whole fish, world frame (m).
    pub com_x_m: f64,
    pub com_y_m: f64,
    /// Fin crank angle (rad, unwrapped) and rate (rad/s).
    pub fin_crank_rad: f64,
    pub fin_crank_rate_rad_s: f64,
    /// Tail crank angle (rad, unwrapped) and rate (rad/s).
    pub tail_crank_rad: f64,
    pub tail_crank_rate_rad_s: f64,
    /// Quadrature encoder counts (motor shaft).
    pub fin_encoder_count: i64,
    pub tail_encoder_count: i64,
    /// Winding currents (A); zero in the prescribed drive modes.
    pub fin_motor_current_a: f64,
    pub tail_motor_current_a: f64,
    /// Battery voltage (V): the fin motor's supply voltage (no sag modelled).
    pub battery_v: f64,
    /// Integrated electrical energy of both motors (J), Motor modes only.
    pub electrical_energy_j: f64,
}

/// Why a plant could not be built or trimmed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    #[error("invalid parameters: {0}")]
    Param(#[from] crate::physics::params::ParamError),
    #[error("fin drive: {0}")]
    FinDrive(#[from] FinDriveError),
    #[error("tail_motor: {0}")]
    TailMotor(#[from] MotorError),
    #[error("tail: {0}")]
    Tail(#[from] TailError),
    #[error("cruise speed {speed_m_s} m/s is out of range: allowed (0, {max_m_s}] m/s")]
    SpeedOutOfRange { speed_m_s: f64, max_m_s: f64 },
    #[error("trim did not converge at {speed_m_s} m/s (residual force {residual_n} N)")]
    TrimFailed { speed_m_s: f64, residual_n: f64 },
}

const N: usize = 11;
const IX: usize = 0;
const IY: usize = 1;
const IPSI: usize = 2;
const IU: usize = 3;
const IV: usize = 4;
const IR: usize = 5;
const IFIN: usize = 6;
const IFIN_RATE: usize = 7;
const ITAIL: usize = 8;
const ITAIL_RATE: usize = 9;
const IENERGY: usize = 10;

/// Highest cruise speed `trim_cruise` accepts (m/s): 3 BL/s of the 0.8 m robot.
pub const MAX_TRIM_SPEED_M_S: f64 = 2.4;

/// The simulated vehicle.
#[derive(Debug, Clone)]
pub struct Vehicle {
    chain: Chain,
    wave: TailWave,
    caudal: CaudalFin,
    fin_drive: FinDrive,
    tail_motor: Gearmotor,
    options: ModelOptions,
    fin_mode: FinDriveMode,
    tail_mode: TailDriveMode,
    step_s: f64,
    body_length_m: f64,
    s: [f64; N],
    time_s: f64,
    state: PlantState,
    warned_nan: bool,
    /// Boxed: a step takes it out for [`Vehicle::derivative`] (`&self`, called by the
    /// integrator) and puts it back, moving a pointer rather than the pose.
    pose: Option<Box<PoseAt>>,
}

/// The chain's pose at the last tail crank angle it was evaluated at. The pose is a function
/// of that angle alone, and the same angle comes back bit for bit: the state after a step
/// ([`Vehicle::refresh_state`]) is the next step's first RK4 stage, and with a prescribed tail
/// rate the second and third stages share their angle. Reusing it gives the same bits.
#[derive(Debug, Clone, Copy, Default)]
struct PoseAt {
    /// `to_bits` of the crank angle `pose` belongs to (`None`: nothing evaluated yet).
    phi_bits: Option<u64>,
    pose: ChainPose,
}

impl PoseAt {
    fn at(&mut self, chain: &Chain, wave: &TailWave, phi_rad: f64) -> &ChainPose {
        if self.phi_bits != Some(phi_rad.to_bits()) {
            self.pose = chain.pose(&wave.shape(phi_rad));
            self.phi_bits = Some(phi_rad.to_bits());
        }
        &self.pose
    }
}

impl Vehicle {
    /// Build the plant from validated parameters (validated again here).
    pub fn new(params: &VehicleParams) -> Result<Vehicle, PlantError> {
        params.validate()?;
        let rho = params.water.density_kg_m3;
        let options = params.model.resolve();
        let b = &params.body;
        let cyl = |l: f64, r: f64| Cylinder {
            munk_moment_factor: b.munk_moment_factor,
            coupling: options.readings.coupling,
            ..Cylinder::new(
                l,
                r,
                rho,
                b.drag_coefficient_axial,
                b.drag_coefficient_lateral,
                b.axial_added_mass_ratio,
            )
        };
        let mut forebody = cyl(b.forebody_length_m, b.forebody_radius_m);
        if options.readings.damping_length == DampingLength::BodyLength {
            // Table 2's N_r|r| = ρ A_l c_D,l L³/16, A_l = 2RL, with L the robot's length.
            let l = b.body_length_m;
            forebody.damping_r_kg_m2 =
                rho * 2.0 * b.forebody_radius_m * l * b.drag_coefficient_lateral * l.powi(3) / 16.0;
        }
        let chain = Chain {
            bodies: [
                forebody,
                cyl(b.tail_link_lengths_m[0], b.tail_link_radii_m[0]),
                cyl(b.tail_link_lengths_m[1], b.tail_link_radii_m[1]),
                cyl(b.tail_link_lengths_m[2], b.tail_link_radii_m[2]),
            ],
        };
        let t = &params.tail;
        let wave = TailWave::from_wave(
            b.tail_link_lengths_m,
            t.tip_amplitude_m,
            t.wavelength_m,
            t.envelope_exponent,
        )?;
        let c = &params.caudal_fin;
        let caudal = CaudalFin {
            thrust_coefficient: c.thrust_coefficient,
            lateral_coefficient: c.lateral_coefficient,
            moment_coefficient: c.moment_coefficient,
            translation_amplitude_m: c.translation_amplitude_m,
            span_m: c.span_m,
            chord_m: c.chord_m,
            water_density_kg_m3: rho,
            tip_phase_rad: wave.tip_phase_rad,
            thrust_wave: options.readings.caudal_thrust,
        };
        let fin_drive = FinDrive::with_law(
            &params.mechanism,
            &params.fin,
            &params.fin_motor,
            &params.water,
            FinLaw::from_options(&options),
        )?;
        let tail_motor = Gearmotor::new(&params.tail_motor, "tail_motor")?;
        let mut s = [0.0; N];
        s[IFIN] = fin_drive.mechanism.parking_crank_rad();
        let mut v = Vehicle {
            chain,
            wave,
            caudal,
            fin_drive,
            tail_motor,
            options,
            fin_mode: FinDriveMode::Motor,
            tail_mode: TailDriveMode::Motor,
            step_s: params.sim.step_s,
            body_length_m: b.body_length_m,
            s,
            time_s: 0.0,
            state: PlantState::default(),
            warned_nan: false,
            pose: Some(Box::default()),
        };
        v.refresh_state(&PlantInput::default());
        Ok(v)
    }

    /// Select the fin drive mode; a prescribed rate takes effect immediately.
    pub fn set_fin_mode(&mut self, m: FinDriveMode) {
        self.fin_mode = m;
        if let FinDriveMode::ConstantCrankRate { crank_rate_rad_s } = m {
            self.s[IFIN_RATE] = finite_or_zero(crank_rate_rad_s);
        }
        self.refresh_state(&PlantInput::default());
    }

    /// Select the tail drive mode; a prescribed frequency takes effect immediately.
    pub fn set_tail_mode(&mut self, m: TailDriveMode) {
        self.tail_mode = m;
        if let TailDriveMode::ConstantFrequency { tail_hz } = m {
            self.s[ITAIL_RATE] = TAU * finite_or_zero(tail_hz);
        }
        self.refresh_state(&PlantInput::default());
    }

    /// The model readings in force (`[model]`).
    pub fn model(&self) -> &ModelOptions {
        &self.options
    }

    /// Body length BL (m).
    pub fn body_length_m(&self) -> f64 {
        self.body_length_m
    }

    /// Integrator step (s).
    pub fn step_size_s(&self) -> f64 {
        self.step_s
    }

    /// Override the integrator step (s); non-finite or non-positive values are ignored.
    pub fn set_step_size_s(&mut self, step_s: f64) {
        if step_s.is_finite() && step_s > 0.0 {
            self.step_s = step_s;
        }
    }

    /// The body chain (for analysis and tests).
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The caudal fin (Eq. 13 loads).
    pub fn caudal_fin(&self) -> &CaudalFin {
        &self.caudal
    }

    /// The fin drive (mechanism, fins, fin motor).
    pub fn fin_drive(&self) -> &FinDrive {
        &self.fin_drive
    }

    /// Overwrite the forebody's body-frame velocity (surge, sway in m/s, yaw rate in rad/s),
    /// e.g. to apply a disturbance. Non-finite values are ignored.
    pub fn set_body_velocity(&mut self, surge_m_s: f64, sway_m_s: f64, yaw_rate_rad_s: f64) {
        if surge_m_s.is_finite() && sway_m_s.is_finite() && yaw_rate_rad_s.is_finite() {
            self.s[IU] = surge_m_s;
            self.s[IV] = sway_m_s;
            self.s[IR] = yaw_rate_rad_s;
            self.refresh_state(&PlantInput::default());
        }
    }

    /// Latest state.
    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// Advance by `dt_s` with internal fixed sub-steps of `[sim] step_s` (plus one shorter
    /// final sub-step when `dt_s` is not a multiple). Non-finite or non-positive `dt_s` does
    /// nothing; NaN duties are treated as 0 (logged once).
    pub fn step(&mut self, input: &PlantInput, dt_s: f64) {
        let input = self.sanitise(input);
        let (n, rem) = split_interval(dt_s, self.step_s);
        for _ in 0..n {
            self.sub_step(&input, self.step_s);
        }
        if rem > 0.0 {
            self.sub_step(&input, rem);
        }
        self.refresh_state(&input);
    }

    fn sanitise(&mut self, input: &PlantInput) -> PlantInput {
        if (input.fin_duty.is_nan() || input.tail_duty.is_nan()) && !self.warned_nan {
            tracing::warn!(?input, "NaN motor duty treated as 0");
            self.warned_nan = true;
        }
        PlantInput {
            fin_duty: finite_or_zero(input.fin_duty).clamp(-1.0, 1.0),
            tail_duty: finite_or_zero(input.tail_duty).clamp(-1.0, 1.0),
        }
    }

    fn sub_step(&mut self, input: &PlantInput, h_s: f64) {
        let t0 = self.time_s;
        let mut pose = self.pose.take().unwrap_or_default();
        let mut f = |_t: f64, s: &[f64; N]| self.derivative(s, input, &mut pose);
        let next = rk4_step(&mut f, t0, &self.s, h_s);
        self.pose = Some(pose);
        if next.iter().all(|x| x.is_finite()) {
            self.s = next;
        } else {
            tracing::error!(time_s = t0, "non-finite plant state: step rejected");
        }
        self.time_s = t0 + h_s;
    }

    fn derivative(&self, s: &[f64; N], input: &PlantInput, pose: &mut PoseAt) -> [f64; N] {
        let (u, v, r) = (s[IU], s[IV], s[IR]);
        let mut ds = [0.0; N];
        let (sp, cp) = s[IPSI].sin_cos();
        ds[IX] = u * cp - v * sp;
        ds[IY] = u * sp + v * cp;
        ds[IPSI] = r;
        ds[IFIN] = s[IFIN_RATE];
        ds[ITAIL] = s[ITAIL_RATE];
        // Fin crank.
        let (fin_accel, fin_loads, fin_power_w) = match self.fin_mode {
            FinDriveMode::Motor => {
                let e = self
                    .fin_drive
                    .evaluate(s[IFIN], s[IFIN_RATE], input.fin_duty, u, r);
                let power = self
                    .fin_drive
                    .motor
                    .electrical_power_w(input.fin_duty, s[IFIN_RATE]);
                (e.crank_accel_rad_s2, e.loads, power)
            }
            FinDriveMode::ConstantCrankRate { .. } => {
                let loads = self.fin_drive.loads(s[IFIN], s[IFIN_RATE], 0.0, u, r);
                (0.0, loads, 0.0)
            }
        };
        ds[IFIN_RATE] = fin_accel;
        // Tail and body.
        let pose = pose.at(&self.chain, &self.wave, s[ITAIL]);
        let ext = ExternalLoads {
            forebody: [
                fin_loads.surge_force_n,
                fin_loads.sway_force_n,
                fin_loads.yaw_moment_nm,
            ],
            caudal: self.caudal.loads(s[ITAIL], s[ITAIL_RATE]),
        };
        let (tail_dof, tail_power_w) = match self.tail_mode {
            TailDriveMode::Motor => (
                TailDof::Driven {
                    inertia_kg_m2: self.tail_motor.reflected_inertia_kg_m2(),
                    torque_nm: self
                        .tail_motor
                        .output_torque_nm(input.tail_duty, s[ITAIL_RATE]),
                },
                self.tail_motor
                    .electrical_power_w(input.tail_duty, s[ITAIL_RATE]),
            ),
            TailDriveMode::ConstantFrequency { .. } => {
                (TailDof::Prescribed { accel_rad_s2: 0.0 }, 0.0)
            }
        };
        if let Some(a) = self
            .chain
            .accelerations(pose, [u, v, r], s[ITAIL_RATE], &ext, tail_dof)
        {
            ds[IU] = a.body_accel[0];
            ds[IV] = a.body_accel[1];
            ds[IR] = a.body_accel[2];
            ds[ITAIL_RATE] = a.tail_accel_rad_s2;
        }
        ds[IENERGY] = fin_power_w + tail_power_w;
        ds
    }

    fn refresh_state(&mut self, input: &PlantInput) {
        let s = self.s;
        let fin_current_a = match self.fin_mode {
            FinDriveMode::Motor => self.fin_drive.motor.current_a(input.fin_duty, s[IFIN_RATE]),
            FinDriveMode::ConstantCrankRate { .. } => 0.0,
        };
        let tail_current_a = match self.tail_mode {
            TailDriveMode::Motor => self.tail_motor.current_a(input.tail_duty, s[ITAIL_RATE]),
            TailDriveMode::ConstantFrequency { .. } => 0.0,
        };
        let pose = self.pose.get_or_insert_default();
        let com = self
            .chain
            .centre_of_mass_m(pose.at(&self.chain, &self.wave, s[ITAIL]));
        let (sp, cp) = s[IPSI].sin_cos();
        self.state = PlantState {
            time_s: self.time_s,
            x_m: s[IX],
            y_m: s[IY],
            heading_rad: s[IPSI],
            surge_m_s: s[IU],
            sway_m_s: s[IV],
            yaw_rate_rad_s: s[IR],
            com_x_m: s[IX] + cp * com[0] - sp * com[1],
            com_y_m: s[IY] + sp * com[0] + cp * com[1],
            fin_crank_rad: s[IFIN],
            fin_crank_rate_rad_s: s[IFIN_RATE],
            tail_crank_rad: s[ITAIL],
            tail_crank_rate_rad_s: s[ITAIL_RATE],
            fin_encoder_count: self.fin_drive.motor.encoder_count(s[IFIN]),
            tail_encoder_count: self.tail_motor.encoder_count(s[ITAIL]),
            fin_motor_current_a: fin_current_a,
            tail_motor_current_a: tail_current_a,
            battery_v: self.fin_drive.motor.params().supply_voltage_v,
            electrical_energy_j: s[IENERGY],
        };
    }

    /// Total axial drag (N) of the straight chain at surge speed `speed_m_s` (Eq. 12, X_u|u|).
    pub fn straight_drag_n(&self, speed_m_s: f64) -> f64 {
        self.chain
            .bodies
            .iter()
            .map(|b| b.damping_x_kg_m)
            .sum::<f64>()
            * speed_m_s
            * speed_m_s
    }

    /// Tail frequency (Hz) of the analytic thrust–drag balance at `speed_m_s`: mean Eq. 13
    /// thrust K_T ρ A0² f² B c / 2 equal to the straight chain's axial drag.
    pub fn analytic_cruise_tail_hz(&self, speed_m_s: f64) -> f64 {
        self.caudal
            .frequency_for_thrust_hz(self.straight_drag_n(speed_m_s))
    }

    /// Places the forebody at world position (`x_m`, `y_m`) with heading `heading_rad`
    /// (counter-clockwise from +x), keeping every velocity: the start pose of a simulation.
    pub fn set_pose(&mut self, x_m: f64, y_m: f64, heading_rad: f64) {
        self.s[IX] = finite_or_zero(x_m);
        self.s[IY] = finite_or_zero(y_m);
        self.s[IPSI] = finite_or_zero(heading_rad);
        self.refresh_state(&PlantInput::default());
    }

    /// Put the vehicle in steady straight cruise at `speed_m_s`: fins parked (crank at the
    /// parking angle, at rest), tail at the trimmed frequency, surge = `speed_m_s` and the
    /// periodic sway/yaw of the beating tail established; position, heading and time are kept.
    ///
    /// The trim starts from the analytic thrust–drag balance and corrects it by simulation for
    /// the tail links' own (resistive and reactive) forces: a Newton iteration on the mean surge
    /// acceleration over whole tail beats at the target speed. A tail in `ConstantFrequency`
    /// mode gets the trimmed frequency; in `Motor` mode the caller must command the duty.
    /// Returns the trimmed tail frequency (Hz).
    pub fn trim_cruise(&mut self, speed_m_s: f64) -> Result<f64, PlantError> {
        if !(speed_m_s.is_finite() && speed_m_s > 0.0 && speed_m_s <= MAX_TRIM_SPEED_M_S) {
            return Err(PlantError::SpeedOutOfRange {
                speed_m_s,
                max_m_s: MAX_TRIM_SPEED_M_S,
            });
        }
        let mass_kg: f64 = self.chain.bodies.iter().map(|b| b.mass_diagonal()[0]).sum();
        let drag_n = self.straight_drag_n(speed_m_s);
        let mut tail_hz = self.analytic_cruise_tail_hz(speed_m_s);
        let mut probe = self.clone();
        probe.fin_mode = FinDriveMode::ConstantCrankRate {
            crank_rate_rad_s: 0.0,
        };
        probe.s[IFIN] = probe.fin_drive.mechanism.parking_crank_rad();
        probe.s[IFIN_RATE] = 0.0;
        probe.s[IU] = speed_m_s;
        probe.s[IV] = 0.0;
        probe.s[IR] = 0.0;
        let none = PlantInput::default();
        let mut residual_n = f64::INFINITY;
        for _ in 0..12 {
            probe.tail_mode = TailDriveMode::ConstantFrequency { tail_hz };
            probe.s[ITAIL_RATE] = TAU * tail_hz;
            let beat_s = 1.0 / tail_hz;
            // One beat to settle the periodic sway/yaw, then two measured beats from the target.
            probe.step(&none, beat_s);
            probe.s[IU] = speed_m_s;
            probe.step(&none, 2.0 * beat_s);
            let accel = (probe.s[IU] - speed_m_s) / (2.0 * beat_s);
            residual_n = mass_kg * accel;
            probe.s[IU] = speed_m_s;
            if residual_n.abs() < 5e-3 * drag_n {
                self.s[IU] = speed_m_s;
                self.s[IV] = probe.s[IV];
                self.s[IR] = probe.s[IR];
                self.s[ITAIL] = probe.s[ITAIL];
                self.s[ITAIL_RATE] = TAU * tail_hz;
                self.s[IFIN] = probe.s[IFIN];
                self.s[IFIN_RATE] = 0.0;
                if let FinDriveMode::ConstantCrankRate { .. } = self.fin_mode {
                    self.fin_mode = FinDriveMode::ConstantCrankRate {
                        crank_rate_rad_s: 0.0,
                    };
                }
                if let TailDriveMode::ConstantFrequency { .. } = self.tail_mode {
                    self.tail_mode = TailDriveMode::ConstantFrequency { tail_hz };
                }
                self.refresh_state(&none);
                return Ok(tail_hz);
            }
            // Mean thrust must change by −residual: scale f (thrust ∝ f²).
            let thrust_n = self.caudal.mean_thrust_n(tail_hz);
            let wanted_n = (thrust_n - residual_n).max(0.25 * thrust_n);
            tail_hz = self.caudal.frequency_for_thrust_hz(wanted_n);
        }
        Err(PlantError::TrimFailed {
            speed_m_s,
            residual_n,
        })
    }
}

fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() { x } else { 0.0 }
}
