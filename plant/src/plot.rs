//! PNG plot of a sweep: the CoM turning paths and the radius map (placeholder, filled below).

use std::path::Path;

use crate::sweep::CellResult;

/// Why a plot could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw plot {path}: {reason}")]
pub struct PlotError {
    pub path: String,
    pub reason: String,
}

/// Draw the sweep to `path` (PNG).
pub fn draw_sweep(path: &Path, cells: &[CellResult], body_length_m: f64) -> Result<(), PlotError> {
    let _ = (cells, body_length_m);
    Err(PlotError {
        path: path.display().to_string(),
        reason: "not implemented yet".into(),
    })
}
