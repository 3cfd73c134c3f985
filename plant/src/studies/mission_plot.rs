//! PNG plot of a lockstep mission: the true path against the numbered waypoints, equal scales,
//! start and end marked (left); heading (unwrapped) against its setpoint over time, the setpoint
//! drawn only where there is one (top right); fin-drive activity, measured crank frequency and
//! engaged periods, over time (middle right); the fin crank's angle against the park
//! (feathered) angle, with the parked intervals shaded (bottom right: between turns the crank
//! must come to rest at `park_crank_rad`, paper §2.2 phase 3). Legends sit in a strip above
//! each panel, never over the data.

use std::path::Path;

use plotters::prelude::*;
use scomber_daemon::ctl::plot::{LEGEND_STRIP_PX, Panel, equal_scale, legend_strip};

use super::trace::{Trace, TraceSample};
use crate::studies::sweep_plot::{PlotError, register_embedded_font};

pub fn draw_mission(path: &Path, trace: &Trace, title: &str) -> Result<(), PlotError> {
    let fail = |reason: String| PlotError {
        path: path.display().to_string(),
        reason,
    };
    register_embedded_font().map_err(fail)?;
    draw(path, trace, title).map_err(|e| fail(e.to_string()))
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        (-1.0, 1.0)
    } else if hi - lo < 1e-6 {
        (lo - 1.0, hi + 1.0)
    } else {
        (lo, hi)
    }
}

