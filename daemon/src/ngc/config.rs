//! Typed configuration of the NGC core (the `[ngc.*]` tables of the daemon configs).
//!
//! Read from TOML with serde (`deny_unknown_fields` everywhere), then checked once by
//! [`NgcConfig::validate`]; every error names the key, the value and the allowed range.
//! Units are in the field names. Physical values and their provenance live in
//! `configs/ngc.toml`.

use serde::Deserialize;

/// A configuration value was missing, malformed or out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The TOML text could not be parsed into the typed structure.
    #[error("ngc config: {0}")]
    Parse(String),
    /// A value is outside its allowed range or inconsistent with another.
    #[error("ngc config: `{key}` = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        key: String,
        value: String,
        allowed: String,
    },
}

/// Whole NGC configuration.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct NgcConfig {
    pub rates: RatesConfig,
    pub navigation: NavigationConfig,
    pub sideslip: SideslipConfig,
    pub guidance: GuidanceConfig,
    pub heading_control: HeadingControlConfig,
    pub fin_drive: FinDriveConfig,
    pub tail: TailConfig,
    pub speed_loops: SpeedLoopsConfig,
    pub encoders: EncodersConfig,
    pub failsafe: FailsafeConfig,
}

/// Task rates. The core never reads a clock; these size buffers and bound `dt`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RatesConfig {
    /// Control-loop rate the shell steps the core at, Hz (>= 100).
    pub control_hz: f64,
    /// Highest IMU sample rate expected, Hz; sizes the heading filter buffer.
    pub imu_max_hz: f64,
    /// Longest `dt` one step integrates, s; a longer gap (a stalled loop) is clamped to this.
    pub max_step_s: f64,
}

/// Piecewise-linear map `x -> y`, both strictly increasing.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CruiseMap {
    /// Tail-beat frequency, Hz.
    pub tail_hz: Vec<f64>,
    /// Steady cruising speed at that tail frequency, m/s.
    pub speed_m_s: Vec<f64>,
}

/// Navigation: heading filter, IMU checks, speed estimate.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct NavigationConfig {
    /// An IMU sample older than this is stale, s.
    pub imu_stale_s: f64,
    /// Shortest moving-average window of the heading filter (tail stopped), s.
    pub filter_min_window_s: f64,
    /// Longest moving-average window (slowest tail beat), s.
    pub filter_max_window_s: f64,
    /// First-order lag of the speed estimate behind the cruise map, s.
    pub speed_lag_s: f64,
    /// Which heading filter: `kalman` (ripple-oscillator Kalman filter) or `fit` (sliding
    /// least-squares fit over one tail period).
    pub heading_filter: HeadingFilterKind,
    /// Kalman filter: IMU heading noise, deg (1 sigma).
    pub heading_noise_deg: f64,
    /// Kalman filter: gyro noise, deg/s (1 sigma).
    pub gyro_noise_deg_s: f64,
    /// Kalman filter: angular-acceleration process noise density, (rad/s^2)^2 s.
    pub accel_psd: f64,
    /// Kalman filter: ripple-amplitude process noise density, rad^2/s.
    pub ripple_psd: f64,
    /// Tail frequency -> steady speed.
    pub cruise_map: CruiseMap,
    /// Position fixes fused with the dead reckoning.
    pub position_fix: PositionFixConfig,
}

/// The position filter ([`super::position_fix`]): dead reckoning corrected by position fixes.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PositionFixConfig {
    /// 1σ of the start position per axis (at start and after a set position), m.
    pub initial_sigma_m: f64,
    /// 1σ of the speed scale (true speed / cruise-map speed) at start, dimensionless.
    pub initial_speed_scale_sigma: f64,
    /// Position random-walk density of the dead reckoning per axis, m²/s.
    pub position_psd_m2_s: f64,
    /// Speed-scale random-walk density, 1/s.
    pub speed_scale_psd_1_s: f64,
    /// Innovation gate: a fix whose squared Mahalanobis distance (2 degrees of freedom) exceeds
    /// this is rejected as an outlier.
    pub gate_chi2: f64,
    /// A fix measured longer ago than this is stale and rejected, s.
    pub max_age_s: f64,
    /// A fix stamped later than now by more than this is rejected, s.
    pub max_future_s: f64,
    /// A fix's σ is taken as at least this (no source collapses the filter), m.
    pub min_sigma_m: f64,
    /// This many outliers in a row that agree with each other put the position at the newest
    /// (the estimate, not the fixes, is taken to be wrong).
    pub reinit_after_outliers: u32,
}

