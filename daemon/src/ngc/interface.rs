//! The core's interface types: measurements in, commands, rejections, outputs and telemetry.
//!
//! All plain values; [`Telemetry`] and [`CoreOutput`] are `Copy` and heap-free so the shell
//! can copy them into bus messages.

use super::encoder::EncoderReading;
use super::mission::Waypoint;
use super::navigation::ImuMeasurement;
use crate::vocabulary::{FaultSet, FinDirection, Mode, RejectReason};

/// Vehicle body length, m (paper §2: the robot is 800 mm long). Speeds in commands are in
/// body lengths per second (BL/s).
pub const BODY_LENGTH_M: f64 = 0.8;

/// Measurements handed to one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoreInput {
    /// Monotonic time of this step, s (same clock as the IMU stamps).
    pub now_s: f64,
    /// Latest IMU sample received (repeated samples are ignored by stamp).
    pub imu: Option<ImuMeasurement>,
    pub fin_encoder: EncoderReading,
    pub tail_encoder: EncoderReading,
    /// Serial link to the motor driver is up.
    pub link_up: bool,
    /// Battery voltage read back from the driver, V.
    pub battery_v: Option<f64>,
    /// Hottest driver channel's temperature read back from the driver, degrees C.
    pub driver_temperature_c: Option<f64>,
}

/// Operator commands.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    SetMode(Mode),
    /// Hold this heading (rad, CCW from +x); switches to HeadingHold.
    SetHeading {
        heading_rad: f64,
    },
    /// Cruise speed, BL/s.
    SetSpeed {
        speed_bl_s: f64,
    },
    /// Replace the mission (does not start it unless a mission is running: then restarts).
    UploadMission {
        waypoints: Vec<Waypoint>,
    },
    /// Direct drive: signed fin crank frequency (0 or `min_hz..=max_hz` in magnitude) and tail
    /// frequency (`0..=tail.max_hz`), Hz; switches to Manual.
    Manual {
        fin_hz_signed: f64,
        tail_hz: f64,
    },
    /// Motors stopped, fins parked, mode Idle. Always accepted.
    Stop,
}

/// Why a command was refused; nothing was changed.
#[derive(Debug, Clone, PartialEq)]
pub struct Rejection {
    pub reason: RejectReason,
    pub message: String,
}

impl Rejection {
    pub(crate) fn new(reason: RejectReason, message: impl Into<String>) -> Rejection {
        Rejection {
            reason,
            message: message.into(),
        }
    }
}

/// Everything the core knows after a step (self-contained, `Copy`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Telemetry {
    /// `now_s` of the step that produced this.
    pub stamp_s: f64,
    pub mode: Mode,
    pub heading_est_rad: f64,
    pub yaw_rate_est_rad_s: f64,
    pub speed_est_m_s: f64,
    pub x_m: f64,
    pub y_m: f64,
    pub heading_setpoint_rad: f64,
    /// Setpoint minus estimate, wrapped, rad.
    pub heading_error_rad: f64,
    pub speed_setpoint_m_s: f64,
    pub fin_direction: FinDirection,
    pub fin_engaged: bool,
    /// Crank at the feathered angle, motor unpowered.
    pub fin_parked: bool,
    /// Fin-drive engagements since start.
    pub fin_engagements: u32,
    /// Signed crank frequency asked of the fin speed loop, Hz.
    pub fin_hz_commanded: f64,
    pub fin_hz_measured: f64,
    pub fin_crank_rad: f64,
    pub tail_hz_commanded: f64,
    pub tail_hz_measured: f64,
    pub fin_duty: f64,
    pub tail_duty: f64,
    pub faults: FaultSet,
    pub waypoint_index: u32,
    pub waypoints_total: u32,
    pub mission_complete: bool,
    /// Cross-track error of the active leg, m (0 outside missions).
    pub cross_track_m: f64,
    /// Length of this step when it overran `rates.max_step_s`, s (0 otherwise): the core
    /// restarted its speed loops from the measured speeds, and the shell logs that decision.
    pub loop_overrun_s: f64,
    /// Bus sequence number of the newest IMU sample this step used (0: none yet, or no bus).
    pub imu_sequence_used: u64,
    /// That sample's stamp, s (NaN: none yet).
    pub imu_stamp_used_s: f64,
    /// 1σ of the estimated x and y, m (NaN: not estimated).
    pub position_sigma_x_m: f64,
    pub position_sigma_y_m: f64,
    /// Estimated true speed / manoeuvring-map speed (1: the map taken as exact).
    pub speed_scale: f64,
    /// Position fixes fused / refused since start.
    pub position_fixes_accepted: u32,
    pub position_fixes_rejected: u32,
}

/// Duties for the motor driver plus telemetry.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CoreOutput {
    /// Fin motor duty, [-1, 1] (positive: forward = port turn).
    pub fin_duty: f64,
    /// Tail motor duty, [-1, 1].
    pub tail_duty: f64,
    pub telemetry: Telemetry,
}
