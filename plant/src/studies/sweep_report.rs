//! What the readings of the print and the calibrated scalar do to the map: the calibration cell
//! under each alternative reading, and `d ln R / d ln k` of the calibrated scalar at the
//! calibration cell and at the cell with the largest V/f.

use crate::physics::params::VehicleParams;
use crate::studies::calibration::{CALIBRATION_CELL, CalibratedScalar};
use crate::studies::sweep::{CellResult, SweepSettings, run_cell};

/// The paper grid's cell with the largest V/f: 0.5 Hz, 1 BL/s.
pub const LARGEST_V_OVER_F_CELL: (f64, f64) = (0.5, 1.0);

/// Radius (BL) of one cell, or the reason it has none.
pub fn cell_radius_bl(
    params: &VehicleParams,
    cell: (f64, f64),
    settings: &SweepSettings,
) -> Result<f64, String> {
    let c: CellResult = run_cell(params, cell.0, cell.1, settings).map_err(|e| e.to_string())?;
    c.radius_bl.ok_or(c.note)
}

/// `d ln R / d ln k` at `cell` by a difference of ±`step` (fraction) in k: central, or
/// one-sided where k ± step leaves the scalar's allowed range.
pub fn sensitivity(
    params: &VehicleParams,
    scalar: &CalibratedScalar,
    cell: (f64, f64),
    step: f64,
    settings: &SweepSettings,
) -> Result<f64, String> {
    let k = (scalar.get)(params);
    let with = |factor: f64| {
        let mut p = params.clone();
        (scalar.set)(&mut p, k * factor);
        p.validate().ok().map(|_| p)
    };
    let (lo_f, hi_f) = (
        if with(1.0 - step).is_some() {
            1.0 - step
        } else {
            1.0
        },
        if with(1.0 + step).is_some() {
            1.0 + step
        } else {
            1.0
        },
    );
    if lo_f == hi_f {
        return Err(format!("{} cannot move within its range", scalar.key));
    }
    let at = |factor: f64| match with(factor) {
        Some(p) => cell_radius_bl(&p, cell, settings),
        None => Err(format!("{} x {factor} is out of range", scalar.key)),
    };
    let (lo, hi) = (at(lo_f)?, at(hi_f)?);
    Ok((hi.ln() - lo.ln()) / (hi_f.ln() - lo_f.ln()))
}

/// The report printed by `scomber-plant sweep --readings`.
pub fn readings_report(params: &VehicleParams, settings: &SweepSettings) -> String {
    let settings = SweepSettings {
        record_path: false,
        ..*settings
    };
    let mut out = String::new();
    let show = |r: Result<f64, String>| match r {
        Ok(r) => format!(
            "{r:.3} BL ({:+.1}% vs the paper's 3.15)",
            100.0 * (r / 3.15 - 1.0)
        ),
        Err(e) => format!("no radius: {e}"),
    };
    let base = cell_radius_bl(params, CALIBRATION_CELL, &settings);
    out.push_str(&format!(
        "readings: calibration cell ({} Hz, {} BL/s), {:?} profile as configured: {}\n",
        CALIBRATION_CELL.0,
        CALIBRATION_CELL.1,
        params.model.profile,
        show(base.clone())
    ));
    for alt in params.model.alternatives() {
        let mut p = params.clone();
        p.model = alt.params.clone();
        let r = cell_radius_bl(&p, CALIBRATION_CELL, &settings);
        out.push_str(&format!(
            "readings:   {} = \"{}\": {}\n",
            alt.key,
            alt.value,
            show(r)
        ));
    }
    let scalar = CalibratedScalar::shipped();
    for cell in [CALIBRATION_CELL, LARGEST_V_OVER_F_CELL] {
        let line = match sensitivity(params, &scalar, cell, 0.05, &settings) {
            Ok(s) => format!("{s:.3}"),
            Err(e) => format!("not measurable ({e})"),
        };
        out.push_str(&format!(
            "sensitivity: d ln R / d ln {} at ({} Hz, {} BL/s) = {line} ({} = {})\n",
            scalar.key,
            cell.0,
            cell.1,
            scalar.key,
            (scalar.get)(params)
        ));
    }
    out
}
