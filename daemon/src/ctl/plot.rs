//! `scomberctl plot`: a PNG overview of a recording — the path (y against x), heading against
//! its setpoint, fin activity (engaged × direction) and the motor frequencies, against time.
//! Labels use the first system TrueType font found; without one the panels are drawn unlabelled.

use std::path::Path;

use plotters::prelude::*;
use serde_json::Value;

use super::record::{RecordError, STATE_TOPIC, read_topic};

const FONT_PATHS: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];

#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error(transparent)]
    Recording(#[from] RecordError),
    #[error("{path} has no states to plot")]
    Empty { path: String },
    #[error("cannot draw {path}: {detail}")]
    Draw { path: String, detail: String },
}

/// The series of one recording, `t_s` from its first state.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct PlotData {
    pub path_m: Vec<(f64, f64)>,
    pub heading_deg: Vec<(f64, f64)>,
    pub heading_setpoint_deg: Vec<(f64, f64)>,
    /// +1 fin engaged to port, −1 to starboard, 0 parked.
    pub fin_activity: Vec<(f64, f64)>,
    pub fin_hz_commanded: Vec<(f64, f64)>,
    pub fin_hz_measured: Vec<(f64, f64)>,
    pub tail_hz_commanded: Vec<(f64, f64)>,
    pub tail_hz_measured: Vec<(f64, f64)>,
}

fn num(v: &Value, path: &[&str]) -> Option<f64> {
    path.iter().try_fold(v, |v, k| v.get(k))?.as_f64()
}

/// Extracts the series from state messages (unknown values leave gaps, never fail).
pub fn plot_data(states: &[Value]) -> PlotData {
    let mut d = PlotData::default();
    let t0 = states
        .first()
        .and_then(|s| num(s, &["stamp_ns"]))
        .unwrap_or(0.0);
    for s in states {
        let Some(t) = num(s, &["stamp_ns"]).map(|ns| (ns - t0) * 1e-9) else {
            continue;
        };
        let push = |series: &mut Vec<(f64, f64)>, v: Option<f64>| {
            if let Some(v) = v.filter(|v| v.is_finite()) {
                series.push((t, v));
            }
        };
        if let (Some(x), Some(y)) = (num(s, &["x_m"]), num(s, &["y_m"])) {
            d.path_m.push((x, y));
        }
        push(&mut d.heading_deg, num(s, &["heading_deg"]));
        push(
            &mut d.heading_setpoint_deg,
            num(s, &["heading_setpoint_deg"]),
        );
        let engaged = s["fin"]["engaged"].as_bool().unwrap_or(false);
        let dir = match s["fin"]["direction"].as_str() {
            Some("port") => 1.0,
            Some("starboard") => -1.0,
            _ => 0.0,
        };
        push(&mut d.fin_activity, Some(if engaged { dir } else { 0.0 }));
        push(
            &mut d.fin_hz_commanded,
            num(s, &["fin", "motor_hz_commanded"]),
        );
        push(
            &mut d.fin_hz_measured,
            num(s, &["fin", "motor_hz_measured"]),
        );
        push(&mut d.tail_hz_commanded, num(s, &["tail", "hz_commanded"]));
        push(&mut d.tail_hz_measured, num(s, &["tail", "hz_measured"]));
    }
    d
}

fn range(series: &[&[(f64, f64)]], pick: fn(&(f64, f64)) -> f64) -> std::ops::Range<f64> {
    let (lo, hi) = series
        .iter()
        .flat_map(|s| s.iter().map(pick))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * 0.05).max(0.5);
    (lo - pad)..(hi + pad)
}

fn register_font() -> bool {
    for path in FONT_PATHS {
        if let Ok(bytes) = std::fs::read(path) {
            // plotters keeps the font for the process's lifetime.
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                return true;
            }
        }
    }
    false
}

type Panel<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

