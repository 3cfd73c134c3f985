//! Payload types of the vehicle bus: what every process (scomberd, the simulated plant,
//! scomberctl, third-party tools) reads and writes in shared memory.
//!
//! Every payload is `#[repr(C)]`, self-contained (no pointers, no heap), has no implicit padding
//! (checked by tests against the Python `struct` formats below) and carries
//! `stamp_ns` (CLOCK_MONOTONIC nanoseconds, set by the publishing process's shell) and
//! `sequence` (assigned by the bus layer: 1, 2, 3, ... per publisher, gap-free).
//!
//! Enumerations are carried as `u32`/`i32` with the values of [`crate::vocabulary`]; flags are
//! `u32` 0/1 rather than `bool`, because a `bool` byte other than 0 or 1 written by a foreign
//! process would be undefined behaviour in Rust. Unknown values decode to `None`, never panic.
//! Quantities that the hardware did not report are `NaN` ("unknown").

use iceoryx2::prelude::ZeroCopySend;

use crate::vocabulary::{FaultSet, FinDirection, LinkState, Mode, RejectReason};

/// Most waypoints one mission upload can carry.
pub const MAX_WAYPOINTS: usize = 64;
/// Capacity of the UTF-8 text of a [`CommandReply`], in bytes.
pub const REPLY_TEXT_CAPACITY: usize = 128;

/// A heading sample from the IMU/AHRS (or the simulated plant in HIL).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("scomber::bus::ImuSample::v1")]
pub struct ImuSample {
    /// CLOCK_MONOTONIC time the sample was taken, ns.
    pub stamp_ns: u64,
    /// Publisher-local sequence number, assigned by the bus (1, 2, ...).
    pub sequence: u64,
    /// Heading ψ, rad, counter-clockwise from world +x (z up), any range (wrapped by the reader).
    pub heading_rad: f64,
    /// Yaw rate, rad/s, positive counter-clockwise.
    pub yaw_rate_rad_s: f64,
    /// 1 = the sensor vouches for this sample, 0 = invalid (calibrating, saturated, ...).
    pub valid: u32,
    /// Always 0.
    pub reserved: u32,
}

impl ImuSample {
    /// Python `struct` format (little-endian, no padding) of this payload.
    pub const PYTHON_STRUCT_FORMAT: &'static str = "<QQddII";

    pub fn new(stamp_ns: u64, heading_rad: f64, yaw_rate_rad_s: f64, valid: bool) -> Self {
        ImuSample {
            stamp_ns,
            sequence: 0,
            heading_rad,
            yaw_rate_rad_s,
            valid: valid as u32,
            reserved: 0,
        }
    }

    /// Valid flag set and both values finite.
    pub fn is_usable(&self) -> bool {
        self.valid == 1 && self.heading_rad.is_finite() && self.yaw_rate_rad_s.is_finite()
    }
}

/// The daemon's view of the vehicle, published at a fixed rate (default 50 Hz).
///
/// Speeds are in body lengths per second (BL = 0.8 m), the unit operators command in.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("scomber::bus::VehicleState::v3")]
pub struct VehicleState {
    /// CLOCK_MONOTONIC time of this state, ns.
    pub stamp_ns: u64,
    /// Publisher-local sequence number, assigned by the bus (1, 2, ...).
    pub sequence: u64,

    /// Estimated heading ψ, rad in (-π, π], counter-clockwise from +x.
    pub heading_rad: f64,
    /// Estimated yaw rate, rad/s, positive counter-clockwise.
    pub yaw_rate_rad_s: f64,
    /// Estimated forward speed, BL/s.
    pub speed_bl_s: f64,
    /// Dead-reckoned position, world x, m.
    pub x_m: f64,
    /// Dead-reckoned position, world y, m.
    pub y_m: f64,
    /// Heading setpoint, rad (NaN when none, e.g. idle or manual).
    pub heading_setpoint_rad: f64,
    /// Speed setpoint, BL/s (NaN when none).
    pub speed_setpoint_bl_s: f64,

