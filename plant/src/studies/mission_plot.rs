//! PNG plot of a lockstep mission: the true path against the waypoints (left); heading against
//! its setpoint over time (top right); fin-drive activity, measured crank frequency and engaged
//! periods, over time (bottom right).

use std::path::Path;

use plotters::prelude::*;

use super::trace::Trace;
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
    let root = BitMapBackend::new(path, (1500, 700)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 24))?;
    let (left, right) = root.split_horizontally(700);
    let (top, bottom) = right.split_vertically(330);
    let s = &trace.samples;

    // Path.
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
    let span = (x1 - x0).max(y1 - y0) * 0.55 + 0.5;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let mut chart = ChartBuilder::on(&left)
        .caption(
            "path (true centre of mass) and waypoints",
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d((cx - span)..(cx + span), (cy - span)..(cy + span))?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(("sans-serif", 14))
        .draw()?;
    chart
        .draw_series(LineSeries::new(
            s.iter().map(|p| (p.x_m, p.y_m)),
            BLUE.stroke_width(2),
        ))?
        .label("path")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], BLUE));
    chart
        .draw_series(
            trace
                .waypoints
                .iter()
                .map(|&(x, y)| Circle::new((x, y), 6, RED.filled())),
        )?
        .label("waypoints")
        .legend(|(x, y)| Circle::new((x + 9, y), 5, RED.filled()));
    if let Some(first) = s.first() {
        chart.draw_series([TriangleMarker::new(
            (first.x_m, first.y_m),
            8,
            BLACK.filled(),
        )])?;
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()?;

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
    chart
        .draw_series(LineSeries::new(
            s.iter().map(|p| (p.time_s, deg(p.heading_rad))),
            BLUE,
        ))?
        .label("heading")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], BLUE));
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
    for (i, r) in runs.into_iter().enumerate() {
        let series = chart.draw_series(LineSeries::new(r, RED.stroke_width(2)))?;
        if i == 0 {
            series
                .label("setpoint")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], RED));
        }
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()?;

    // Fin activity.
    let (f0, f1) = bounds(s.iter().map(|p| p.fin_hz));
    let fmax = f0.abs().max(f1.abs()).max(0.5) * 1.1;
    let mut chart = ChartBuilder::on(&bottom)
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
            RGBColor(255, 200, 120).mix(0.5).filled(),
        )
    }))?;
    chart
        .draw_series(LineSeries::new(
            s.iter().map(|p| (p.time_s, p.fin_hz)),
            BLACK,
        ))?
        .label("crank Hz (measured)")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], BLACK));
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()?;
    root.present()?;
    Ok(())
}