fn panel(
    area: &Panel<'_>,
    labels: bool,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    lines: &[(&[(f64, f64)], RGBColor)],
) -> Result<(), String> {
    let all: Vec<&[(f64, f64)]> = lines.iter().map(|(s, _)| *s).collect();
    let xr = range(&all, |p| p.0);
    let yr = range(&all, |p| p.1);
    let mut builder = ChartBuilder::on(area);
    builder.margin(12);
    if labels {
        builder
            .caption(title, ("sans-serif", 20))
            .x_label_area_size(35)
            .y_label_area_size(50);
    }
    let mut chart = builder
        .build_cartesian_2d(xr, yr)
        .map_err(|e| e.to_string())?;
    if labels {
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    for (series, color) in lines {
        chart
            .draw_series(LineSeries::new(series.iter().copied(), color))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Draws the overview of `recording` into `out` (PNG, 1400 × 1000 px).
pub fn plot(recording: &Path, out: &Path) -> Result<(), PlotError> {
    let states = read_topic(recording, STATE_TOPIC)?;
    if states.is_empty() {
        return Err(PlotError::Empty {
            path: recording.display().to_string(),
        });
    }
    let d = plot_data(&states);
    let labels = register_font();
    let draw_err = |detail: String| PlotError::Draw {
        path: out.display().to_string(),
        detail,
    };
    let root = BitMapBackend::new(out, (1400, 1000)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_err(e.to_string()))?;
    let areas = root.split_evenly((2, 2));
    let grey = RGBColor(120, 120, 120);
    panel(
        &areas[0],
        labels,
        "path",
        "x [m]",
        "y [m]",
        &[(&d.path_m, BLUE)],
    )
    .map_err(draw_err)?;
    panel(
        &areas[1],
        labels,
        "heading (blue) and setpoint (grey)",
        "t [s]",
        "heading [deg]",
        &[(&d.heading_setpoint_deg, grey), (&d.heading_deg, BLUE)],
    )
    .map_err(draw_err)?;
    panel(
        &areas[2],
        labels,
        "fin activity (+1 port, -1 starboard, 0 parked)",
        "t [s]",
        "fin",
        &[(&d.fin_activity, RED)],
    )
    .map_err(draw_err)?;
    panel(
        &areas[3],
        labels,
        "motor frequencies: fin cmd/meas (red), tail cmd/meas (blue)",
        "t [s]",
        "f [Hz]",
        &[
            (&d.fin_hz_commanded, RGBColor(255, 150, 150)),
            (&d.fin_hz_measured, RED),
            (&d.tail_hz_commanded, RGBColor(150, 150, 255)),
            (&d.tail_hz_measured, BLUE),
        ],
    )
    .map_err(draw_err)?;
    root.present().map_err(|e| draw_err(e.to_string()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn series_skip_unknowns_and_encode_fin_activity() {
        let states = vec![
            json!({"stamp_ns": 1_000_000_000u64, "x_m": 0.0, "y_m": 0.0, "heading_deg": 10.0,
                   "heading_setpoint_deg": null,
                   "fin": {"engaged": true, "direction": "starboard", "motor_hz_commanded": 2.0,
                           "motor_hz_measured": null},
                   "tail": {"hz_commanded": 1.0, "hz_measured": 0.9}}),
            json!({"stamp_ns": 1_500_000_000u64, "x_m": null, "y_m": 1.0, "heading_deg": 12.0,
                   "heading_setpoint_deg": 20.0,
                   "fin": {"engaged": false, "direction": "parked", "motor_hz_commanded": 0.0,
                           "motor_hz_measured": 0.1},
                   "tail": {"hz_commanded": 1.0, "hz_measured": 1.0}}),
        ];
        let d = plot_data(&states);
        assert_eq!(d.path_m, vec![(0.0, 0.0)]);
        assert_eq!(d.heading_deg, vec![(0.0, 10.0), (0.5, 12.0)]);
        assert_eq!(d.heading_setpoint_deg, vec![(0.5, 20.0)]);
        assert_eq!(d.fin_activity, vec![(0.0, -1.0), (0.5, 0.0)]);
        assert_eq!(d.fin_hz_measured, vec![(0.5, 0.1)]);
    }
}
