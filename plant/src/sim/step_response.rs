//! A heading step at a steady cruise, judged against the physical limit (issue 5, item 3).
//!
//! The controller's run: trimmed straight cruise at the requested speed, heading hold at 0 for
//! the warm-up, then a step to the target heading. Settling time is the time from the step to
//! entering the ±5° band around the target on the plant's true heading and staying in it to the
//! end of the run; overshoot is the largest excursion past the target in the turn's direction.
//!
//! The limit ([`min_turn_time_s`]) is computed by the plant itself from the same state at the
//! moment of the step: the fin crank driven at the mechanism's top frequency in the turn's
//! direction from that instant, then reversed (instantly) at the moment that brings the yaw rate
//! to zero exactly on the target, found by bisection; the minimum time is when that ideal
//! trajectory enters the ±5° band. The tail keeps its trimmed cruise frequency. Instant crank
//! starts and reversals make it a lower bound no real motor reaches.

use std::f64::consts::TAU;

use scomber_daemon::ngc::Command;

use super::lockstep::LockstepSetup;
use super::mission_run::{MissionRunError, start_cruise};
use crate::vehicle::{FinDriveMode, PlantInput, TailDriveMode, Vehicle};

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
    /// The fastest the same plant makes the turn (see the module doc), s.
    pub min_time_s: Option<f64>,
    /// settling_time_s / min_time_s.
    pub ratio_to_min: Option<f64>,
    /// Length of the simulated run after the step, s.
    pub run_s: f64,
}

/// Runs the controller through a step of `heading_deg` (relative to the initial heading 0) at
/// `speed_bl_s`, for `run_s` seconds after the step.
pub fn run_step(
    setup: &LockstepSetup,
    heading_deg: f64,
    speed_bl_s: f64,
    run_s: f64,
) -> Result<StepReport, MissionRunError> {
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
    let band = SETTLE_BAND_DEG.to_radians();
    let mut last_outside_s = Some(0.0);
    let mut overshoot = 0.0f64;
    // The plant's heading is unwrapped: the target in its frame is start + the step.
    let target_unwrapped = start_heading + wrap_to_pi(target_rad - start_heading);
    while sim.time_s() - t0 < run_s {
        sim.step();
        let err = sim.plant().heading_rad - target_unwrapped;
        if err.abs() > band {
            last_outside_s = Some(sim.time_s() - t0);
        }
        overshoot = overshoot.max(turn_sign * err);
    }
    let tail_hz = sim.output().telemetry.tail_hz_measured;
    let settled = last_outside_s.filter(|t| *t < run_s - 1.0);
    let max_hz = setup.ngc.fin_drive.max_hz;
    let min_time = min_turn_time_s(&at_step, target_unwrapped, max_hz, tail_hz.max(0.0), run_s);
    Ok(StepReport {
        heading_deg,
        speed_bl_s,
        settling_time_s: settled,
        overshoot_deg: overshoot.to_degrees(),
        fin_engagements: sim.output().telemetry.fin_engagements - engagements0,
        min_time_s: min_time,
        ratio_to_min: settled.zip(min_time).map(|(s, m)| s / m),
        run_s,
    })
}

fn wrap_to_pi(a: f64) -> f64 {
    scomber_daemon::ngc::table::wrap_pi(a)
}

/// Where the ideal bang-bang turn stops (heading when the yaw rate returns to zero) and when it
/// first entered the band, for a reversal at `switch_s` after the start.
fn bang_bang(
    start: &Vehicle,
    target_rad: f64,
    crank_rate_rad_s: f64,
    switch_s: f64,
    horizon_s: f64,
) -> (f64, Option<f64>) {
    let mut v = start.clone();
    let dt = v.step_size_s();
    let sign = crank_rate_rad_s.signum();
    let band = SETTLE_BAND_DEG.to_radians();
    let t_start = v.state().time_s;
    let mut entered = None;
    let mut reversed = false;
    v.set_fin_mode(FinDriveMode::ConstantCrankRate { crank_rate_rad_s });
    let none = PlantInput::default();
    let mut moving = false;
    loop {
        let t = v.state().time_s - t_start;
        if !reversed && t >= switch_s {
            v.set_fin_mode(FinDriveMode::ConstantCrankRate {
                crank_rate_rad_s: -crank_rate_rad_s,
            });
            reversed = true;
        }
        v.step(&none, dt);
        let s = v.state();
        if entered.is_none() && (s.heading_rad - target_rad).abs() <= band {
            entered = Some(s.time_s - t_start);
        }
        // The yaw rate is positive in the turn's direction once under way; the turn has stopped
        // when it is back to zero after the reversal.
        let rate = sign * s.yaw_rate_rad_s;
        moving |= rate > 1e-3;
        if reversed && moving && rate <= 0.0 {
            return (s.heading_rad, entered);
        }
        if s.time_s - t_start > horizon_s {
            return (s.heading_rad, entered);
        }
    }
}

/// The ideal minimum time to turn from `start` to `target_rad` (unwrapped, the plant's frame)
/// at crank frequency `max_hz`, with the tail held at `tail_hz`; `None` if the plant cannot make
/// the turn within `horizon_s`.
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
    let overshoot = |switch_s: f64| {
        let (stop, _) = bang_bang(&start, target_rad, crank, switch_s, horizon_s);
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
    for _ in 0..30 {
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
    bang_bang(&start, target_rad, crank, hi, horizon_s).1
}
