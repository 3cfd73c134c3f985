//! PNG plot of a sweep (plotters, bitmap backend): left, the centre-of-mass turning paths of
//! every cell (world frame, in BL, all starting at the origin heading +x); right, the radius map
//! (turnabout radius in BL against swimming speed, one line per fin-motor frequency).
//! Text uses DejaVu Sans, embedded (plant/assets/, licence alongside).

use std::path::Path;

use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use crate::studies::sweep::CellResult;

static FONT_TTF: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Why a plot could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw plot {path}: {reason}")]
pub struct PlotError {
    pub path: String,
    pub reason: String,
}

/// Draw the sweep to `path` (PNG). Cells without a recorded path show only in the map.
pub fn draw_sweep(path: &Path, cells: &[CellResult], body_length_m: f64) -> Result<(), PlotError> {
    let fail = |reason: String| PlotError {
        path: path.display().to_string(),
        reason,
    };
    register_embedded_font().map_err(fail)?;
    draw(path, cells, body_length_m).map_err(|e| fail(e.to_string()))
}

/// Registers the embedded DejaVu Sans as plotters' "sans-serif" (registering twice is
/// harmless: the first registration wins).
pub fn register_embedded_font() -> Result<(), String> {
    register_font("sans-serif", FontStyle::Normal, FONT_TTF)
        .map_err(|_| "embedded font is invalid".to_string())
}

fn draw(path: &Path, cells: &[CellResult], bl: f64) -> Result<(), Box<dyn std::error::Error>> {
    let root = BitMapBackend::new(path, (1400, 640)).into_drawing_area();
    root.fill(&WHITE)?;
    let (left, right) = root.split_horizontally(700);
    let mut motors: Vec<f64> = cells.iter().map(|c| c.motor_hz).collect();
    motors.sort_by(f64::total_cmp);
    motors.dedup();
    let colour = |m: f64| {
        let i = motors.iter().position(|&x| x == m).unwrap_or(0);
        Palette99::pick(i).to_rgba()
    };

    // Turning paths.
    let mut lo = (f64::MAX, f64::MAX);
    let mut hi = (f64::MIN, f64::MIN);
    for c in cells {
        for p in &c.path_m {
            lo = (lo.0.min(p[0] / bl), lo.1.min(p[1] / bl));
            hi = (hi.0.max(p[0] / bl), hi.1.max(p[1] / bl));
        }
    }
    if lo.0 > hi.0 {
        lo = (-1.0, -1.0);
        hi = (1.0, 1.0);
    }
    let span = (hi.0 - lo.0).max(hi.1 - lo.1).max(1e-3);
    let (cx, cy) = (0.5 * (lo.0 + hi.0), 0.5 * (lo.1 + hi.1));
    let mut chart = ChartBuilder::on(&left)
        .caption("CoM turning paths (fin motor forward)", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(
            (cx - 0.55 * span)..(cx + 0.55 * span),
            (cy - 0.55 * span)..(cy + 0.55 * span),
        )?;
    chart
        .configure_mesh()
        .x_desc("x (BL)")
        .y_desc("y (BL)")
        .label_style(("sans-serif", 14))
        .draw()?;
    for c in cells {
        if c.path_m.is_empty() {
            continue;
        }
        let col = colour(c.motor_hz);
        chart.draw_series(LineSeries::new(
            c.path_m.iter().map(|p| (p[0] / bl, p[1] / bl)),
            col.stroke_width(1),
        ))?;
    }

    // Radius map.
    let max_r = cells.iter().filter_map(|c| c.radius_bl).fold(1.0, f64::max);
    let max_v = cells.iter().map(|c| c.speed_bl_s).fold(0.1, f64::max);
    let mut chart = ChartBuilder::on(&right)
        .caption("Turnabout radius (cf. paper Table 3)", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..(1.1 * max_v), 0.0..(1.1 * max_r))?;
    chart
        .configure_mesh()
        .x_desc("swimming speed (BL/s)")
        .y_desc("radius (BL)")
        .label_style(("sans-serif", 14))
        .draw()?;
    for &m in &motors {
        let col = colour(m);
        let mut pts: Vec<(f64, f64)> = cells
            .iter()
            .filter(|c| c.motor_hz == m)
            .filter_map(|c| c.radius_bl.map(|r| (c.speed_bl_s, r)))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart
            .draw_series(LineSeries::new(pts.clone(), col.stroke_width(2)))?
            .label(format!("{m} Hz"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
        chart.draw_series(pts.into_iter().map(|p| Circle::new(p, 4, col.filled())))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font(("sans-serif", 16))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