/// Sideslip of the dead reckoning ([`super::sideslip`]): sway towards `-gain u r` with the
/// time constant `lag_m / u`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SideslipConfig {
    /// Speed rows of `gain_s`, m/s, strictly increasing.
    pub speed_m_s: Vec<f64>,
    /// Sway over surge times yaw rate, `-v / (u r)`, per speed row, s (0: no sideslip).
    pub gain_s: Vec<f64>,
    /// Distance swum over which the sway decays by e, m.
    pub lag_m: f64,
}

/// Heading filter variant.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum HeadingFilterKind {
    Kalman,
    Fit,
}

/// What to do after the last waypoint is reached.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum EndOfMission {
    /// Stop the tail, park the fins, mode Idle.
    Idle,
    /// Keep swimming on the heading of the last leg (mode HeadingHold).
    HoldHeading,
}

/// Line-of-sight waypoint guidance.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GuidanceConfig {
    /// Lookahead distance along the leg, m.
    pub lookahead_m: f64,
    /// A waypoint is reached within this distance, m.
    pub acceptance_radius_m: f64,
    /// The last waypoint is reached within this distance (or when passed), m.
    pub final_acceptance_radius_m: f64,
    /// A mission's turns onto the next leg plan this fraction of the manoeuvring map's top
    /// turn rate at the current speed (the shaped reference's rate and the wheel-over radius).
    pub turn_rate_fraction: f64,
    /// Action after the last waypoint.
    pub end_of_mission: EndOfMission,
    /// Largest mission accepted, waypoints.
    pub max_waypoints: usize,
    /// Largest |x| or |y| of a waypoint, m.
    pub max_abs_coord_m: f64,
}

/// Turn-rate map of the mechanism: steady yaw rate for each (speed, motor frequency).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ManoeuvringMap {
    /// Fin motor (crank) frequency columns, Hz, strictly increasing.
    pub motor_hz: Vec<f64>,
    /// Swimming speed rows, m/s, strictly increasing.
    pub speed_m_s: Vec<f64>,
    /// `turn_rate_rad_s[row][col]`: steady yaw rate, rad/s, strictly increasing along a row.
    pub turn_rate_rad_s: Vec<Vec<f64>>,
    /// `turn_speed_factor[row][col]`: surge speed in that steady turn over the cruise speed of
    /// the row, in (0, 1] (the fins' drag slows the fish; the dead reckoning needs it).
    pub turn_speed_factor: Vec<Vec<f64>>,
}

/// Heading controller and fin engagement.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HeadingControlConfig {
    /// Engage the fin drive when |heading error| exceeds this, deg.
    pub engage_deg: f64,
    /// Release only when |heading error| is below this, deg (< engage_deg: hysteresis).
    pub release_deg: f64,
    /// ... and |yaw rate| is below this, deg/s.
    pub release_rate_deg_s: f64,
    /// Minimum time between engage/release transitions, s.
    pub min_dwell_s: f64,
    /// Trim stroke: parked on a setpoint that does not turn, `trim_wait_s` after the last
    /// transition, with |heading error| above this fraction of one parking stroke's turn (and
    /// below `engage_deg`), the drive engages for exactly one crank revolution at
    /// `fin_drive.park_max_hz` towards the setpoint (one power stroke), then parks. 0: off.
    pub trim_fraction: f64,
    /// ... the wait, s (the coast after a release or a trim dies out first).
    pub trim_wait_s: f64,
    /// Feedback gain from yaw-rate error to fin frequency, Hz per rad/s; one entry per row of
    /// `manoeuvring_map.speed_m_s` (linear between rows, clamped outside, as every entry of
    /// the speed schedule below).
    pub rate_gain_hz_per_rad_s: Vec<f64>,
    /// Yaw angular acceleration available at `fin_drive.max_hz` from rest, rad/s^2.
    pub yaw_accel_max_rad_s2: f64,
    /// Braking deceleration the braking profile plans with, as a multiple of
    /// `yaw_accel_max_rad_s2`, per speed row (braking from a turn also has the body's damping,
    /// so it may exceed 1).
    pub brake_accel_fraction: Vec<f64>,
    /// Lead added to the stopping angle as `|r| * lead`, s, per speed row: the fin motor's
    /// reversal, less what the body's damping brakes on top of `brake_accel_fraction`.
    pub brake_lead_s: Vec<f64>,
    /// Cap on the commanded turn rate as a fraction of the map's rate at max_hz, 0..1.
    pub turn_rate_fraction: f64,
    /// Near the target the desired rate is at most |error| / this (exponential end game), s,
    /// per speed row.
    pub approach_time_s: Vec<f64>,
    /// Steady turn rate per (speed, motor frequency).
    pub manoeuvring_map: ManoeuvringMap,
}

