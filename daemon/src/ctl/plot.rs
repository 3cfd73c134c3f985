//! `scomberctl plot`: a PNG overview of a recording — the path (y against x, equal scales,
//! start, end and where each waypoint was reached marked) on the left; heading against its
//! setpoint (unwrapped), fin activity, and the motor frequencies commanded against measured, on
//! a shared time axis on the right, with mode changes and faults marked. A series is drawn in
//! runs: no line across a gap (a value unknown, or no state for [`GAP_S`]). Legends sit in a
//! strip above each panel, never over the data.
//! Labels use the first system TrueType font found; without one the panels are drawn unlabelled.

use std::path::Path;

use plotters::prelude::*;
use serde_json::Value;

use super::record::{EVENTS_TOPIC, RecordError, STATE_TOPIC, read_topic};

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

/// A time without any state after which a series is broken, s (states come at ~50 Hz).
pub const GAP_S: f64 = 1.0;

/// Points of one series, in runs drawn without lines between them.
pub type Runs = Vec<Vec<(f64, f64)>>;

/// What an event marker on the time axes stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarkKind {
    Mode,
    FaultRaised,
    FaultCleared,
    Waypoint,
    Link,
}

/// An event on the time axes, `t_s` from the first state.
#[derive(Debug, Clone, PartialEq)]
pub struct Mark {
    pub t_s: f64,
    pub kind: MarkKind,
    pub label: String,
}

/// The series of one recording, `t_s` from its first state.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct PlotData {
    pub path_m: Runs,
    /// Heading, unwrapped (continuous across ±180°), deg.
    pub heading_deg: Runs,
    /// The setpoint on the heading's branch (within ±180° of it), deg.
    pub heading_setpoint_deg: Runs,
    /// +1 fin engaged to port, −1 to starboard, 0 parked.
    pub fin_activity: Runs,
    pub fin_hz_commanded: Runs,
    pub fin_hz_measured: Runs,
    pub tail_hz_commanded: Runs,
    pub tail_hz_measured: Runs,
    pub marks: Vec<Mark>,
    /// Where each waypoint was reached (dead-reckoned position then) and its 1-based number.
    pub waypoints_reached: Vec<((f64, f64), u64)>,
}

fn num(v: &Value, path: &[&str]) -> Option<f64> {
    path.iter().try_fold(v, |v, k| v.get(k))?.as_f64()
}

/// `a - b` wrapped to (-180, 180], deg.
fn wrap_deg(d: f64) -> f64 {
    let w = d.rem_euclid(360.0);
    if w > 180.0 { w - 360.0 } else { w }
}

/// Appends `(t, v)` to the last run, or starts a run after a gap; a missing `v` ends the run.
fn push(runs: &mut Runs, gap: bool, t: f64, v: Option<f64>) {
    match v.filter(|v| v.is_finite()) {
        Some(v) => match runs.last_mut() {
            Some(run) if !gap && !run.is_empty() => run.push((t, v)),
            Some(run) if run.is_empty() => run.push((t, v)),
            _ => runs.push(vec![(t, v)]),
        },
        None => {
            if runs.last().is_some_and(|r| !r.is_empty()) {
                runs.push(Vec::new());
            }
        }
    }
}

fn tidy(runs: &mut Runs) {
    runs.retain(|r| !r.is_empty());
}