    /// Fin-drive motor frequency commanded, Hz (crank revolutions per second, ≥ 0).
    pub fin_motor_hz_commanded: f64,
    /// Fin-drive motor frequency measured from the encoder, Hz (NaN if unknown).
    pub fin_motor_hz_measured: f64,
    /// Fin crank angle from the encoder, rad in [0, 2π) (NaN if unknown).
    pub fin_crank_angle_rad: f64,
    /// Tail-beat frequency commanded, Hz.
    pub tail_hz_commanded: f64,
    /// Tail-beat frequency measured from the encoder, Hz (NaN if unknown).
    pub tail_hz_measured: f64,
    /// Fin motor duty output, [-1, 1] (sign = direction).
    pub fin_duty: f64,
    /// Tail motor duty output, [-1, 1].
    pub tail_duty: f64,

    /// Battery voltage read back from the driver, V (NaN if unknown).
    pub battery_v: f64,
    /// Fin motor current read back from the driver, A (NaN if unknown).
    pub fin_current_a: f64,
    /// Tail motor current read back from the driver, A (NaN if unknown).
    pub tail_current_a: f64,
    /// Driver temperature at the fin channel, °C (NaN if unknown).
    pub fin_driver_temperature_c: f64,
    /// Driver temperature at the tail channel, °C (NaN if unknown).
    pub tail_driver_temperature_c: f64,

    /// How late the control loop woke after its absolute deadline (tick start − ideal tick
    /// time), median over the statistics window (the last 1024 ticks), ns.
    pub loop_lateness_p50_ns: u64,
    /// Wake lateness, 99th percentile over the window, ns.
    pub loop_lateness_p99_ns: u64,
    /// Largest wake lateness over the window, ns.
    pub loop_lateness_max_ns: u64,
    /// Control-loop deadline overruns since start.
    pub loop_overruns: u64,
    /// Control-loop iterations since start.
    pub loop_count: u64,

    /// [`Mode`] as u32.
    pub mode: u32,
    /// [`LinkState`] of the motor-driver serial link as u32.
    pub link_state: u32,
    /// Active faults, [`FaultSet`] bits.
    pub fault_flags: u32,
    /// [`FinDirection`] as i32 (0 parked, +1 port, −1 starboard).
    pub fin_direction: i32,
    /// 1 while the fin drive is engaged (beating), 0 while parked.
    pub fin_engaged: u32,
    /// Index of the waypoint being steered to (0-based).
    pub mission_waypoint_index: u32,
    /// Number of waypoints in the current mission (0 = none).
    pub mission_waypoint_count: u32,
    /// 1 once the last waypoint was reached.
    pub mission_complete: u32,

    /// Bus sequence number of the newest IMU sample this state's estimate used (0: none yet).
    /// Equal in consecutive states when no new sample arrived between their ticks.
    pub imu_sequence_used: u64,
    /// That sample's `stamp_ns` (0: none yet).
    pub imu_stamp_used_ns: u64,
    /// 1σ of the estimated position along world x, m (NaN: not estimated).
    pub position_sigma_x_m: f64,
    /// 1σ of the estimated position along world y, m (NaN: not estimated).
    pub position_sigma_y_m: f64,
    /// Estimated ratio of the true speed to the manoeuvring map's speed (1: map taken as exact).
    pub speed_scale: f64,
    /// Position fixes fused into the estimate since start.
    pub position_fixes_accepted: u32,
    /// Position fixes refused since start (outliers, stale, non-finite).
    pub position_fixes_rejected: u32,
}

impl VehicleState {
    /// Python `struct` format (little-endian, no padding) of this payload.
    pub const PYTHON_STRUCT_FORMAT: &'static str = "<QQ19d5Q3Ii4I2Q3d2I";

    /// A state with every measured quantity unknown (NaN) and everything else zero/idle.
    pub fn unknown() -> Self {
        VehicleState {
            heading_rad: f64::NAN,
            yaw_rate_rad_s: f64::NAN,
            speed_bl_s: f64::NAN,
            x_m: f64::NAN,
            y_m: f64::NAN,
            heading_setpoint_rad: f64::NAN,
            speed_setpoint_bl_s: f64::NAN,
            fin_motor_hz_measured: f64::NAN,
            fin_crank_angle_rad: f64::NAN,
            tail_hz_measured: f64::NAN,
            battery_v: f64::NAN,
            fin_current_a: f64::NAN,
            tail_current_a: f64::NAN,
            fin_driver_temperature_c: f64::NAN,
            tail_driver_temperature_c: f64::NAN,
            position_sigma_x_m: f64::NAN,
            position_sigma_y_m: f64::NAN,
            speed_scale: f64::NAN,
            ..Default::default()
        }
    }

