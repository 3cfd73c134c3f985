//! A heading step at a steady cruise, judged against the physical limit.
//!
//! The controller's run: trimmed straight cruise at the requested speed, heading hold at 0 for
//! the warm-up, then a step to the target heading. Settling time is the time from the step to
//! entering the ±5° band around the target on the plant's true heading, averaged over one tail
//! beat ([`beat_average`]: the body's yaw ripple at the tail frequency is not a heading error),
//! and staying in it to the end of the run; overshoot is the largest excursion of that heading
//! past the target in the turn's direction.
//!
//! The limit ([`min_turn_time_s`]) is computed by the plant itself from the same state at the
//! moment of the step: the fin crank driven at the mechanism's top frequency in the turn's
//! direction from that instant, then reversed (instantly) at the moment that brings the yaw rate
//! (averaged over a tail beat, like the headings) to zero exactly on the target, found by
//! bisection; the minimum time is when that ideal
//! trajectory enters the ±5° band. The tail beats at the run's mean frequency. Instant crank
//! starts and reversals make it a lower bound no real motor reaches.

use std::f64::consts::TAU;

use scomber_daemon::ngc::Command;

use super::mission_run::{FinReversals, MissionRunError, start_cruise};
use super::trace::{Trace, TraceSample, beat_average, beat_window};
use crate::lockstep::LockstepSetup;
use crate::physics::vehicle::{FinDriveMode, PlantInput, TailDriveMode, Vehicle};

/// Band the heading must enter and stay in, degrees.
pub const SETTLE_BAND_DEG: f64 = 5.0;

/// The JSON report of `scomber-plant step`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StepReport {
    pub heading_deg: f64,
    pub speed_bl_s: f64,
    /// Time from the step until the true heading stays within ±5° of the target, s
    /// (`None`/null if it never settled within the run).
    pub settling_time_s: Option<f64>,
    /// Largest excursion past the target in the direction of the turn, degrees (≥ 0).
    pub overshoot_deg: f64,
    pub fin_engagements: u32,
    /// Shortest time between two fin engagements after the step, s (`None`/null with fewer
    /// than two): chatter shows as engagements a fraction of a second apart.
    pub min_engagement_gap_s: Option<f64>,
    /// Heading error at the end of the run (tail-beat average), degrees.
    pub final_error_deg: f64,
    /// Reversals of the engaged fin drive after the step (see [`FinReversals`]).
    pub fin_reversals: u32,
    /// The fastest the same plant makes the turn (see the module doc), s.
    pub min_time_s: Option<f64>,
    /// settling_time_s / min_time_s.
    pub ratio_to_min: Option<f64>,
    /// Length of the simulated run after the step, s.
    pub run_s: f64,
}

/// Checks a step's inputs: a heading step in [-180, 180] degrees, not 0; a cruise speed in
/// [0.05, 2] BL/s; a run of [5, 3600] s after the step.
pub fn check_inputs(heading_deg: f64, speed_bl_s: f64, run_s: f64) -> Result<(), String> {
    if !(heading_deg.is_finite() && heading_deg.abs() <= 180.0 && heading_deg != 0.0) {
        return Err(format!(
            "heading_deg {heading_deg} is out of range: allowed [-180, 180], not 0"
        ));
    }
    if !(speed_bl_s.is_finite() && (0.05..=2.0).contains(&speed_bl_s)) {
        return Err(format!(
            "speed_bl_s {speed_bl_s} is out of range: allowed [0.05, 2]"
        ));
    }
    if !(run_s.is_finite() && (5.0..=3600.0).contains(&run_s)) {
        return Err(format!("run_s {run_s} is out of range: allowed [5, 3600]"));
    }
    Ok(())
}

/// Runs the controller through a step of `heading_deg` (relative to the initial heading 0) at
/// `speed_bl_s`, for `run_s` seconds after the step.
pub fn run_step(
    setup: &LockstepSetup,
    heading_deg: f64,
    speed_bl_s: f64,
    run_s: f64,
) -> Result<StepReport, MissionRunError> {
    run_step_traced(setup, heading_deg, speed_bl_s, run_s).map(|(r, _)| r)
}

