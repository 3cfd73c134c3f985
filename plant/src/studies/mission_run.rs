//! Runs a mission file in lockstep and reports how it went.
//!
//! The vehicle starts at the mission's start pose in a trimmed straight cruise at the mission's
//! speed, holding its start heading for a warm-up (the heading filter and the speed loops
//! settle), then the plan begins: a waypoint mission is uploaded and started; heading legs are
//! commanded one after another as an operator's script would, each ending when the core's
//! heading estimate is within the leg's tolerance (or after its time) plus its hold.
//! Metrics are taken from the start of the plan, on the plant's truth. When the plan begins,
//! the vehicle's centre of mass is at the start position and the core's dead reckoning starts
//! there too (the warm-up swims before the start).
//!
//! A waypoint counts as reached by the truth when the true centre of mass comes within the
//! guidance's acceptance radius of it, in order (after the previous one was reached by the
//! truth); `waypoints_reached` is what the core believed.

use scomber_daemon::mission_file::{LegEnd, Mission, MissionPlan};
use scomber_daemon::ngc::table::wrap_pi;
use scomber_daemon::ngc::{Command, Rejection, Waypoint};
use scomber_daemon::vocabulary::{FaultSet, Mode};

use super::trace::{Trace, TraceSample, beat_average, beat_window};
use crate::lockstep::{Lockstep, LockstepError, LockstepSetup};

/// Seconds of heading hold before the plan starts.
pub const WARM_UP_S: f64 = 5.0;

/// The JSON report of `scomber-plant sim`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MissionReport {
    pub mission: String,
    pub seed: u64,
    pub mission_complete: bool,
    /// Simulated time from the start of the plan to completion (or the time limit), s.
    pub sim_time_s: f64,
    /// Wall-clock time of the whole run, s (filled in by the caller, which owns the clock).
    pub wall_time_s: f64,
    /// Waypoints the core believed reached (its dead reckoning).
    pub waypoints_reached: u32,
    pub waypoints_total: u32,
    /// Waypoints the true centre of mass came within the acceptance radius of, in order.
    pub waypoints_reached_true: u32,
    /// True distance from the centre of mass to the last waypoint when the run ended, m
    /// (`None`/null for heading legs).
    pub final_position_error_m: Option<f64>,
    /// Distance between the core's position estimate (dead reckoning, corrected by position
    /// fixes when `[plant.position_fix]` enables them) and the true centre of mass when the run
    /// ended, m.
    pub position_estimate_error_m: f64,
    /// The core's 1σ of that estimate when the run ended, m (the x and y σ in quadrature).
    pub position_sigma_m: f64,
    /// Position fixes the core used / refused during the run.
    pub position_fixes_accepted: u32,
    pub position_fixes_rejected: u32,
    /// Length of the true centre-of-mass path during the plan, m.
    pub distance_swum_m: f64,
    /// RMS of the true heading, averaged over one tail beat, minus the core's setpoint, degrees
    /// (see [`beat_average`]: the yaw ripple at the tail frequency is not a heading error).
    pub heading_rmse_deg: f64,
    /// The same with the instantaneous true heading (ripple included), degrees.
    pub heading_rmse_raw_deg: f64,
    /// RMS / max distance of the true centre of mass from the planned path, m, while a leg is
    /// active (0 for heading legs): from the nearer of the active leg and the one before it, as
    /// segments (a turn begun before the corner is off by the corner it cuts). The first leg
    /// starts where the vehicle was when the plan began.
    pub cross_track_rmse_m: f64,
    pub max_cross_track_m: f64,
    /// Fin-drive engagements during the plan.
    pub fin_engagements: u32,
    /// Reversals of the engaged fin drive (port <-> starboard) during the plan.
    pub fin_reversals: u32,
    /// Fraction of the plan's time with the fin drive engaged.
    pub fin_duty: f64,
    /// Electrical energy of both motors during the plan, J.
    pub energy_j: f64,
    /// Faults raised at any time, by name.
    pub faults: Vec<String>,
}

