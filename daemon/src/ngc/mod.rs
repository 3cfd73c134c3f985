//! Navigation, guidance and control core: plain structs stepped with
//! measurements and `dt`; no clocks, no I/O.
//!
//! - [`config`]: typed, validated configuration ([`NgcConfig`]); [`config_validate`]: its
//!   parameter table ([`config_validate::PARAMS`]: key, unit, range, meaning) and checks.
//! - [`navigation`]: heading filter tuned to the tail-beat frequency ([`heading_kf`]: Kalman
//!   filter with a ripple oscillator), IMU checks, speed estimate, dead reckoning
//!   ([`sideslip`]: the sway a turn adds to it);
//!   [`imu_plausibility`]: yaw-rate limit from the map, heading against the gyro, the feed;
//!   [`position_fix`]: the position filter, dead reckoning corrected by position fixes.
//! - [`guidance`]: line-of-sight waypoint following, turning onto the next leg early;
//!   [`mission`]: waypoint lists; [`reference`](mod@reference): the shaped heading reference a mission's
//!   setpoint follows.
//! - [`heading_control`]: heading error and yaw rate -> signed fin frequency (map
//!   feed-forward, rate feedback, braking curve).
//! - [`fin_scheduler`]: engage/release with hysteresis and dwell; parking feathered.
//! - [`tail`]: speed -> tail-beat frequency.
//! - [`speed_loop`]: PI motor speed loops with anti-windup; [`encoder`]: counts -> angle/speed.
//! - [`failsafe`]: faults and their configured reactions.
//! - [`core`]: [`Core`], the whole pipeline; [`interface`]: its [`Command`]s, inputs,
//!   outputs and [`Telemetry`].
//!
//! The closed-loop tests of the core run on the plant's lockstep (`tests/ngc_lockstep.rs` of
//! the root package), which drives scomberd's own control loop and link.
//!
//! Conventions: world x, y in metres; heading counter-clockwise from +x (z up), rad; yaw rate
//! positive counter-clockwise; fin motor forward (positive duty) = [`FinDirection::Port`] =
//! positive yaw moment.
//!
//! [`FinDirection::Port`]: crate::vocabulary::FinDirection::Port

pub mod config;
pub mod config_validate;
pub mod core;
pub mod encoder;
pub mod failsafe;
pub mod fin_scheduler;
pub mod guidance;
pub mod heading_control;
pub mod heading_kf;
pub mod imu_plausibility;
pub mod interface;
pub mod mission;
pub mod navigation;
pub mod position_fix;
pub mod reference;
pub mod sideslip;
pub mod speed_loop;
pub mod table;
pub mod tail;

pub use self::config::{ConfigError, NgcConfig};
pub use self::core::{BODY_LENGTH_M, Command, Core, CoreInput, CoreOutput, Rejection, Telemetry};
pub use self::encoder::EncoderReading;
pub use self::mission::Waypoint;
pub use self::navigation::ImuMeasurement;
pub use self::position_fix::PositionFixMeasurement;