/// [`run_step`], and the run's trace from the step on (for the plot).
pub fn run_step_traced(
    setup: &LockstepSetup,
    heading_deg: f64,
    speed_bl_s: f64,
    run_s: f64,
) -> Result<(StepReport, Trace), MissionRunError> {
    let mut sim = start_cruise(setup, 0.0, 0.0, 0.0, speed_bl_s)?;
    let target_rad = heading_deg.to_radians();
    let turn_sign = if heading_deg >= 0.0 { 1.0 } else { -1.0 };
    let at_step = sim.vehicle().clone();
    let start_heading = sim.plant().heading_rad;
    let engagements0 = sim.output().telemetry.fin_engagements;
    sim.command(Command::SetHeading {
        heading_rad: target_rad,
    })
    .map_err(|e| MissionRunError::Rejected {
        what: "the step",
        reason: e.message,
    })?;
    let t0 = sim.time_s();
    // The plant's heading is unwrapped: the target in its frame is start + the step.
    let target_unwrapped =
        start_heading + scomber_daemon::ngc::table::wrap_pi(target_rad - start_heading);
    let dt = sim.control_dt_s();
    let mut headings = Vec::with_capacity((run_s / dt) as usize + 1);
    let mut tail_hz_sum = 0.0;
    let mut engagements = engagements0;
    let mut last_engaged_s: Option<f64> = None;
    let mut min_gap_s: Option<f64> = None;
    let mut reversals = FinReversals::default();
    let mut trace = Trace {
        park_crank_rad: setup.ngc.fin_drive.park_crank_rad,
        ..Trace::default()
    };
    while sim.time_s() - t0 < run_s {
        let tel = sim.step().telemetry;
        trace
            .samples
            .push(TraceSample::record(sim.time_s() - t0, sim.plant(), &tel));
        reversals.observe(tel.fin_engaged, tel.fin_hz_commanded);
        let e = tel.fin_engagements;
        if e != engagements {
            engagements = e;
            let t = sim.time_s();
            if let Some(last) = last_engaged_s {
                min_gap_s = Some(min_gap_s.map_or(t - last, |g: f64| g.min(t - last)));
            }
            last_engaged_s = Some(t);
        }
        headings.push(sim.plant().heading_rad);
        tail_hz_sum += sim.plant().tail_crank_rate_rad_s / TAU;
    }
    let mean_tail_hz = tail_hz_sum / headings.len().max(1) as f64;
    let (settled_at, overshoot, final_error_deg) = judge(
        &headings,
        target_unwrapped,
        turn_sign,
        beat_window(mean_tail_hz, dt),
        dt,
    );
    // The tail of the ideal turn beats at the run's mean frequency (the encoder's instantaneous
    // reading ripples with the tail's load within a beat).
    let tail_hz = mean_tail_hz;
    let settled = settled_at.filter(|t| *t < run_s - 1.0);
    let max_hz = setup.ngc.fin_drive.max_hz;
    let min_time = min_turn_time_s(&at_step, target_unwrapped, max_hz, tail_hz.max(0.0), run_s);
    let report = StepReport {
        heading_deg,
        speed_bl_s,
        settling_time_s: settled,
        overshoot_deg: overshoot,
        fin_engagements: engagements - engagements0,
        min_engagement_gap_s: min_gap_s,
        final_error_deg,
        fin_reversals: reversals.count,
        min_time_s: min_time,
        ratio_to_min: settled.zip(min_time).map(|(s, m)| s / m),
        run_s,
    };
    Ok((report, trace))
}

/// Settling time (entering the band for good; `None` if outside at the end), overshoot and
/// final error (degrees) of a heading series sampled every `dt_s`, judged on its tail-beat
/// average.
fn judge(
    headings: &[f64],
    target_rad: f64,
    turn_sign: f64,
    window: usize,
    dt_s: f64,
) -> (Option<f64>, f64, f64) {
    let band = SETTLE_BAND_DEG.to_radians();
    let averaged = beat_average(headings, window);
    let mut last_outside = Some(0.0);
    let mut overshoot = 0.0f64;
    for (k, h) in averaged.iter().enumerate() {
        let err = h - target_rad;
        if err.abs() > band {
            last_outside = Some((k + 1) as f64 * dt_s);
        }
        overshoot = overshoot.max(turn_sign * err);
    }
    if averaged
        .last()
        .is_some_and(|h| (h - target_rad).abs() > band)
    {
        last_outside = None;
    }
    let final_error = averaged.last().map_or(f64::NAN, |h| h - target_rad);
    (
        last_outside,
        overshoot.to_degrees(),
        final_error.to_degrees(),
    )
}