    pub fn mode(&self) -> Option<Mode> {
        Mode::from_u32(self.mode)
    }
    pub fn link_state(&self) -> Option<LinkState> {
        link_state_from_u32(self.link_state)
    }
    pub fn faults(&self) -> FaultSet {
        FaultSet(self.fault_flags)
    }
    pub fn fin_direction(&self) -> Option<FinDirection> {
        fin_direction_from_i32(self.fin_direction)
    }
}

/// Decodes a [`LinkState`] carried as u32.
pub fn link_state_from_u32(value: u32) -> Option<LinkState> {
    LinkState::from_u32(value)
}

/// Name of a [`LinkState`] for logs and tools.
pub fn link_state_name(state: LinkState) -> &'static str {
    state.name()
}

/// Decodes a [`FinDirection`] carried as i32.
pub fn fin_direction_from_i32(value: i32) -> Option<FinDirection> {
    FinDirection::from_i32(value)
}

wire_enum! {
    /// What an [`Event`] reports.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
    pub enum EventKind: u32, decode from_u32 {
        /// `old_value`/`new_value` are [`Mode`] values.
        ModeChanged = 1 => "mode-changed",
        /// `fault_bit` is the [`crate::vocabulary::Fault`] raised; values are the fault sets before/after.
        FaultRaised = 2 => "fault-raised",
        /// `fault_bit` is the fault cleared; values are the fault sets before/after.
        FaultCleared = 3 => "fault-cleared",
        /// `old_value` is the waypoint index reached, `new_value` the next one.
        WaypointReached = 4 => "waypoint-reached",
        /// `new_value` is the number of waypoints completed.
        MissionComplete = 5 => "mission-complete",
        /// `old_value`/`new_value` are [`LinkState`] values.
        LinkStateChanged = 6 => "link-state-changed",
    }
}

/// Something that happened once: a mode change, a fault raised or cleared, a waypoint reached.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("scomber::bus::Event::v1")]
pub struct Event {
    /// CLOCK_MONOTONIC time of the event, ns.
    pub stamp_ns: u64,
    /// Publisher-local sequence number, assigned by the bus (1, 2, ...).
    pub sequence: u64,
    /// Value before (meaning depends on `kind`, see [`EventKind`]).
    pub old_value: i64,
    /// Value after.
    pub new_value: i64,
    /// [`EventKind`] as u32.
    pub kind: u32,
    /// The single [`crate::vocabulary::Fault`] of a fault event as its mask (`1 << bit`, the
    /// enum's value), else 0.
    pub fault_bit: u32,
}

impl Event {
    /// Python `struct` format (little-endian, no padding) of this payload.
    pub const PYTHON_STRUCT_FORMAT: &'static str = "<QQqqII";

    pub fn new(stamp_ns: u64, kind: EventKind, old_value: i64, new_value: i64) -> Self {
        Event {
            stamp_ns,
            sequence: 0,
            old_value,
            new_value,
            kind: kind as u32,
            fault_bit: 0,
        }
    }

    pub fn mode_changed(stamp_ns: u64, old: Mode, new: Mode) -> Self {
        Self::new(stamp_ns, EventKind::ModeChanged, old as i64, new as i64)
    }

    pub fn fault(
        stamp_ns: u64,
        raised: bool,
        fault: crate::vocabulary::Fault,
        before: FaultSet,
        after: FaultSet,
    ) -> Self {
        let kind = if raised {
            EventKind::FaultRaised
        } else {
            EventKind::FaultCleared
        };
        Event {
            fault_bit: fault as u32,
            ..Self::new(stamp_ns, kind, before.0 as i64, after.0 as i64)
        }
    }

    pub fn kind(&self) -> Option<EventKind> {
        EventKind::from_u32(self.kind)
    }
}

wire_enum! {
    /// Which command a [`CommandRequest`] carries.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
    pub enum CommandKind: u32, decode from_u32 {
        /// Field `mode` ([`Mode`] as u32).
        SetMode = 1 => "set-mode",
        /// Field `heading_rad`.
        SetHeading = 2 => "set-heading",
        /// Field `speed_bl_s`.
        SetSpeed = 3 => "set-speed",
        /// Fields `waypoints[..waypoint_count]`.
        UploadMission = 4 => "upload-mission",
        /// Fields `fin_hz_signed` (sign = direction, + = port) and `tail_hz`.
        Manual = 5 => "manual",
        /// No fields: stop both motors, park the fins, mode idle.
        Stop = 6 => "stop",
    }
}