fn draw(path: &Path, trace: &Trace, title: &str) -> Result<(), Box<dyn std::error::Error>> {
    let root = BitMapBackend::new(path, (1500, 960)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 24))?;
    let (left, right) = root.split_horizontally(700);
    let (top, rest) = right.split_vertically(330);
    let (middle, bottom) = rest.split_vertically(300);
    let s = &trace.samples;

    // Path.
    let (strip, left) = left.split_vertically(LEGEND_STRIP_PX);
    let green = RGBColor(0, 150, 60);
    legend_strip(
        &strip,
        true,
        &[
            (BLUE, "path"),
            (RED, "waypoints (numbered)"),
            (green, "start"),
            (BLACK, "end"),
        ],
    )?;
    let (x0, x1) = bounds(
        s.iter()
            .map(|p| p.x_m)
            .chain(trace.waypoints.iter().map(|w| w.0)),
    );
    let (y0, y1) = bounds(
        s.iter()
            .map(|p| p.y_m)
            .chain(trace.waypoints.iter().map(|w| w.1)),
    );
    let pad = 0.06 * (x1 - x0).max(y1 - y0) + 0.5;
    // Plotting area: the panel less margins, caption and label areas below.
    let (w, h) = left.dim_in_pixel();
    let (margin, caption, x_label, y_label) = (12.0, 28.0, 40.0, 50.0);
    let (xr, yr) = equal_scale(
        (x0 - pad)..(x1 + pad),
        (y0 - pad)..(y1 + pad),
        (f64::from(w) - 2.0 * margin - y_label).max(1.0),
        (f64::from(h) - 2.0 * margin - caption - x_label).max(1.0),
    );
    let mut chart = ChartBuilder::on(&left)
        .caption(
            "path (true centre of mass) and waypoints, equal scales",
            ("sans-serif", 18),
        )
        .margin(margin as u32)
        .x_label_area_size(x_label as u32)
        .y_label_area_size(y_label as u32)
        .build_cartesian_2d(xr, yr)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(("sans-serif", 14))
        .draw()?;
    chart.draw_series(LineSeries::new(
        s.iter().map(|p| (p.x_m, p.y_m)),
        BLUE.stroke_width(2),
    ))?;
    chart.draw_series(
        trace
            .waypoints
            .iter()
            .map(|&(x, y)| Circle::new((x, y), 6, RED.filled())),
    )?;
    chart.draw_series(trace.waypoints.iter().enumerate().map(|(i, &(x, y))| {
        // Beside the marker, not on it.
        EmptyElement::at((x, y))
            + Text::new(
                format!("{}", i + 1),
                (8, -18),
                ("sans-serif", 16).into_font().color(&RED),
            )
    }))?;
    if let Some(first) = s.first() {
        chart.draw_series([TriangleMarker::new(
            (first.x_m, first.y_m),
            9,
            green.filled(),
        )])?;
    }
    if let Some(last) = s.last() {
        chart.draw_series([EmptyElement::at((last.x_m, last.y_m))
            + Rectangle::new([(-5, -5), (5, 5)], BLACK.filled())])?;
    }

    // Heading against setpoint.
    let t_end = s.last().map_or(1.0, |p| p.time_s.max(1.0));
    let deg = |r: f64| r.to_degrees();
    // The plant's heading is unwrapped; draw the setpoint on the same branch.
    let setpoint = |p: &super::trace::TraceSample| {
        p.heading_rad + scomber_daemon::ngc::table::wrap_pi(p.heading_setpoint_rad - p.heading_rad)
    };
    let (h0, h1) = bounds(
        s.iter()
            .flat_map(|p| [deg(p.heading_rad), deg(setpoint(p))]),
    );
    let (strip, top) = top.split_vertically(LEGEND_STRIP_PX);
    legend_strip(
        &strip,
        true,
        &[(BLUE, "heading (true, unwrapped)"), (RED, "setpoint")],
    )?;
    let mut chart = ChartBuilder::on(&top)
        .caption("heading (true) and setpoint", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..t_end, (h0 - 5.0)..(h1 + 5.0))?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("deg")
        .label_style(("sans-serif", 13))
        .draw()?;
    chart.draw_series(LineSeries::new(
        s.iter().map(|p| (p.time_s, deg(p.heading_rad))),
        BLUE,
    ))?;
    // The setpoint may be NaN (idle): draw it in finite runs.
    let mut run: Vec<(f64, f64)> = Vec::new();
    let mut runs = Vec::new();
    for p in s {
        if p.heading_setpoint_rad.is_finite() {
            run.push((p.time_s, deg(setpoint(p))));
        } else if !run.is_empty() {
            runs.push(std::mem::take(&mut run));
        }
    }
    runs.push(run);
    for r in runs {
        chart.draw_series(LineSeries::new(r, RED))?;
    }

    // Fin activity.
    let (f0, f1) = bounds(s.iter().map(|p| p.fin_hz));
    let fmax = f0.abs().max(f1.abs()).max(0.5) * 1.1;
    let shade = RGBColor(255, 200, 120);
    let (strip, middle) = middle.split_vertically(LEGEND_STRIP_PX);
    legend_strip(
        &strip,
        true,
        &[
            (BLACK, "crank Hz (measured, signed)"),
            (shade, "fin drive engaged"),
        ],
    )?;
    let mut chart = ChartBuilder::on(&middle)
        .caption(
            "fin drive: crank frequency (signed) and engaged",
            ("sans-serif", 18),
        )
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..t_end, -fmax..fmax)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("Hz")
        .label_style(("sans-serif", 13))
        .draw()?;
    chart.draw_series(s.windows(2).filter(|w| w[0].fin_engaged).map(|w| {
        Rectangle::new(
            [(w[0].time_s, -fmax), (w[1].time_s, fmax)],
            shade.mix(0.5).filled(),
        )
    }))?;
    chart.draw_series(LineSeries::new(
        s.iter().map(|p| (p.time_s, p.fin_hz)),
        BLACK,
    ))?;
    draw_crank(&bottom, trace, t_end)?;
    root.present()?;
    Ok(())
}

/// The fin crank's angle (true, degrees in [0, 360)) against the park angle, parked intervals
/// shaded: the drive's parking between turns.
fn draw_crank(
    area: &Panel<'_>,
    trace: &Trace,
    t_end: f64,
) -> Result<(), Box<dyn std::error::Error>> {
    let s = &trace.samples;
    let park_deg = trace.park_crank_rad.to_degrees();
    let parked_shade = RGBColor(120, 200, 140);
    let (strip, area) = area.split_vertically(LEGEND_STRIP_PX);
    legend_strip(
        &strip,
        true,
        &[
            (BLACK, "crank angle (true)"),
            (RED, "park angle"),
            (parked_shade, "parked"),
        ],
    )?;
    let mut chart = ChartBuilder::on(&area)
        .caption(
            "fin crank: angle, park angle and parked intervals",
            ("sans-serif", 18),
        )
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..t_end, 0.0..360.0)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("crank deg")
        .label_style(("sans-serif", 13))
        .draw()?;
    chart.draw_series(s.windows(2).filter(|w| w[0].fin_parked).map(|w| {
        Rectangle::new(
            [(w[0].time_s, 0.0), (w[1].time_s, 360.0)],
            parked_shade.mix(0.5).filled(),
        )
    }))?;
    chart.draw_series(LineSeries::new(
        [(0.0, park_deg), (t_end, park_deg)],
        RED.stroke_width(2),
    ))?;
    for run in crank_runs_deg(s) {
        chart.draw_series(LineSeries::new(run, BLACK))?;
    }
    Ok(())
}

