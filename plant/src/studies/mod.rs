//! Studies run on the plant: the paper's manoeuvring map, the controller's calibration, and
//! closed-loop heading steps and missions in lockstep, with their plots.
//!
//! - [`sweep`], [`sweep_plot`]: the Table 3 grid of turnabout radii; [`sweep_report`]: what
//!   the readings of the print and the calibrated scalar do to it.
//! - [`calibration`]: the controller's maps measured on the plant; [`ngc_maps`] writes them
//!   into `configs/ngc.toml` ([`toml_patch`] keeps the file's comments).
//! - [`mission_run`], [`step_response`]: missions and heading steps in lockstep, with reports.
//! - [`trace`], [`mission_plot`]: a run's time series and its plot.
//! - [`progress`]: a progress bar on a terminal for the long ones.
//! - [`campaign_spec`], [`campaign_run`], [`campaign_summary`]: a study over many seeds and
//!   perturbed vehicles and controllers, on all cores or in shards, and its summary.

pub mod calibration;
pub mod campaign_run;
pub mod campaign_spec;
pub mod campaign_summary;
pub mod mission_plot;
pub mod mission_run;
pub mod ngc_maps;
pub mod progress;
pub mod step_response;
pub mod sweep;
pub mod sweep_plot;
pub mod sweep_report;
pub mod toml_patch;
pub mod trace;