/// An operator command (request of the request-response service). Only the fields of its
/// `kind` are meaningful; the others are zero.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("scomber::bus::CommandRequest::v1")]
pub struct CommandRequest {
    /// CLOCK_MONOTONIC time the client sent it, ns.
    pub stamp_ns: u64,
    /// Client-local sequence number, assigned by the bus; echoed in the reply.
    pub sequence: u64,
    /// SetHeading: heading ψ, rad, counter-clockwise from +x.
    pub heading_rad: f64,
    /// SetSpeed: forward speed, BL/s.
    pub speed_bl_s: f64,
    /// Manual: fin-drive motor frequency, Hz; sign = direction (+ port / counter-clockwise).
    pub fin_hz_signed: f64,
    /// Manual: tail-beat frequency, Hz.
    pub tail_hz: f64,
    /// UploadMission: waypoints `[x_m, y_m]` in the world frame, m; the first
    /// `waypoint_count` are used.
    pub waypoints: [[f64; 2]; MAX_WAYPOINTS],
    /// [`CommandKind`] as u32.
    pub kind: u32,
    /// SetMode: [`Mode`] as u32.
    pub mode: u32,
    /// UploadMission: number of valid entries in `waypoints` (1..=64).
    pub waypoint_count: u32,
    /// Always 0.
    pub reserved: u32,
}

impl Default for CommandRequest {
    fn default() -> Self {
        CommandRequest {
            stamp_ns: 0,
            sequence: 0,
            heading_rad: 0.0,
            speed_bl_s: 0.0,
            fin_hz_signed: 0.0,
            tail_hz: 0.0,
            waypoints: [[0.0; 2]; MAX_WAYPOINTS],
            kind: 0,
            mode: 0,
            waypoint_count: 0,
            reserved: 0,
        }
    }
}

/// A [`CommandRequest`] decoded and checked structurally (known kind and mode, finite numbers,
/// mission length 1..=64). Range checks against the configuration are the daemon's job.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command<'a> {
    SetMode(Mode),
    SetHeading { heading_rad: f64 },
    SetSpeed { speed_bl_s: f64 },
    UploadMission { waypoints: &'a [[f64; 2]] },
    Manual { fin_hz_signed: f64, tail_hz: f64 },
    Stop,
}

impl CommandRequest {
    /// Python `struct` format (little-endian, no padding) of this payload.
    pub const PYTHON_STRUCT_FORMAT: &'static str = "<QQ4d128d4I";

    fn of_kind(kind: CommandKind) -> Self {
        CommandRequest {
            kind: kind as u32,
            ..Default::default()
        }
    }
    pub fn set_mode(mode: Mode) -> Self {
        CommandRequest {
            mode: mode as u32,
            ..Self::of_kind(CommandKind::SetMode)
        }
    }
    pub fn set_heading(heading_rad: f64) -> Self {
        CommandRequest {
            heading_rad,
            ..Self::of_kind(CommandKind::SetHeading)
        }
    }
    pub fn set_speed(speed_bl_s: f64) -> Self {
        CommandRequest {
            speed_bl_s,
            ..Self::of_kind(CommandKind::SetSpeed)
        }
    }
    pub fn manual(fin_hz_signed: f64, tail_hz: f64) -> Self {
        CommandRequest {
            fin_hz_signed,
            tail_hz,
            ..Self::of_kind(CommandKind::Manual)
        }
    }
    pub fn stop() -> Self {
        Self::of_kind(CommandKind::Stop)
    }
    /// A mission upload; `Err(BadMission)` if `waypoints` is empty or longer than
    /// [`MAX_WAYPOINTS`].
    pub fn upload_mission(waypoints: &[[f64; 2]]) -> Result<Self, RejectReason> {
        if waypoints.is_empty() || waypoints.len() > MAX_WAYPOINTS {
            return Err(RejectReason::BadMission);
        }
        let mut request = Self::of_kind(CommandKind::UploadMission);
        request.waypoints[..waypoints.len()].copy_from_slice(waypoints);
        request.waypoint_count = waypoints.len() as u32;
        Ok(request)
    }

    pub fn kind(&self) -> Option<CommandKind> {
        CommandKind::from_u32(self.kind)
    }

