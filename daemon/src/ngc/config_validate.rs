//! Validation of [`NgcConfig`]: every value against its entry of [`PARAMS`] (the one table of
//! the `[ngc.*]` keys, from which the README's reference is generated too), then the rules a
//! range cannot say (map shapes, the manoeuvring map covering the fin range, the counter
//! modulus above a few crank revolutions). Errors name the key, the value and the allowed range.

use std::f64::consts::TAU;

use super::config::{ConfigError, NgcConfig};
use crate::params::{Allowed, Bound, Get, Param, check};

fn range_err(key: &str, value: impl std::fmt::Display, allowed: impl Into<String>) -> ConfigError {
    ConfigError::OutOfRange {
        key: key.to_string(),
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

fn check_same_len(key: &str, a: usize, b: usize) -> Result<(), ConfigError> {
    if a == b {
        Ok(())
    } else {
        Err(range_err(
            key,
            format!("{b} entries"),
            format!("{a} entries"),
        ))
    }
}

const fn n(v: f64) -> Bound {
    Bound::Num(v)
}

/// Builds the `[ngc.*]` table: plain entries are copied, and `@speed_loop m` / `@encoder m`
/// expand to the entries of motor `m`'s speed loop and encoder (the fin and tail halves are
/// written once).
macro_rules! ngc_params {
    (@acc [$($done:expr,)*]) => { &[$($done,)*] };
    (@acc [$($done:expr,)*] @speed_loop $m:ident, $($rest:tt)*) => {
        ngc_params!(@acc [$($done,)*
            Param {
                key: concat!("speed_loops.", stringify!($m), ".hz_per_duty"),
                unit: "Hz",
                allowed: &[Allowed::Closed(n(0.1), n(1000.0))],
                meaning: concat!(stringify!($m), " speed loop: feed-forward, crank Hz per unit duty"),
                get: Get::Num(|c| c.speed_loops.$m.hz_per_duty),
            },
            Param {
                key: concat!("speed_loops.", stringify!($m), ".kp_duty_per_hz"),
                unit: "1/Hz",
                allowed: &[Allowed::Closed(n(0.0), n(100.0))],
                meaning: "proportional gain, duty per Hz",
                get: Get::Num(|c| c.speed_loops.$m.kp_duty_per_hz),
            },
            Param {
                key: concat!("speed_loops.", stringify!($m), ".ki_duty_per_hz_s"),
                unit: "1/(Hz s)",
                allowed: &[Allowed::Closed(n(0.0), n(1000.0))],
                meaning: "integral gain, duty per Hz s",
                get: Get::Num(|c| c.speed_loops.$m.ki_duty_per_hz_s),
            },
            Param {
                key: concat!("speed_loops.", stringify!($m), ".integral_limit_duty"),
                unit: "",
                allowed: &[Allowed::Closed(n(0.0), n(1.0))],
                meaning: "anti-windup clamp of the integral, duty",
                get: Get::Num(|c| c.speed_loops.$m.integral_limit_duty),
            },
            Param {
                key: concat!("speed_loops.", stringify!($m), ".setpoint_rate_hz_s"),
                unit: "Hz/s",
                allowed: &[Allowed::Closed(n(0.01), n(1e4))],
                meaning: "setpoint slew limit",
                get: Get::Num(|c| c.speed_loops.$m.setpoint_rate_hz_s),
            },
        ] $($rest)*)
    };
    (@acc [$($done:expr,)*] @encoder $m:ident, $($rest:tt)*) => {
        ngc_params!(@acc [$($done,)*
            Param {
                key: concat!("encoders.", stringify!($m), ".counts_per_rev"),
                unit: "",
                allowed: &[Allowed::Int(n(1.0), n(1_000_000.0))],
                meaning: concat!(stringify!($m), " encoder counts per motor revolution (before the gearbox)"),
                get: Get::Num(|c| f64::from(c.encoders.$m.counts_per_rev)),
            },
            Param {
                key: concat!("encoders.", stringify!($m), ".gear_ratio"),
                unit: "",
                allowed: &[Allowed::Closed(n(0.01), n(10_000.0))],
                meaning: "gearbox ratio, motor revs per crank rev",
                get: Get::Num(|c| c.encoders.$m.gear_ratio),
            },
            Param {
                key: concat!("encoders.", stringify!($m), ".counter_modulus"),
                unit: "",
                allowed: &[Allowed::Rule("0 (no wrap) or ≥ 4 crank revolutions of counts")],
                meaning: "counter wraps at this value",
                get: Get::Other,
            },
            Param {
                key: concat!("encoders.", stringify!($m), ".speed_filter_s"),
                unit: "s",
                allowed: &[Allowed::Closed(n(0.0), n(5.0))],
                meaning: "speed-estimate filter time",
                get: Get::Num(|c| c.encoders.$m.speed_filter_s),
            },
            Param {
                key: concat!("encoders.", stringify!($m), ".frozen_duty"),
                unit: "",
                allowed: &[Allowed::Closed(n(0.0), n(1.0))],
                meaning: "duty above which the encoder must move …",
                get: Get::Num(|c| c.encoders.$m.frozen_duty),
            },
            Param {
                key: concat!("encoders.", stringify!($m), ".frozen_s"),
                unit: "s",
                allowed: &[Allowed::Closed(n(0.01), n(60.0))],
                meaning: "… within this, else encoder-frozen fault",
                get: Get::Num(|c| c.encoders.$m.frozen_s),
            },
        ] $($rest)*)
    };
    (@acc [$($done:expr,)*] $next:expr, $($rest:tt)*) => {
        ngc_params!(@acc [$($done,)* $next,] $($rest)*)
    };
    [$($body:tt)*] => { ngc_params!(@acc [] $($body)*) };
}

/// Every key of `[ngc.*]` (keys relative to `ngc.`): unit, allowed values, meaning.
pub const PARAMS: &[Param<NgcConfig>] = ngc_params![
    Param {
        key: "rates.control_hz",
        unit: "Hz",
        allowed: &[Allowed::Closed(n(100.0), n(10_000.0))],
        meaning: "control and speed-loop rate",
        get: Get::Num(|c| c.rates.control_hz),
    },
    Param {
        key: "rates.imu_max_hz",
        unit: "Hz",
        allowed: &[Allowed::Closed(n(1.0), n(10_000.0))],
        meaning: "highest IMU rate expected (sizes a buffer)",
        get: Get::Num(|c| c.rates.imu_max_hz),
    },
    Param {
        key: "rates.max_step_s",
        unit: "s",
        allowed: &[Allowed::Closed(n(1e-4), n(1.0))],
        meaning: "longest `dt` integrated in one step (a stalled loop is clamped)",
        get: Get::Num(|c| c.rates.max_step_s),
    },
    Param {
        key: "navigation.imu_stale_s",
        unit: "s",
        allowed: &[Allowed::Closed(n(1e-3), n(10.0))],
        meaning: "no IMU sample for this long ⇒ IMU-stale fault",
        get: Get::Num(|c| c.navigation.imu_stale_s),
    },
    Param {
        key: "navigation.heading_filter",
        unit: "",
        allowed: &[Allowed::Rule("`kalman` or `fit`")],
        meaning: "`kalman` (ripple oscillator at the tail frequency, gyro-aided) or `fit` (least squares over one tail period)",
        get: Get::Other,
    },
    Param {
        key: "navigation.heading_noise_deg",
        unit: "deg",
        allowed: &[Allowed::Closed(n(1e-3), n(30.0))],
        meaning: "Kalman: heading measurement noise, 1σ",
        get: Get::Num(|c| c.navigation.heading_noise_deg),
    },
    Param {
        key: "navigation.gyro_noise_deg_s",
        unit: "deg/s",
        allowed: &[Allowed::Closed(n(1e-3), n(100.0))],
        meaning: "Kalman: gyro noise, 1σ",
        get: Get::Num(|c| c.navigation.gyro_noise_deg_s),
    },
    Param {
        key: "navigation.accel_psd",
        unit: "(rad/s²)² s",
        allowed: &[Allowed::Closed(n(1e-9), n(1e3))],
        meaning: "Kalman: yaw-acceleration process noise",
        get: Get::Num(|c| c.navigation.accel_psd),
    },
    Param {
        key: "navigation.ripple_psd",
        unit: "rad²/s",
        allowed: &[Allowed::Closed(n(1e-12), n(1.0))],
        meaning: "Kalman: tail-ripple process noise",
        get: Get::Num(|c| c.navigation.ripple_psd),
    },
    Param {
        key: "navigation.filter_min_window_s",
        unit: "s",
        allowed: &[Allowed::Closed(n(0.0), n(10.0))],
        meaning: "`fit` filter: shortest window",
        get: Get::Num(|c| c.navigation.filter_min_window_s),
    },
    Param {
        key: "navigation.filter_max_window_s",
        unit: "s",
        allowed: &[
            Allowed::Closed(n(1e-3), n(10.0)),
            Allowed::Closed(Bound::Key("navigation.filter_min_window_s"), n(10.0)),
        ],
        meaning: "`fit` filter: longest window (one tail period)",
        get: Get::Num(|c| c.navigation.filter_max_window_s),
    },
    Param {
        key: "navigation.speed_lag_s",
        unit: "s",
        allowed: &[Allowed::Closed(n(0.0), n(60.0))],
        meaning: "speed-estimate lag behind the tail frequency",
        get: Get::Num(|c| c.navigation.speed_lag_s),
    },
    Param {
        key: "navigation.cruise_map.tail_hz",
        unit: "Hz",
        allowed: &[Allowed::Increasing(n(0.0), n(50.0))],
        meaning: "cruise map: tail-beat frequency …",
        get: Get::List(|c| c.navigation.cruise_map.tail_hz.as_slice()),
    },
    Param {
        key: "navigation.cruise_map.speed_m_s",
        unit: "m/s",
        allowed: &[
            Allowed::Increasing(n(0.0), n(10.0)),
            Allowed::Rule("as many as `navigation.cruise_map.tail_hz`"),
        ],
        meaning: "… and the steady speed it gives (dead reckoning)",
        get: Get::List(|c| c.navigation.cruise_map.speed_m_s.as_slice()),
    },
    Param {
        key: "navigation.position_fix.initial_sigma_m",
        unit: "m",
        allowed: &[Allowed::Closed(n(1e-3), n(1000.0))],
        meaning: "position filter: 1σ of the start position per axis",
        get: Get::Num(|c| c.navigation.position_fix.initial_sigma_m),
    },
    Param {
        key: "navigation.position_fix.initial_speed_scale_sigma",
        unit: "",
        allowed: &[Allowed::Closed(n(0.0), n(0.5))],
        meaning: "position filter: 1σ of the speed scale (true / cruise-map speed) at start",
        get: Get::Num(|c| c.navigation.position_fix.initial_speed_scale_sigma),
    },
    Param {
        key: "navigation.position_fix.position_psd_m2_s",
        unit: "m²/s",
        allowed: &[Allowed::Closed(n(0.0), n(100.0))],
        meaning: "position filter: dead-reckoning random walk per axis (σ grows without fixes)",
        get: Get::Num(|c| c.navigation.position_fix.position_psd_m2_s),
    },
    Param {
        key: "navigation.position_fix.speed_scale_psd_1_s",
        unit: "1/s",
        allowed: &[Allowed::Closed(n(0.0), n(1.0))],
        meaning: "position filter: speed-scale random walk",
        get: Get::Num(|c| c.navigation.position_fix.speed_scale_psd_1_s),
    },
    Param {
        key: "navigation.position_fix.gate_chi2",
        unit: "",
        allowed: &[Allowed::Closed(n(1.0), n(1000.0))],
        meaning: "outlier gate: largest squared Mahalanobis distance (2 dof) of an accepted fix",
        get: Get::Num(|c| c.navigation.position_fix.gate_chi2),
    },
    Param {
        key: "navigation.position_fix.max_age_s",
        unit: "s",
        allowed: &[Allowed::Closed(n(0.0), n(60.0))],
        meaning: "a fix measured longer ago is stale and rejected",
        get: Get::Num(|c| c.navigation.position_fix.max_age_s),
    },
    Param {
        key: "navigation.position_fix.max_future_s",
        unit: "s",
        allowed: &[Allowed::Closed(n(0.0), n(1.0))],
        meaning: "a fix stamped later than now by more is rejected",
        get: Get::Num(|c| c.navigation.position_fix.max_future_s),
    },
    Param {
        key: "navigation.position_fix.min_sigma_m",
        unit: "m",
        allowed: &[Allowed::Closed(n(1e-3), n(100.0))],
        meaning: "a fix's σ is taken as at least this",
        get: Get::Num(|c| c.navigation.position_fix.min_sigma_m),
    },
    Param {
        key: "navigation.position_fix.reinit_after_outliers",
        unit: "fixes",
        allowed: &[Allowed::Closed(n(2.0), n(1000.0))],
        meaning: "consistent outliers in a row that put the position at the newest fix",
        get: Get::Num(|c| f64::from(c.navigation.position_fix.reinit_after_outliers)),
    },
    Param {
        key: "sideslip.speed_m_s",
        unit: "m/s",
        allowed: &[Allowed::Increasing(n(0.0), n(10.0))],
        meaning: "dead reckoning's sideslip: speed rows of gain_s",
        get: Get::List(|c| c.sideslip.speed_m_s.as_slice()),
    },
    Param {
        key: "sideslip.gain_s",
        unit: "s",
        allowed: &[Allowed::Closed(n(0.0), n(100.0))],
        meaning: "sway in a turn over surge times yaw rate, -v/(u r), per speed row",
        get: Get::List(|c| c.sideslip.gain_s.as_slice()),
    },
    Param {
        key: "sideslip.lag_m",
        unit: "m",
        allowed: &[Allowed::Closed(n(0.0), n(100.0))],
        meaning: "distance swum over which the sway decays by e",
        get: Get::Num(|c| c.sideslip.lag_m),
    },
    Param {
        key: "guidance.lookahead_m",
        unit: "m",
        allowed: &[Allowed::Closed(n(0.05), n(1000.0))],
        meaning: "line-of-sight lookahead distance",
        get: Get::Num(|c| c.guidance.lookahead_m),
    },
    Param {
        key: "guidance.acceptance_radius_m",
        unit: "m",
        allowed: &[Allowed::Closed(n(0.01), n(1000.0))],
        meaning: "waypoint acceptance radius",
        get: Get::Num(|c| c.guidance.acceptance_radius_m),
    },
    Param {
        key: "guidance.final_acceptance_radius_m",
        unit: "m",
        allowed: &[Allowed::Closed(
            n(0.01),
            Bound::Key("guidance.acceptance_radius_m"),
        )],
        meaning: "the last waypoint's acceptance radius (it also ends when passed)",
        get: Get::Num(|c| c.guidance.final_acceptance_radius_m),
    },
    Param {
        key: "guidance.turn_rate_fraction",
        unit: "",
        allowed: &[Allowed::Closed(n(0.05), n(1.0))],
        meaning: "fraction of the map's top turn rate a mission's turns plan (reference rate, wheel-over radius)",
        get: Get::Num(|c| c.guidance.turn_rate_fraction),
    },
    Param {
        key: "guidance.end_of_mission",
        unit: "",
        allowed: &[Allowed::Rule("`idle` or `hold_heading`")],
        meaning: "after the last waypoint: stop (mode idle) or keep the last leg's heading",
        get: Get::Other,
    },
    Param {
        key: "guidance.max_waypoints",
        unit: "",
        allowed: &[Allowed::Int(n(1.0), n(100_000.0))],
        meaning: "most waypoints a mission may have",
        get: Get::Num(|c| c.guidance.max_waypoints as f64),
    },
    Param {
        key: "guidance.max_abs_coord_m",
        unit: "m",
        allowed: &[Allowed::Closed(n(1.0), n(1e7))],
        meaning: "largest waypoint coordinate accepted",
        get: Get::Num(|c| c.guidance.max_abs_coord_m),
    },
    Param {
        key: "heading_control.engage_deg",
        unit: "deg",
        allowed: &[Allowed::Closed(n(0.1), n(90.0))],
        meaning: "heading error that engages the fin drive",
        get: Get::Num(|c| c.heading_control.engage_deg),
    },
    Param {
        key: "heading_control.release_deg",
        unit: "deg",
        allowed: &[Allowed::Closed(
            n(0.0),
            Bound::Key("heading_control.engage_deg"),
        )],
        meaning: "error below which it may release (hysteresis)",
        get: Get::Num(|c| c.heading_control.release_deg),
    },
    Param {
        key: "heading_control.release_rate_deg_s",
        unit: "deg/s",
        allowed: &[Allowed::Closed(n(0.0), n(90.0))],
        meaning: "… if the yaw rate is also below this",
        get: Get::Num(|c| c.heading_control.release_rate_deg_s),
    },
    Param {
        key: "heading_control.min_dwell_s",
        unit: "s",
        allowed: &[Allowed::Closed(n(0.0), n(60.0))],
        meaning: "least time between engage and release (no chatter)",
        get: Get::Num(|c| c.heading_control.min_dwell_s),
    },
    Param {
        key: "heading_control.trim_fraction",
        unit: "1",
        allowed: &[Allowed::Closed(n(0.0), n(10.0))],
        meaning: "one trim stroke for a standing error above this fraction of one parking stroke's turn (0: off)",
        get: Get::Num(|c| c.heading_control.trim_fraction),
    },
    Param {
        key: "heading_control.trim_wait_s",
        unit: "s",
        allowed: &[Allowed::Closed(n(0.0), n(600.0))],
        meaning: "… after this long since the last release or trim",
        get: Get::Num(|c| c.heading_control.trim_wait_s),
    },
    Param {
        key: "heading_control.rate_gain_hz_per_rad_s",
        unit: "Hz/(rad/s)",
        allowed: &[Allowed::Closed(n(0.0), n(1000.0))],
        meaning: "yaw-rate feedback gain, per manoeuvring-map speed row",
        get: Get::List(|c| c.heading_control.rate_gain_hz_per_rad_s.as_slice()),
    },
    Param {
        key: "heading_control.yaw_accel_max_rad_s2",
        unit: "rad/s²",
        allowed: &[Allowed::Closed(n(1e-3), n(100.0))],
        meaning: "yaw acceleration at full fin frequency (braking plan)",
        get: Get::Num(|c| c.heading_control.yaw_accel_max_rad_s2),
    },
    Param {
        key: "heading_control.brake_accel_fraction",
        unit: "",
        allowed: &[Allowed::Closed(n(0.05), n(3.0))],
        meaning: "multiple of it the braking plan counts on, per speed row",
        get: Get::List(|c| c.heading_control.brake_accel_fraction.as_slice()),
    },
    Param {
        key: "heading_control.brake_lead_s",
        unit: "s",
        allowed: &[Allowed::Closed(n(0.0), n(10.0))],
        meaning: "motor-reversal lead added to the braking point, per speed row",
        get: Get::List(|c| c.heading_control.brake_lead_s.as_slice()),
    },
    Param {
        key: "heading_control.turn_rate_fraction",
        unit: "",
        allowed: &[Allowed::Closed(n(0.05), n(1.0))],
        meaning: "fraction of the map's top turn rate to aim for",
        get: Get::Num(|c| c.heading_control.turn_rate_fraction),
    },
    Param {
        key: "heading_control.approach_time_s",
        unit: "s",
        allowed: &[Allowed::Closed(n(1e-3), n(60.0))],
        meaning: "time constant of the final approach, per speed row",
        get: Get::List(|c| c.heading_control.approach_time_s.as_slice()),
    },
    Param {
        key: "heading_control.manoeuvring_map.motor_hz",
        unit: "Hz",
        allowed: &[
            Allowed::Increasing(n(0.01), n(50.0)),
            Allowed::Rule("covering `fin_drive.min_hz`..=`fin_drive.max_hz`"),
        ],
        meaning: "manoeuvring map columns: fin motor frequency",
        get: Get::List(|c| c.heading_control.manoeuvring_map.motor_hz.as_slice()),
    },
    Param {
        key: "heading_control.manoeuvring_map.speed_m_s",
        unit: "m/s",
        allowed: &[Allowed::Increasing(n(0.0), n(10.0))],
        meaning: "rows: swimming speed",
        get: Get::List(|c| c.heading_control.manoeuvring_map.speed_m_s.as_slice()),
    },
    Param {
        key: "heading_control.manoeuvring_map.turn_rate_rad_s",
        unit: "rad/s",
        allowed: &[
            Allowed::Increasing(n(1e-6), n(20.0)),
            Allowed::Rule("one row per `speed_m_s`, one column per `motor_hz`"),
        ],
        meaning: "steady turn rate per row and column (feed-forward)",
        get: Get::Rows(|c| c.heading_control.manoeuvring_map.turn_rate_rad_s.as_slice()),
    },
    Param {
        key: "heading_control.manoeuvring_map.turn_speed_factor",
        unit: "",
        allowed: &[
            Allowed::Closed(n(0.01), n(1.0)),
            Allowed::Rule("one row per `speed_m_s`, one column per `motor_hz`"),
        ],
        meaning: "surge speed in that turn over the cruise speed (dead reckoning)",
        get: Get::Rows(|c| {
            c.heading_control
                .manoeuvring_map
                .turn_speed_factor
                .as_slice()
        }),
    },
    Param {
        key: "fin_drive.min_hz",
        unit: "Hz",
        allowed: &[Allowed::Closed(n(0.05), n(20.0))],
        meaning: "lowest fin motor frequency used (mechanism range)",
        get: Get::Num(|c| c.fin_drive.min_hz),
    },
    Param {
        key: "fin_drive.max_hz",
        unit: "Hz",
        allowed: &[Allowed::Closed(Bound::Key("fin_drive.min_hz"), n(20.0))],
        meaning: "highest fin motor frequency used",
        get: Get::Num(|c| c.fin_drive.max_hz),
    },
    Param {
        key: "fin_drive.park_crank_rad",
        unit: "rad",
        allowed: &[Allowed::Closed(n(0.0), n(TAU))],
        meaning: "crank angle where the fins rest feathered (encoder frame)",
        get: Get::Num(|c| c.fin_drive.park_crank_rad),
    },
    Param {
        key: "fin_drive.park_tolerance_rad",
        unit: "rad",
        allowed: &[Allowed::Closed(n(1e-3), n(1.0))],
        meaning: "parked when within this of it",
        get: Get::Num(|c| c.fin_drive.park_tolerance_rad),
    },
    Param {
        key: "fin_drive.park_max_hz",
        unit: "Hz",
        allowed: &[Allowed::Closed(n(0.01), Bound::Key("fin_drive.max_hz"))],
        meaning: "crank frequency while parking",
        get: Get::Num(|c| c.fin_drive.park_max_hz),
    },
    Param {
        key: "fin_drive.park_gain_hz_per_rad",
        unit: "Hz/rad",
        allowed: &[Allowed::Closed(n(0.01), n(100.0))],
        meaning: "parking approach gain",
        get: Get::Num(|c| c.fin_drive.park_gain_hz_per_rad),
    },
    Param {
        key: "tail.speed_m_s",
        unit: "m/s",
        allowed: &[Allowed::Increasing(n(0.0), n(10.0))],
        meaning: "speed setpoint …",
        get: Get::List(|c| c.tail.speed_m_s.as_slice()),
    },
    Param {
        key: "tail.tail_hz",
        unit: "Hz",
        allowed: &[
            Allowed::Increasing(n(0.0), Bound::Key("tail.max_hz")),
            Allowed::Rule("as many as `tail.speed_m_s`"),
        ],
        meaning: "… to tail-beat frequency",
        get: Get::List(|c| c.tail.tail_hz.as_slice()),
    },
    Param {
        key: "tail.max_hz",
        unit: "Hz",
        allowed: &[Allowed::Closed(n(0.1), n(50.0))],
        meaning: "highest tail-beat frequency commanded",
        get: Get::Num(|c| c.tail.max_hz),
    },
    @speed_loop fin,
    @speed_loop tail,
    @encoder fin,
    @encoder tail,
    Param {
        key: "failsafe.imu",
        unit: "",
        allowed: &[Allowed::Rule("`failsafe` or `warn`")],
        meaning: "reaction to IMU stale/invalid: `failsafe` (fins parked, tail stopped) or `warn`",
        get: Get::Other,
    },
    Param {
        key: "failsafe.encoder",
        unit: "",
        allowed: &[Allowed::Rule("`stop_motor` or `failsafe`")],
        meaning: "reaction to a frozen or unreadable encoder: stop that motor, or failsafe",
        get: Get::Other,
    },
    Param {
        key: "failsafe.link_down",
        unit: "",
        allowed: &[Allowed::Rule("`warn` or `failsafe`")],
        meaning: "reaction to the serial link down: `warn` (the link retries) or `failsafe`",
        get: Get::Other,
    },
    Param {
        key: "failsafe.battery_low_v",
        unit: "V",
        allowed: &[Allowed::Closed(n(0.0), n(100.0))],
        meaning: "battery-low threshold",
        get: Get::Num(|c| c.failsafe.battery_low_v),
    },
    Param {
        key: "failsafe.battery_hysteresis_v",
        unit: "V",
        allowed: &[Allowed::Closed(n(0.0), n(10.0))],
        meaning: "it clears this much above",
        get: Get::Num(|c| c.failsafe.battery_hysteresis_v),
    },
    Param {
        key: "failsafe.battery_low",
        unit: "",
        allowed: &[Allowed::Rule("`warn` or `failsafe`")],
        meaning: "reaction to a low battery",
        get: Get::Other,
    },
    Param {
        key: "failsafe.loop_overrun",
        unit: "",
        allowed: &[Allowed::Rule("`warn` or `failsafe`")],
        meaning: "reaction to a control step longer than rates.max_step_s",
        get: Get::Other,
    },
    Param {
        key: "failsafe.loop_overrun_hold_s",
        unit: "s",
        allowed: &[Allowed::Closed(n(0.0), n(60.0))],
        meaning: "how long a loop-overrun fault stays raised",
        get: Get::Num(|c| c.failsafe.loop_overrun_hold_s),
    },
    Param {
        key: "failsafe.driver_temperature_max_c",
        unit: "°C",
        allowed: &[Allowed::Closed(n(0.0), n(150.0))],
        meaning: "driver temperature read-back above which driver-over-temperature is raised",
        get: Get::Num(|c| c.failsafe.driver_temperature_max_c),
    },
    Param {
        key: "failsafe.driver_temperature_hysteresis_c",
        unit: "°C",
        allowed: &[Allowed::Closed(n(0.0), n(50.0))],
        meaning: "it clears this much below",
        get: Get::Num(|c| c.failsafe.driver_temperature_hysteresis_c),
    },
    Param {
        key: "failsafe.driver_over_temperature",
        unit: "",
        allowed: &[Allowed::Rule("`warn` or `failsafe`")],
        meaning: "reaction to driver over-temperature",
        get: Get::Other,
    },
];

impl NgcConfig {
    /// Check every value against [`PARAMS`], then the cross-field constraints.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(PARAMS, self).map_err(|v| ConfigError::OutOfRange {
            key: v.key,
            value: v.value,
            allowed: v.allowed,
        })?;

        let n = &self.navigation;
        check_same_len(
            "navigation.cruise_map.speed_m_s",
            n.cruise_map.tail_hz.len(),
            n.cruise_map.speed_m_s.len(),
        )?;

        check_same_len(
            "sideslip.gain_s",
            self.sideslip.speed_m_s.len(),
            self.sideslip.gain_s.len(),
        )?;

        let f = &self.fin_drive;
        let m = &self.heading_control.manoeuvring_map;
        if m.motor_hz[0] > f.min_hz || m.motor_hz[m.motor_hz.len() - 1] < f.max_hz {
            return Err(range_err(
                "heading_control.manoeuvring_map.motor_hz",
                format!("{:?}", m.motor_hz),
                format!("covering fin_drive [{}, {}] Hz", f.min_hz, f.max_hz),
            ));
        }
        let h = &self.heading_control;
        for (name, per_row) in [
            ("rate_gain_hz_per_rad_s", &h.rate_gain_hz_per_rad_s),
            ("brake_accel_fraction", &h.brake_accel_fraction),
            ("brake_lead_s", &h.brake_lead_s),
            ("approach_time_s", &h.approach_time_s),
        ] {
            check_same_len(
                &format!("heading_control.{name}"),
                m.speed_m_s.len(),
                per_row.len(),
            )?;
        }
        for (name, rows) in [
            ("turn_rate_rad_s", &m.turn_rate_rad_s),
            ("turn_speed_factor", &m.turn_speed_factor),
        ] {
            let key = format!("heading_control.manoeuvring_map.{name}");
            check_same_len(&key, m.speed_m_s.len(), rows.len())?;
            for (i, row) in rows.iter().enumerate() {
                check_same_len(&format!("{key}[{i}]"), m.motor_hz.len(), row.len())?;
            }
        }

        let t = &self.tail;
        check_same_len("tail.tail_hz", t.speed_m_s.len(), t.tail_hz.len())?;

        for (name, e) in [("fin", &self.encoders.fin), ("tail", &self.encoders.tail)] {
            let per_crank = f64::from(e.counts_per_rev) * e.gear_ratio;
            if e.counter_modulus < 0
                || (e.counter_modulus > 0 && (e.counter_modulus as f64) < 4.0 * per_crank)
            {
                return Err(range_err(
                    &format!("encoders.{name}.counter_modulus"),
                    e.counter_modulus,
                    format!(
                        "0 (no wrap) or >= 4 crank revolutions = {}",
                        4.0 * per_crank
                    ),
                ));
            }
        }
        Ok(())
    }
}