/// Extracts the series from state messages (unknown values leave gaps, never fail).
pub fn plot_data(states: &[Value]) -> PlotData {
    let mut d = PlotData::default();
    let t0 = states
        .first()
        .and_then(|s| num(s, &["stamp_ns"]))
        .unwrap_or(0.0);
    let mut last_t: Option<f64> = None;
    // The unwrapped heading: the previous unwrapped value and the previous raw one (kept across
    // gaps, so runs after a gap stay on the same branch).
    let mut unwrap: Option<(f64, f64)> = None;
    for s in states {
        let Some(t) = num(s, &["stamp_ns"]).map(|ns| (ns - t0) * 1e-9) else {
            continue;
        };
        let gap = last_t.is_some_and(|l| t - l > GAP_S);
        last_t = Some(t);
        let path = match (num(s, &["x_m"]), num(s, &["y_m"])) {
            (Some(x), Some(y)) => Some((x, y)),
            _ => None,
        };
        match path {
            Some(p) => push_point(&mut d.path_m, gap, p),
            None => push(&mut d.path_m, gap, 0.0, None),
        }
        let heading = num(s, &["heading_deg"]).filter(|h| h.is_finite());
        let heading_u = heading.map(|h| {
            let u = match unwrap {
                Some((prev_u, prev_raw)) => prev_u + wrap_deg(h - prev_raw),
                None => h,
            };
            unwrap = Some((u, h));
            u
        });
        push(&mut d.heading_deg, gap, t, heading_u);
        let setpoint = num(s, &["heading_setpoint_deg"]).map(|sp| match (heading_u, heading) {
            (Some(u), Some(h)) => u + wrap_deg(sp - h),
            _ => sp,
        });
        push(&mut d.heading_setpoint_deg, gap, t, setpoint);
        let engaged = s["fin"]["engaged"].as_bool().unwrap_or(false);
        let dir = match s["fin"]["direction"].as_str() {
            Some("port") => 1.0,
            Some("starboard") => -1.0,
            _ => 0.0,
        };
        push(
            &mut d.fin_activity,
            gap,
            t,
            Some(if engaged { dir } else { 0.0 }),
        );
        push(
            &mut d.fin_hz_commanded,
            gap,
            t,
            num(s, &["fin", "motor_hz_commanded"]),
        );
        push(
            &mut d.fin_hz_measured,
            gap,
            t,
            num(s, &["fin", "motor_hz_measured"]),
        );
        push(
            &mut d.tail_hz_commanded,
            gap,
            t,
            num(s, &["tail", "hz_commanded"]),
        );
        push(
            &mut d.tail_hz_measured,
            gap,
            t,
            num(s, &["tail", "hz_measured"]),
        );
    }
    for runs in [
        &mut d.path_m,
        &mut d.heading_deg,
        &mut d.heading_setpoint_deg,
        &mut d.fin_activity,
        &mut d.fin_hz_commanded,
        &mut d.fin_hz_measured,
        &mut d.tail_hz_commanded,
        &mut d.tail_hz_measured,
    ] {
        tidy(runs);
    }
    d
}

fn push_point(runs: &mut Runs, gap: bool, p: (f64, f64)) {
    match runs.last_mut() {
        Some(run) if !gap => run.push(p),
        _ => runs.push(vec![p]),
    }
}

/// Adds the event marks (and where waypoints were reached) from event messages; events before
/// the first state (a late monitor's history) are left out.
pub fn add_events(d: &mut PlotData, states: &[Value], events: &[Value]) {
    let Some(t0) = states.first().and_then(|s| num(s, &["stamp_ns"])) else {
        return;
    };
    let t_end = states
        .last()
        .and_then(|s| num(s, &["stamp_ns"]))
        .map_or(0.0, |ns| (ns - t0) * 1e-9);
    for e in events {
        let Some(t) = num(e, &["stamp_ns"]).map(|ns| (ns - t0) * 1e-9) else {
            continue;
        };
        if !(0.0..=t_end).contains(&t) {
            continue;
        }
        let text = |k: &str| e[k].as_str().unwrap_or("?").to_string();
        let (kind, label) = match e["kind"].as_str() {
            Some("mode-changed") => (MarkKind::Mode, text("new")),
            Some("fault-raised") => (MarkKind::FaultRaised, format!("+{}", text("fault"))),
            Some("fault-cleared") => (MarkKind::FaultCleared, format!("-{}", text("fault"))),
            Some("link-state-changed") => (MarkKind::Link, format!("link {}", text("new"))),
            Some("waypoint-reached") => {
                let n = e["old_value"].as_u64().unwrap_or(0) + 1;
                if let Some(p) = position_at(states, t0, t) {
                    d.waypoints_reached.push((p, n));
                }
                (MarkKind::Waypoint, format!("wp {n}"))
            }
            Some("mission-complete") => (MarkKind::Waypoint, "mission done".to_string()),
            _ => continue,
        };
        d.marks.push(Mark {
            t_s: t,
            kind,
            label,
        });
    }
}