/// The crank angle over time, degrees, as lines that never cross the wrap at 360 degrees (a
/// new line where the angle jumps by more than half a turn between samples).
fn crank_runs_deg(s: &[TraceSample]) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut last: Option<f64> = None;
    for p in s {
        let a = p.fin_crank_rad.to_degrees();
        match (last, runs.last_mut()) {
            (Some(l), Some(run)) if (a - l).abs() <= 180.0 => run.push((p.time_s, a)),
            _ => runs.push(vec![(p.time_s, a)]),
        }
        last = Some(a);
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::studies::mission_run::run_mission;
    use scomber_daemon::mission_file::Mission;

    #[test]
    fn crank_lines_break_at_the_wrap_only() {
        let sample = |t: f64, deg: f64| TraceSample {
            time_s: t,
            x_m: 0.0,
            y_m: 0.0,
            heading_rad: 0.0,
            heading_setpoint_rad: 0.0,
            heading_estimate_rad: 0.0,
            yaw_rate_rad_s: 0.0,
            yaw_rate_estimate_rad_s: 0.0,
            fin_engaged: true,
            fin_parked: false,
            fin_crank_rad: deg.to_radians(),
            fin_hz: 0.0,
            tail_hz: 0.0,
            true_tail_hz: 0.0,
        };
        let s: Vec<_> = [
            (0.0, 300.0),
            (0.1, 350.0),
            (0.2, 10.0),
            (0.3, 60.0),
            (0.4, 30.0),
        ]
        .iter()
        .map(|&(t, d)| sample(t, d))
        .collect();
        let runs = crank_runs_deg(&s);
        assert_eq!(runs.len(), 2, "{runs:?}");
        assert_eq!(runs[0].len(), 2);
        assert_eq!(runs[1].len(), 3);
        assert!(crank_runs_deg(&[]).is_empty());
    }

    /// The plot's parked intervals are where the crank is: on the square, the fins are parked
    /// most of the time, and whenever the core says parked the true crank is within the latch
    /// (3x `park_tolerance_rad`) of the park angle; the plot draws.
    #[test]
    fn parked_intervals_show_the_crank_at_the_park_angle_and_the_plot_draws() {
        let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs/sim.toml");
        let setup = crate::sim_config::SimConfig::load(&path)
            .unwrap_or_else(|e| panic!("{e}"))
            .lockstep_setup();
        let mission = Mission::load(&path.with_file_name("missions/square.toml")).unwrap();
        let (_, trace) = run_mission(&setup, &mission, 1, |_| {}).unwrap();
        let fd = &setup.ngc.fin_drive;
        let parked: Vec<_> = trace.samples.iter().filter(|p| p.fin_parked).collect();
        let fraction = parked.len() as f64 / trace.samples.len() as f64;
        println!("parked {:.0} % of the square", 100.0 * fraction);
        assert!(fraction > 0.3, "parked {fraction:.2} of the time");
        for p in parked {
            let off = scomber_daemon::ngc::table::wrap_pi(p.fin_crank_rad - trace.park_crank_rad);
            assert!(
                off.abs() <= 3.0 * fd.park_tolerance_rad + 0.02,
                "t {:.2} s: parked with the crank {:.3} rad off",
                p.time_s,
                off
            );
        }
        let dir = std::env::temp_dir().join(format!("scomber-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let png = dir.join("square.png");
        draw_mission(&png, &trace, "square").unwrap();
        assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