    /// Decodes and structurally checks the request (see [`Command`]).
    pub fn decode(&self) -> Result<Command<'_>, RejectReason> {
        let finite = |v: f64| {
            if v.is_finite() {
                Ok(v)
            } else {
                Err(RejectReason::NotFinite)
            }
        };
        match self.kind().ok_or(RejectReason::Malformed)? {
            CommandKind::SetMode => Mode::from_u32(self.mode)
                .map(Command::SetMode)
                .ok_or(RejectReason::Malformed),
            CommandKind::SetHeading => Ok(Command::SetHeading {
                heading_rad: finite(self.heading_rad)?,
            }),
            CommandKind::SetSpeed => Ok(Command::SetSpeed {
                speed_bl_s: finite(self.speed_bl_s)?,
            }),
            CommandKind::UploadMission => {
                let count = self.waypoint_count as usize;
                if count == 0 || count > MAX_WAYPOINTS {
                    return Err(RejectReason::BadMission);
                }
                let waypoints = &self.waypoints[..count];
                if waypoints.iter().flatten().any(|v| !v.is_finite()) {
                    return Err(RejectReason::NotFinite);
                }
                Ok(Command::UploadMission { waypoints })
            }
            CommandKind::Manual => Ok(Command::Manual {
                fin_hz_signed: finite(self.fin_hz_signed)?,
                tail_hz: finite(self.tail_hz)?,
            }),
            CommandKind::Stop => Ok(Command::Stop),
        }
    }
}

/// The daemon's answer to one [`CommandRequest`].
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[type_name("scomber::bus::CommandReply::v1")]
pub struct CommandReply {
    /// CLOCK_MONOTONIC time the daemon answered, ns.
    pub stamp_ns: u64,
    /// The `sequence` of the request this answers (set by the bus).
    pub sequence: u64,
    /// 1 = accepted, 0 = rejected.
    pub accepted: u32,
    /// [`RejectReason`] as u32; 0 when accepted.
    pub reason: u32,
    /// Number of valid bytes in `message` (≤ 128).
    pub message_len: u32,
    /// Always 0.
    pub reserved: u32,
    /// Human-readable UTF-8 text (not NUL-terminated), e.g. why a value is out of range.
    pub message: [u8; REPLY_TEXT_CAPACITY],
}

impl Default for CommandReply {
    fn default() -> Self {
        CommandReply {
            stamp_ns: 0,
            sequence: 0,
            accepted: 0,
            reason: 0,
            message_len: 0,
            reserved: 0,
            message: [0; REPLY_TEXT_CAPACITY],
        }
    }
}

impl CommandReply {
    /// Python `struct` format (little-endian, no padding) of this payload.
    pub const PYTHON_STRUCT_FORMAT: &'static str = "<QQ4I128s";

    /// An acceptance with a short message (truncated to 128 bytes at a character boundary).
    pub fn accepted(message: &str) -> Self {
        let mut reply = CommandReply {
            accepted: 1,
            ..Default::default()
        };
        reply.set_message(message);
        reply
    }

    /// A rejection with its reason and an explanation.
    pub fn rejected(reason: RejectReason, message: &str) -> Self {
        let mut reply = CommandReply {
            reason: reason as u32,
            ..Default::default()
        };
        reply.set_message(message);
        reply
    }

    pub fn is_accepted(&self) -> bool {
        self.accepted == 1
    }

    /// The reject reason; `None` if accepted or the value is unknown.
    pub fn reason(&self) -> Option<RejectReason> {
        reject_reason_from_u32(self.reason)
    }

    /// Sets the text, truncated to [`REPLY_TEXT_CAPACITY`] bytes at a character boundary.
    pub fn set_message(&mut self, text: &str) {
        let mut end = text.len().min(REPLY_TEXT_CAPACITY);
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        self.message = [0; REPLY_TEXT_CAPACITY];
        self.message[..end].copy_from_slice(&text.as_bytes()[..end]);
        self.message_len = end as u32;
    }

    /// The text; a length beyond capacity is clamped and invalid UTF-8 replaced, never a panic.
    pub fn message(&self) -> String {
        let len = (self.message_len as usize).min(REPLY_TEXT_CAPACITY);
        String::from_utf8_lossy(&self.message[..len]).into_owned()
    }
}

/// Decodes a [`RejectReason`] carried as u32.
pub fn reject_reason_from_u32(value: u32) -> Option<RejectReason> {
    RejectReason::from_u32(value)
}

#[cfg(test)]
#[path = "messages_tests.rs"]
mod tests;
