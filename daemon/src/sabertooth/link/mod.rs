//! The host's link to the Sabertooth 2x32.
//!
//! - [`config`]: [`LinkConfig`], TOML keys, validation.
//! - [`budget`]: whether the baud rate carries the worst-case traffic.
//! - [`core`]: the sans-IO state machine (what to send when; no clock, no port).
//! - [`pacing`]: the host writes no faster than the line carries.
//! - [`shell`]: [`LinkHandle`], the imperative shell that owns the serial port on a dedicated
//!   thread, reports [`LinkStatus`] and reconnects with backoff.
//! - [`supervisor`]: what "up" means, the reconnect backoff and the no-reply diagnosis.

pub mod budget;
pub mod config;
pub mod core;
pub mod pacing;
pub mod shell;
pub mod supervisor;

#[cfg(test)]
mod core_tests;

use thiserror::Error;

pub use self::config::{ConfigError, LinkConfig, Protocol};
pub use self::core::{DutyError, LinkCore, LinkEvent, MotorDuties, Telemetry};
pub use self::shell::{DutySender, LinkHandle};

use crate::vocabulary::LinkState;

/// What the link reports to the daemon (published on a `tokio::sync::watch` channel).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LinkStatus {
    pub state: LinkState,
    /// Battery voltage read back, V (packet protocols only; `None` when down or legacy).
    pub battery_v: Option<f64>,
    /// Motor current per channel, A.
    pub current_a: [Option<f64>; 2],
    /// Driver temperature per channel, degrees C.
    pub temperature_c: [Option<f64>; 2],
    /// Frames written to the port.
    pub frames_sent: u64,
    /// Successful re-opens after the first connection.
    pub reconnects: u64,
    /// Gets that went unanswered for `reply_timeout_ms`.
    pub reply_timeouts: u64,
    /// Received frames that failed their checks.
    pub decode_errors: u64,
    /// Duties refused (NaN/infinite, stop sent) or clamped (out of range).
    pub duty_errors: u64,
    /// The last error, human readable.
    pub last_error: Option<String>,
}

/// Errors of the link.
#[derive(Debug, Error)]
pub enum LinkError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("link config: {0}")]
    Toml(String),
    #[error("could not start the link thread: {0}")]
    Thread(std::io::Error),
    #[error("stop could not be written at shutdown: {0}")]
    StopNotWritten(String),
    #[error("the link thread ended unexpectedly")]
    ThreadGone,
}