/// The dead-reckoned position of the last state at or before `t_s`.
fn position_at(states: &[Value], t0: f64, t_s: f64) -> Option<(f64, f64)> {
    states
        .iter()
        .take_while(|s| num(s, &["stamp_ns"]).is_some_and(|ns| (ns - t0) * 1e-9 <= t_s + 1e-9))
        .filter_map(|s| Some((num(s, &["x_m"])?, num(s, &["y_m"])?)))
        .last()
}

fn range(series: &[&Runs], pick: fn(&(f64, f64)) -> f64) -> std::ops::Range<f64> {
    let (lo, hi) = series
        .iter()
        .flat_map(|r| r.iter().flatten().map(pick))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * 0.05).max(0.5);
    (lo - pad)..(hi + pad)
}

/// `x` and `y` ranges widened (about their centres) so one metre is as long on both axes of a
/// `w_px` × `h_px` plotting area.
pub fn equal_scale(
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    w_px: f64,
    h_px: f64,
) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let m_per_px = ((x.end - x.start) / w_px).max((y.end - y.start) / h_px);
    let widen = |r: std::ops::Range<f64>, px: f64| {
        let c = 0.5 * (r.start + r.end);
        let half = 0.5 * m_per_px * px;
        (c - half)..(c + half)
    };
    (widen(x, w_px), widen(y, h_px))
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

/// A panel of a PNG being drawn.
pub type Panel<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// Draws `entries` (colour, name) as line swatches and text in a strip, left to right.
pub fn legend_strip(
    area: &Panel<'_>,
    labels: bool,
    entries: &[(RGBColor, &str)],
) -> Result<(), String> {
    if !labels {
        return Ok(());
    }
    let mut x = 70;
    for (color, name) in entries {
        area.draw(&PathElement::new(
            [(x, 12), (x + 24, 12)],
            color.stroke_width(3),
        ))
        .map_err(|e| e.to_string())?;
        area.draw(&Text::new(
            name.to_string(),
            (x + 30, 4),
            ("sans-serif", 15),
        ))
        .map_err(|e| e.to_string())?;
        x += 40 + 8 * name.len() as i32;
    }
    Ok(())
}

/// Height of the legend strip above a panel, px.
pub const LEGEND_STRIP_PX: u32 = 24;
const GREY: RGBColor = RGBColor(110, 110, 110);
const ORANGE: RGBColor = RGBColor(230, 120, 0);
const GREEN: RGBColor = RGBColor(0, 150, 60);

fn mark_color(kind: MarkKind) -> RGBColor {
    match kind {
        MarkKind::Mode => GREY,
        MarkKind::FaultRaised => RED,
        MarkKind::FaultCleared => GREEN,
        MarkKind::Waypoint => ORANGE,
        MarkKind::Link => RGBColor(150, 0, 150),
    }
}