#[derive(Debug, thiserror::Error)]
pub enum MissionRunError {
    #[error(transparent)]
    Setup(#[from] LockstepError),
    #[error("cannot trim the cruise: {0}")]
    Trim(#[from] crate::physics::vehicle::PlantError),
    #[error("the core rejected {what}: {reason}")]
    Rejected { what: &'static str, reason: String },
}

fn accept(what: &'static str, r: Result<(), Rejection>) -> Result<(), MissionRunError> {
    r.map_err(|e| MissionRunError::Rejected {
        what,
        reason: format!("{} ({})", e.message, e.reason.name()),
    })
}

/// Sets the vehicle in a trimmed cruise at `speed_bl_s` and heading `heading_rad`, heading
/// hold, runs the warm-up, and puts the vehicle's centre of mass and the core's dead reckoning
/// at `(x_m, y_m)`. Returns the lockstep ready for a plan.
pub fn start_cruise(
    setup: &LockstepSetup,
    x_m: f64,
    y_m: f64,
    heading_rad: f64,
    speed_bl_s: f64,
) -> Result<Lockstep, MissionRunError> {
    let mut sim = Lockstep::new(setup)?;
    let body_length_m = sim.vehicle().body_length_m();
    sim.vehicle_mut().set_pose(x_m, y_m, heading_rad);
    sim.vehicle_mut().trim_cruise(speed_bl_s * body_length_m)?;
    accept(
        "the cruise speed",
        sim.command(Command::SetSpeed { speed_bl_s }),
    )?;
    accept(
        "the start heading",
        sim.command(Command::SetHeading { heading_rad }),
    )?;
    let steps = (WARM_UP_S / sim.control_dt_s()).round() as usize;
    for _ in 0..steps {
        sim.step();
    }
    // The plan starts at the start position: the warm-up's swim is moved back (the centre of
    // mass, the point the metrics judge, onto it; heading and motion unchanged), and the
    // core's dead reckoning starts there too, as an operator would set it on the vehicle.
    let p = *sim.plant();
    sim.vehicle_mut().set_pose(
        p.x_m + (x_m - p.com_x_m),
        p.y_m + (y_m - p.com_y_m),
        p.heading_rad,
    );
    accept("the start position", sim.set_core_position(x_m, y_m))?;
    Ok(sim)
}

/// Runs `mission` to completion or its time limit; `progress` gets the fraction of the time
/// limit used, about once per simulated second.
pub fn run_mission(
    setup: &LockstepSetup,
    mission: &Mission,
    seed: u64,
    mut progress: impl FnMut(f64),
) -> Result<(MissionReport, Trace), MissionRunError> {
    let mut setup = setup.clone();
    setup.hardware.imu.seed = seed;
    let start = mission.start;
    let mut sim = start_cruise(
        &setup,
        start.x_m,
        start.y_m,
        start.heading_deg.to_radians(),
        mission.speed_bl_s,
    )?;
    let mut trace = Trace {
        park_crank_rad: setup.ngc.fin_drive.park_crank_rad,
        ..Trace::default()
    };
    let mut faults_seen = FaultSet::EMPTY;
    let t0 = sim.time_s();
    let energy0 = sim.plant().electrical_energy_j;
    let engagements0 = sim.output().telemetry.fin_engagements;

    let mut legs: &[scomber_daemon::mission_file::HeadingLeg] = &[];
    let mut waypoints: Vec<Waypoint> = Vec::new();
    match &mission.plan {
        MissionPlan::Waypoints(list) => {
            waypoints = list
                .iter()
                .map(|w| Waypoint {
                    x_m: w.x_m,
                    y_m: w.y_m,
                })
                .collect();
            trace.waypoints = list.iter().map(|w| (w.x_m, w.y_m)).collect();
            accept(
                "the mission",
                sim.command(Command::UploadMission {
                    waypoints: waypoints.clone(),
                }),
            )?;
            accept("mission mode", sim.command(Command::SetMode(Mode::Mission)))?;
        }
        MissionPlan::HeadingLegs(list) => legs = list,
    }
    let mut leg_index = 0usize;
    let mut leg_started_s = t0;
    let mut leg_condition_met_s: Option<f64> = None;
    if let Some(first) = legs.first() {
        accept(
            "a heading leg",
            sim.command(Command::SetHeading {
                heading_rad: first.heading_deg.to_radians(),
            }),
        )?;
    }

    let (mut xt_sq, mut max_xt, mut n, mut engaged) = (0.0, 0.0f64, 0usize, 0usize);
    let mut complete = false;
    let mut next_progress_s = t0;
    // The planned path: from where the vehicle was when the plan began, through the waypoints.
    let path: Vec<(f64, f64)> = std::iter::once((sim.plant().com_x_m, sim.plant().com_y_m))
        .chain(waypoints.iter().map(|w| (w.x_m, w.y_m)))
        .collect();
    let mut n_xt = 0usize;
    let acceptance_m = setup.ngc.guidance.acceptance_radius_m;
    let mut reached_true = 0usize;
    let mut distance_m = 0.0;
    let mut last_pos = (sim.plant().com_x_m, sim.plant().com_y_m);
    let mut reversals = FinReversals::default();
    while sim.time_s() - t0 < mission.time_limit_s {
        let tel = sim.step().telemetry;
        let plant = *sim.plant();
        let now = sim.time_s();
        faults_seen.0 |= tel.faults.0;
        let pos = (plant.com_x_m, plant.com_y_m);
        distance_m += (pos.0 - last_pos.0).hypot(pos.1 - last_pos.1);
        last_pos = pos;
        if let Some(w) = waypoints.get(reached_true)
            && (pos.0 - w.x_m).hypot(pos.1 - w.y_m) <= acceptance_m
        {
            reached_true += 1;
        }
        reversals.observe(tel.fin_engaged, tel.fin_hz_commanded);
        // Off the path: the nearer of the active leg and the one before it, as segments (a
        // turn begun before the corner is off by the corner it cuts, not by the distance to the
        // next leg's line); none once the last waypoint is reached.
        let active = tel.waypoint_index as usize;
        if active < path.len() - 1 {
            let leg = |k: usize| distance_to_segment_m(path[k], path[k + 1], pos);
            let off = if active > 0 {
                leg(active).min(leg(active - 1))
            } else {
                leg(active)
            };
            xt_sq += off * off;
            max_xt = max_xt.max(off);
            n_xt += 1;
        }
        engaged += usize::from(tel.fin_engaged);
        n += 1;
        trace
            .samples
            .push(TraceSample::record(now - t0, &plant, &tel));

        if !waypoints.is_empty() {
            complete = tel.mission_complete;
        } else if let Some(leg) = legs.get(leg_index) {
            let met = match leg.until {
                LegEnd::Reached => {
                    wrap_pi(tel.heading_est_rad - leg.heading_deg.to_radians()).abs()
                        <= leg.tolerance_deg.to_radians()
                }
                LegEnd::Elapsed => true,
            };
            if met && leg_condition_met_s.is_none() {
                leg_condition_met_s = Some(now);
            }
            if let Some(met_at) = leg_condition_met_s
                && now - met_at >= leg.hold_s
                && now - leg_started_s >= leg.hold_s
            {
                leg_index += 1;
                leg_started_s = now;
                leg_condition_met_s = None;
                match legs.get(leg_index) {
                    Some(next) => accept(
                        "a heading leg",
                        sim.command(Command::SetHeading {
                            heading_rad: next.heading_deg.to_radians(),
                        }),
                    )?,
                    None => complete = true,
                }
            }
        }
        if now >= next_progress_s {
            progress(((now - t0) / mission.time_limit_s).min(1.0));
            next_progress_s += 1.0;
        }
        if complete {
            break;
        }
    }
    let tel = sim.output().telemetry;
    trace.wire = sim.wire_log().to_vec();
    let n_f = n.max(1) as f64;
    let (heading_rmse_deg, heading_rmse_raw_deg) = heading_rmse_deg(&trace, sim.control_dt_s());
    let report = MissionReport {
        mission: mission.name.clone(),
        seed,
        mission_complete: complete,
        sim_time_s: sim.time_s() - t0,
        wall_time_s: 0.0,
        waypoints_reached: if waypoints.is_empty() {
            0
        } else if complete {
            waypoints.len() as u32
        } else {
            tel.waypoint_index
        },
        waypoints_total: waypoints.len() as u32,
        waypoints_reached_true: reached_true as u32,
        final_position_error_m: waypoints
            .last()
            .map(|w| (last_pos.0 - w.x_m).hypot(last_pos.1 - w.y_m)),
        position_estimate_error_m: (tel.x_m - last_pos.0).hypot(tel.y_m - last_pos.1),
        position_sigma_m: tel.position_sigma_x_m.hypot(tel.position_sigma_y_m),
        position_fixes_accepted: tel.position_fixes_accepted,
        position_fixes_rejected: tel.position_fixes_rejected,
        distance_swum_m: distance_m,
        heading_rmse_deg,
        heading_rmse_raw_deg,
        cross_track_rmse_m: (xt_sq / n_xt.max(1) as f64).sqrt(),
        max_cross_track_m: max_xt,
        fin_engagements: tel.fin_engagements - engagements0,
        fin_reversals: reversals.count,
        fin_duty: engaged as f64 / n_f,
        energy_j: sim.plant().electrical_energy_j - energy0,
        faults: faults_seen.iter().map(|f| f.name().to_string()).collect(),
    };
    Ok((report, trace))
}

/// Counts reversals of the engaged fin drive: the commanded crank frequency changing sign while
/// the drive stays engaged (an idle 0 Hz in between does not end a direction; a release does).
#[derive(Debug, Clone, Copy, Default)]
pub struct FinReversals {
    last_sign: f64,
    pub count: u32,
}

impl FinReversals {
    pub fn observe(&mut self, engaged: bool, fin_hz_signed: f64) {
        if !engaged {
            self.last_sign = 0.0;
            return;
        }
        if fin_hz_signed != 0.0 {
            let sign = fin_hz_signed.signum();
            if self.last_sign != 0.0 && sign != self.last_sign {
                self.count += 1;
            }
            self.last_sign = sign;
        }
    }
}

/// RMS heading error over the trace, tail-beat averaged and raw, degrees.
fn heading_rmse_deg(trace: &Trace, dt_s: f64) -> (f64, f64) {
    let s = &trace.samples;
    if s.is_empty() {
        return (0.0, 0.0);
    }
    let mean_tail_hz = s.iter().map(|x| x.true_tail_hz).sum::<f64>() / s.len() as f64;
    let headings: Vec<f64> = s.iter().map(|x| x.heading_rad).collect();
    let averaged = beat_average(&headings, beat_window(mean_tail_hz, dt_s));
    let (mut sq, mut raw_sq, mut n) = (0.0, 0.0, 0usize);
    for (x, avg) in s.iter().zip(&averaged) {
        if x.heading_setpoint_rad.is_finite() {
            sq += wrap_pi(avg - x.heading_setpoint_rad).powi(2);
            raw_sq += wrap_pi(x.heading_rad - x.heading_setpoint_rad).powi(2);
            n += 1;
        }
    }
    let n = n.max(1) as f64;
    (
        (sq / n).sqrt().to_degrees(),
        (raw_sq / n).sqrt().to_degrees(),
    )
}

/// Distance of `p` from the segment from `a` to `b`, m.
pub fn distance_to_segment_m(a: (f64, f64), b: (f64, f64), p: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 < 1e-18 {
        0.0
    } else {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    };
    (p.0 - (a.0 + t * dx)).hypot(p.1 - (a.1 + t * dy))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_to_a_segment_is_lateral_beside_it_and_to_the_nearer_end_beyond() {
        let d = |p| distance_to_segment_m((0.0, 0.0), (10.0, 0.0), p);
        assert!((d((3.0, 2.0)) - 2.0).abs() < 1e-12);
        assert!((d((3.0, -1.5)) - 1.5).abs() < 1e-12);
        assert!((d((13.0, 4.0)) - 5.0).abs() < 1e-12);
        assert!((d((-3.0, -4.0)) - 5.0).abs() < 1e-12);
        assert!((distance_to_segment_m((1.0, 1.0), (1.0, 1.0), (4.0, 5.0)) - 5.0).abs() < 1e-12);
    }
}