/// Fin drive (pectoral-fin mechanism motor).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FinDriveConfig {
    /// Lowest crank frequency while engaged, Hz.
    pub min_hz: f64,
    /// Highest crank frequency, Hz.
    pub max_hz: f64,
    /// Crank angle at which the fins are feathered (flat), rad in [0, 2 pi).
    pub park_crank_rad: f64,
    /// Parked when within this of `park_crank_rad`, rad.
    pub park_tolerance_rad: f64,
    /// Fastest crank frequency used to reach the park angle, Hz.
    pub park_max_hz: f64,
    /// Parking approach gain, Hz per rad of crank-angle error.
    pub park_gain_hz_per_rad: f64,
}

/// Tail-beat drive: speed setpoint -> tail frequency.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TailConfig {
    /// Speed setpoint breakpoints, m/s.
    pub speed_m_s: Vec<f64>,
    /// Tail frequency for that speed, Hz.
    pub tail_hz: Vec<f64>,
    /// Highest tail frequency ever commanded, Hz.
    pub max_hz: f64,
}

/// One motor speed loop (PI + feed-forward, anti-windup, setpoint slew).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SpeedLoopConfig {
    /// Motor constant: steady crank frequency at duty 1, Hz (feed-forward duty = sp / this).
    pub hz_per_duty: f64,
    /// Proportional gain, duty per Hz.
    pub kp_duty_per_hz: f64,
    /// Integral gain, duty per (Hz s).
    pub ki_duty_per_hz_s: f64,
    /// |integral term| limit, duty.
    pub integral_limit_duty: f64,
    /// Setpoint slew-rate limit, Hz/s.
    pub setpoint_rate_hz_s: f64,
}

/// Both speed loops.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SpeedLoopsConfig {
    pub fin: SpeedLoopConfig,
    pub tail: SpeedLoopConfig,
}

/// One encoder channel.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EncoderConfig {
    /// Encoder counts per motor revolution (before the gearbox).
    pub counts_per_rev: u32,
    /// Gearbox ratio N: motor revolutions per crank revolution.
    pub gear_ratio: f64,
    /// The counter wraps modulo this many counts (0: never wraps).
    pub counter_modulus: i64,
    /// Low-pass time constant of the speed estimate, s.
    pub speed_filter_s: f64,
    /// Driven means |duty| above this.
    pub frozen_duty: f64,
    /// Frozen when driven with no count change for this long, s.
    pub frozen_s: f64,
}

/// Both encoders.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EncodersConfig {
    pub fin: EncoderConfig,
    pub tail: EncoderConfig,
}

/// Reaction to a vehicle-level fault.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Reaction {
    /// Flag it only.
    Warn,
    /// Enter mode Failsafe: fins parked, tail stopped.
    Failsafe,
}

/// Reaction to an encoder fault.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum EncoderReaction {
    /// Stop that motor only.
    StopMotor,
    /// Stop that motor and enter mode Failsafe.
    Failsafe,
}

/// Failsafe thresholds and reactions.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FailsafeConfig {
    /// IMU stale or invalid (heading modes only).
    pub imu: Reaction,
    /// Encoder frozen while driven, or unreadable.
    pub encoder: EncoderReaction,
    /// Serial link down (the shell retries).
    pub link_down: Reaction,
    /// Battery below this is low, V.
    pub battery_low_v: f64,
    /// Battery clears above `battery_low_v + this`, V.
    pub battery_hysteresis_v: f64,
    /// Reaction to a low battery.
    pub battery_low: Reaction,
    /// Reaction to a control step longer than `rates.max_step_s` (the loop stalled): `warn`
    /// flags it and restarts the speed loops from the measured speeds; `failsafe` also enters
    /// mode Failsafe.
    pub loop_overrun: Reaction,
    /// The loop-overrun fault stays raised this long after the stall, s (so a state sampled at
    /// the state rate shows it).
    pub loop_overrun_hold_s: f64,
    /// Driver temperature (hottest channel, read back by the link) above this is over
    /// temperature, degrees C.
    pub driver_temperature_max_c: f64,
    /// Over temperature clears below `driver_temperature_max_c - this`, degrees C.
    pub driver_temperature_hysteresis_c: f64,
    /// Reaction to an over-temperature driver.
    pub driver_over_temperature: Reaction,
}

impl NgcConfig {
    /// Parse TOML text (the `[ngc]` table's contents) and validate it.
    pub fn from_toml_str(text: &str) -> Result<NgcConfig, ConfigError> {
        let cfg: NgcConfig = toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Parse the `[ngc]` table of a whole daemon config file (other top-level tables are
    /// ignored here; their owners parse them) and validate it. `configs/ngc.toml`
    /// is such a file.
    pub fn from_daemon_toml_str(text: &str) -> Result<NgcConfig, ConfigError> {
        #[derive(Deserialize)]
        struct DaemonFile {
            ngc: NgcConfig,
        }
        let f: DaemonFile = toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
        f.ngc.validate()?;
        Ok(f.ngc)
    }
}