/// The ideal bang-bang turn with a reversal at `switch_s` after the start: the heading where it
/// stops, and the heading series (every plant step) up to the moment the stop was detected.
///
/// The body's yaw rate ripples at the tail frequency (and reverses sign within a beat), so the
/// stop is judged on the tail-beat average, as the headings are: the turn has stopped where the
/// centred beat average of the yaw rate crosses zero after the reversal. That is detected when
/// the trailing average over one beat (`window` plant steps) crosses zero, half a beat later;
/// the stop heading is the centred beat-averaged heading at the crossing.
fn bang_bang(
    start: &Vehicle,
    crank_rate_rad_s: f64,
    switch_s: f64,
    horizon_s: f64,
    window: usize,
) -> (f64, Vec<f64>) {
    let mut v = start.clone();
    let dt = v.step_size_s();
    let sign = crank_rate_rad_s.signum();
    let t_start = v.state().time_s;
    let mut reversed = false;
    v.set_fin_mode(FinDriveMode::ConstantCrankRate { crank_rate_rad_s });
    let none = PlantInput::default();
    let window = window.max(1);
    let mut moving = false;
    let mut series = Vec::new();
    let mut rates = Vec::new();
    let mut rate_sum = 0.0;
    loop {
        let t = v.state().time_s - t_start;
        if !reversed && t >= switch_s {
            v.set_fin_mode(FinDriveMode::ConstantCrankRate {
                crank_rate_rad_s: -crank_rate_rad_s,
            });
            reversed = true;
        }
        v.step(&none, dt);
        let s = *v.state();
        series.push(s.heading_rad);
        rates.push(sign * s.yaw_rate_rad_s);
        rate_sum += sign * s.yaw_rate_rad_s;
        if rates.len() > window {
            rate_sum -= rates[rates.len() - 1 - window];
        }
        let rate = rate_sum / rates.len().min(window) as f64;
        moving |= rate > 1e-3;
        if reversed && moving && rate <= 0.0 && rates.len() >= window {
            let k = series.len().saturating_sub(window / 2 + 1);
            let half = window / 2;
            let lo = k.saturating_sub(half);
            let hi = (k + half + 1).min(series.len());
            let stop = series[lo..hi].iter().sum::<f64>() / (hi - lo) as f64;
            return (stop, series);
        }
        if s.time_s - t_start > horizon_s {
            return (s.heading_rad, series);
        }
    }
}

/// The ideal minimum time to turn from `start` to `target_rad` (unwrapped, the plant's frame)
/// at crank frequency `max_hz`, with the tail held at `tail_hz`: when the tail-beat-averaged
/// heading of the best bang-bang turn enters the ±5° band. `None` if the plant cannot make the
/// turn within `horizon_s`.
pub fn min_turn_time_s(
    start: &Vehicle,
    target_rad: f64,
    max_hz: f64,
    tail_hz: f64,
    horizon_s: f64,
) -> Option<f64> {
    let mut start = start.clone();
    start.set_tail_mode(TailDriveMode::ConstantFrequency { tail_hz });
    let delta = target_rad - start.state().heading_rad;
    let crank = delta.signum() * TAU * max_hz;
    // Overshoot past the target (positive: stopped beyond it) for a reversal at `switch_s`.
    let dt = start.step_size_s();
    let window = beat_window(tail_hz, dt);
    let overshoot = |switch_s: f64| {
        let (stop, _) = bang_bang(&start, crank, switch_s, horizon_s, window);
        delta.signum() * (stop - target_rad)
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    while overshoot(hi) < 0.0 {
        lo = hi;
        hi *= 2.0;
        if hi > horizon_s {
            return None;
        }
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if overshoot(mid) < 0.0 {
            lo = mid
        } else {
            hi = mid
        }
        if hi - lo < 1e-3 {
            break;
        }
    }
    let (_, series) = bang_bang(&start, crank, hi, horizon_s, window);
    let averaged = beat_average(&series, window);
    let band = SETTLE_BAND_DEG.to_radians();
    averaged
        .iter()
        .position(|h| (h - target_rad).abs() <= band)
        .map(|k| (k + 1) as f64 * dt)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn judge_finds_entry_for_good_and_overshoot() {
        // Ramp past 1.0 rad to 1.0395 (2.3° over, inside the band), back to 1.0; window 1 = no
        // averaging.
        let mut h: Vec<f64> = (0..100).map(|k| k as f64 * 0.0105).collect();
        h.extend((0..50).map(|_| 1.0));
        let (settle, over, final_err) = judge(&h, 1.0, 1.0, 1, 0.1);
        assert!(final_err.abs() < 1e-9, "{final_err}");
        let band = SETTLE_BAND_DEG.to_radians();
        let first_inside = h.iter().position(|x| (x - 1.0).abs() <= band).unwrap();
        assert!(
            (settle.unwrap() - first_inside as f64 * 0.1).abs() < 1e-9,
            "{settle:?}"
        );
        assert!(
            (over - (99.0f64 * 0.0105 - 1.0).to_degrees()).abs() < 1e-6,
            "{over}"
        );
        let (never, _, _) = judge(&[0.0, 0.0], 1.0, 1.0, 1, 0.1);
        assert_eq!(never, None);
    }
}
