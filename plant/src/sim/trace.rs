//! A time series of one simulated run, for the report's metrics and the plot.

/// One control period's truth and telemetry.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TraceSample {
    pub time_s: f64,
    /// True centre of mass, world frame, m.
    pub x_m: f64,
    pub y_m: f64,
    /// True forebody heading, rad (unwrapped).
    pub heading_rad: f64,
    /// The core's heading setpoint, rad (NaN outside heading-controlled modes).
    pub heading_setpoint_rad: f64,
    pub fin_engaged: bool,
    /// Measured fin crank frequency, signed, Hz.
    pub fin_hz: f64,
    /// Measured tail-beat frequency, Hz.
    pub tail_hz: f64,
}

/// The recorded run.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    pub samples: Vec<TraceSample>,
    /// Waypoints of the mission, if any (for the plot).
    pub waypoints: Vec<(f64, f64)>,
}
