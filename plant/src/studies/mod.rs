//! Studies run on the plant: the paper's manoeuvring map, the controller's calibration, and
//! closed-loop heading steps and missions in lockstep, with their plots.
//!
//! - [`sweep`], [`sweep_plot`]: the Table 3 grid of turnabout radii; [`sweep_report`]: what
//!   the readings of the print and the calibrated scalar do to it.
//! - [`calibration`]: the controller's maps measured on the plant.
//! - [`mission_run`], [`step_response`]: missions and heading steps in lockstep, with reports.
//! - [`trace`], [`mission_plot`]: a run's time series and its plot.

pub mod calibration;
pub mod mission_plot;
pub mod mission_run;
pub mod step_response;
pub mod sweep;
pub mod sweep_plot;
pub mod sweep_report;
pub mod trace;