/// One time panel: a title, a legend strip, the runs, and the event marks (labelled when
/// `mark_labels`).
#[allow(clippy::too_many_arguments)]
fn time_panel(
    area: &Panel<'_>,
    labels: bool,
    title: &str,
    y_desc: &str,
    t_range: std::ops::Range<f64>,
    lines: &[(&Runs, RGBColor, &str)],
    marks: &[Mark],
    mark_labels: bool,
) -> Result<(), String> {
    let (strip, body) = area.split_vertically(LEGEND_STRIP_PX);
    let entries: Vec<(RGBColor, &str)> = lines.iter().map(|(_, c, n)| (*c, *n)).collect();
    legend_strip(&strip, labels, &entries)?;
    let all: Vec<&Runs> = lines.iter().map(|(r, _, _)| *r).collect();
    let yr = range(&all, |p| p.1);
    // Headroom for the mark labels, above the data.
    let yr = if mark_labels && !marks.is_empty() {
        yr.start..(yr.end + 0.18 * (yr.end - yr.start))
    } else {
        yr
    };
    let mut builder = ChartBuilder::on(&body);
    builder.margin(8);
    if labels {
        builder
            .caption(title, ("sans-serif", 18))
            .x_label_area_size(32)
            .y_label_area_size(55);
    }
    let mut chart = builder
        .build_cartesian_2d(t_range, yr.clone())
        .map_err(|e| e.to_string())?;
    if labels {
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(y_desc)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    for m in marks {
        chart
            .draw_series(DashedLineSeries::new(
                [(m.t_s, yr.start), (m.t_s, yr.end)],
                6,
                4,
                mark_color(m.kind).stroke_width(1),
            ))
            .map_err(|e| e.to_string())?;
    }
    if labels && mark_labels {
        // Stagger labels on three rows so neighbours do not overprint.
        let top = yr.end;
        let row = 0.055 * (yr.end - yr.start);
        for (i, m) in marks.iter().enumerate() {
            let y = top - row * (0.3 + (i % 3) as f64);
            chart
                .draw_series([Text::new(
                    m.label.clone(),
                    (m.t_s, y),
                    ("sans-serif", 12).into_font().color(&mark_color(m.kind)),
                )])
                .map_err(|e| e.to_string())?;
        }
    }
    // One pixel wide: plotters joins wider polylines with mitres, which shoot far out of the
    // panel where a step reverses within one sample.
    for (runs, color, _) in lines {
        for run in runs.iter() {
            chart
                .draw_series(LineSeries::new(run.iter().copied(), color))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

fn path_panel(area: &Panel<'_>, labels: bool, d: &PlotData) -> Result<(), String> {
    let (strip, body) = area.split_vertically(LEGEND_STRIP_PX);
    legend_strip(
        &strip,
        labels,
        &[
            (BLUE, "path"),
            (GREEN, "start"),
            (BLACK, "end"),
            (ORANGE, "waypoint reached"),
        ],
    )?;
    let pts: Vec<&Runs> = vec![&d.path_m];
    let (w, h) = body.dim_in_pixel();
    // The plotting area inside the caption, label areas and margins below.
    let (margin, caption, x_label, y_label) = (10.0, 30.0, 35.0, 55.0);
    let plot_w = f64::from(w) - 2.0 * margin - y_label;
    let plot_h = f64::from(h) - 2.0 * margin - caption - x_label;
    let (xr, yr) = equal_scale(
        range(&pts, |p| p.0),
        range(&pts, |p| p.1),
        plot_w.max(1.0),
        plot_h.max(1.0),
    );
    let mut builder = ChartBuilder::on(&body);
    builder.margin(margin as u32);
    if labels {
        builder
            .caption("path (dead-reckoned), equal scales", ("sans-serif", 18))
            .x_label_area_size(x_label as u32)
            .y_label_area_size(y_label as u32);
    }
    let mut chart = builder
        .build_cartesian_2d(xr, yr)
        .map_err(|e| e.to_string())?;
    if labels {
        chart
            .configure_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .draw()
            .map_err(|e| e.to_string())?;
    }
    for run in &d.path_m {
        chart
            .draw_series(LineSeries::new(run.iter().copied(), BLUE.stroke_width(2)))
            .map_err(|e| e.to_string())?;
    }
    let first = d.path_m.first().and_then(|r| r.first());
    let last = d.path_m.last().and_then(|r| r.last());
    if let Some(&p) = first {
        chart
            .draw_series([TriangleMarker::new(p, 9, GREEN.filled())])
            .map_err(|e| e.to_string())?;
    }
    if let Some(&p) = last {
        chart
            .draw_series([EmptyElement::at(p) + Rectangle::new([(-5, -5), (5, 5)], BLACK.filled())])
            .map_err(|e| e.to_string())?;
    }
    for &(p, n) in &d.waypoints_reached {
        chart
            .draw_series([Circle::new(p, 6, ORANGE.filled())])
            .map_err(|e| e.to_string())?;
        if labels {
            // Beside the marker, not on it.
            chart
                .draw_series([EmptyElement::at(p)
                    + Text::new(
                        format!("wp {n}"),
                        (8, -16),
                        ("sans-serif", 14).into_font().color(&ORANGE),
                    )])
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

/// Draws the overview of `recording` into `out` (PNG, 1500 × 1000 px).
pub fn plot(recording: &Path, out: &Path) -> Result<(), PlotError> {
    let states = read_topic(recording, STATE_TOPIC)?;
    if states.is_empty() {
        return Err(PlotError::Empty {
            path: recording.display().to_string(),
        });
    }
    let events = read_topic(recording, EVENTS_TOPIC)?;
    let mut d = plot_data(&states);
    add_events(&mut d, &states, &events);
    let labels = register_font();
    let draw_err = |detail: String| PlotError::Draw {
        path: out.display().to_string(),
        detail,
    };
    let root = BitMapBackend::new(out, (1500, 1000)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_err(e.to_string()))?;
    let (left, right) = root.split_horizontally(620);
    path_panel(&left, labels, &d).map_err(draw_err)?;
    let t_all: Vec<&Runs> = vec![&d.heading_deg, &d.fin_activity, &d.tail_hz_measured];
    let tr = range(&t_all, |p| p.0);
    let t_range = tr.start.max(0.0)..tr.end;
    let panels = right.split_evenly((3, 1));
    time_panel(
        &panels[0],
        labels,
        "heading (unwrapped) and setpoint; mode changes and faults marked",
        "heading [deg]",
        t_range.clone(),
        &[
            (&d.heading_deg, BLUE, "heading (estimate)"),
            (&d.heading_setpoint_deg, BLACK, "setpoint"),
        ],
        &d.marks,
        true,
    )
    .map_err(draw_err)?;
    time_panel(
        &panels[1],
        labels,
        "fin activity (+1 port, -1 starboard, 0 parked)",
        "fin",
        t_range.clone(),
        &[(&d.fin_activity, BLUE, "fin engaged x direction")],
        &d.marks,
        false,
    )
    .map_err(draw_err)?;
    time_panel(
        &panels[2],
        labels,
        "motor frequencies",
        "f [Hz]",
        t_range,
        &[
            (&d.fin_hz_measured, RED, "fin measured"),
            (&d.fin_hz_commanded, BLACK, "fin commanded"),
            (&d.tail_hz_measured, BLUE, "tail measured"),
            (&d.tail_hz_commanded, GREY, "tail commanded"),
        ],
        &d.marks,
        false,
    )
    .map_err(draw_err)?;
    root.present().map_err(|e| draw_err(e.to_string()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn state(t_s: f64, x: Option<f64>, heading_deg: Option<f64>, setpoint: Option<f64>) -> Value {
        json!({"stamp_ns": (t_s * 1e9) as u64, "x_m": x, "y_m": 0.0, "heading_deg": heading_deg,
               "heading_setpoint_deg": setpoint,
               "fin": {"engaged": true, "direction": "starboard", "motor_hz_commanded": 2.0,
                       "motor_hz_measured": null},
               "tail": {"hz_commanded": 1.0, "hz_measured": 0.9}})
    }

    #[test]
    fn heading_is_unwrapped_and_the_setpoint_drawn_on_its_branch() {
        let states = vec![
            state(0.0, Some(0.0), Some(170.0), Some(-175.0)),
            state(0.1, Some(0.1), Some(179.0), Some(-175.0)),
            state(0.2, Some(0.2), Some(-172.0), Some(-175.0)),
            state(0.3, Some(0.3), Some(-160.0), Some(-175.0)),
        ];
        let d = plot_data(&states);
        let h: Vec<f64> = d.heading_deg[0].iter().map(|p| p.1).collect();
        assert_eq!(h.len(), 4);
        for (got, want) in h.iter().zip([170.0, 179.0, 188.0, 200.0]) {
            assert!((got - want).abs() < 1e-9, "{h:?}");
        }
        // -175° is 185° on the branch of a heading near 180°.
        assert!((d.heading_setpoint_deg[0][0].1 - 185.0).abs() < 1e-9);
    }

    #[test]
    fn unknowns_and_time_gaps_break_the_lines() {
        let states = vec![
            state(0.0, Some(0.0), Some(10.0), None),
            state(0.5, Some(1.0), Some(12.0), Some(20.0)),
            state(1.0, Some(2.0), None, Some(20.0)),
            state(1.5, Some(3.0), Some(14.0), None),
            // No state for 3 s: the recording has a hole.
            state(4.5, Some(4.0), Some(15.0), Some(20.0)),
            state(5.0, Some(5.0), Some(16.0), Some(20.0)),
        ];
        let d = plot_data(&states);
        assert_eq!(d.heading_deg.len(), 3, "{:?}", d.heading_deg);
        assert_eq!(d.heading_deg[0], vec![(0.0, 10.0), (0.5, 12.0)]);
        assert_eq!(
            d.heading_setpoint_deg.len(),
            2,
            "{:?}",
            d.heading_setpoint_deg
        );
        assert_eq!(d.path_m.len(), 2, "the time gap breaks the path");
        assert_eq!(d.fin_activity[0][0], (0.0, -1.0));
        assert!(d.fin_hz_measured.is_empty(), "never known");
    }

    #[test]
    fn events_become_marks_and_waypoints_are_placed_on_the_path() {
        let states = vec![
            state(0.0, Some(0.0), Some(0.0), None),
            state(1.0, Some(3.0), Some(0.0), None),
            state(2.0, Some(6.0), Some(0.0), None),
        ];
        let ev = |t: f64, kind: &str, extra: Value| {
            let mut e = json!({"stamp_ns": (t * 1e9) as u64, "kind": kind});
            for (k, v) in extra.as_object().expect("object") {
                e[k] = v.clone();
            }
            e
        };
        let events = vec![
            ev(0.5, "mode-changed", json!({"new": "mission"})),
            ev(
                1.2,
                "waypoint-reached",
                json!({"old_value": 0, "new_value": 1}),
            ),
            ev(1.5, "fault-raised", json!({"fault": "imu-stale"})),
            ev(9.0, "fault-cleared", json!({"fault": "imu-stale"})),
        ];
        let mut d = plot_data(&states);
        add_events(&mut d, &states, &events);
        let labels: Vec<&str> = d.marks.iter().map(|m| m.label.as_str()).collect();
        assert_eq!(
            labels,
            ["mission", "wp 1", "+imu-stale"],
            "after the end: left out"
        );
        assert_eq!(d.waypoints_reached, vec![((3.0, 0.0), 1)]);
    }

    #[test]
    fn equal_scale_gives_one_metre_the_same_pixels_on_both_axes() {
        let (x, y) = equal_scale(0.0..10.0, -1.0..1.0, 500.0, 400.0);
        let (mx, my) = ((x.end - x.start) / 500.0, (y.end - y.start) / 400.0);
        assert!((mx - my).abs() < 1e-12, "{mx} {my}");
        assert!(x.start <= 0.0 && x.end >= 10.0 && y.start <= -1.0 && y.end >= 1.0);
        assert!((0.5 * (y.start + y.end)).abs() < 1e-12, "centred");
    }
}
