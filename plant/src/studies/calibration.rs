//! Measurements of the plant for the controller (the maps in configs/ngc.toml are written by
//! [`crate::studies::ngc_maps`] from the sweep and [`cruise_tail_hz`]; on the vehicle the same
//! quantities come from trials), and the one calibrated scalar of the plant itself.
//!
//! Everything is measured the way the controller experiences it: the tail at the constant
//! frequency that trims straight cruise at the speed ([`Vehicle::trim_cruise`], paper Eq. 12/13
//! thrust–drag balance), the fin crank at a constant frequency (the speed loop's job), the
//! heading judged on whole tail beats (the ripple is not a turn).
//! - [`cruise_tail_hz`]: tail Hz that trims straight cruise at each speed (cruise map and its
//!   inverse, the tail map).
//! - [`steady_turn_rate_rad_s`]: the steady yaw rate with the fins at `motor_hz` and the tail
//!   held at the cruise trim (manoeuvring map). Unlike the Table 3 sweep (plant/src/studies/sweep.rs)
//!   the tail is not re-trimmed to hold the speed in the turn: the daemon holds the tail
//!   frequency, and indexes the map by the speed of that tail frequency.
//! - [`yaw_accel_rad_s2`]: the mean yaw acceleration over the first `window_s` of a turn from
//!   straight cruise, fin-induced part only (the straight run's heading is subtracted).
//! - [`crank_hz_per_duty`]: mean crank frequency per duty of a gearmotor under its real load.
//! - [`motor_cruise`], [`motor_cruise_at`]: straight cruise in lockstep, the tail gearmotor
//!   under the core's speed loop (what the cruise map should be on this plant; printed, not
//!   written: `ngc_maps` says why).
//! - [`fin_reversal`]: the fin gearmotor reversed from a steady turn in lockstep (the core's
//!   speed loop): how long the crank takes to reverse (the motor's part of the heading
//!   controller's `brake_lead_s`; `configs/ngc.toml` says why the plan counts on less), how
//!   far the turn runs on, and the turn rate the motor-driven crank makes against the ideal
//!   constant crank rate the manoeuvring map and `min_time_s` assume.
//! - [`step_sideslip_gain_s`], [`sway_decay_m`]: the dead reckoning's sideslip
//!   (`[ngc.sideslip]`): the lateral drift of a lockstep heading step per radian and per m/s,
//!   and the distance over which the sway decays after a turn.

use std::f64::consts::TAU;

use crate::physics::params::VehicleParams;

/// The one cell of Table 3 the paper gives: 1 Hz, 0.25 BL/s → 3.15 BL.
pub const CALIBRATION_CELL: (f64, f64) = (1.0, 0.25);
/// The paper's radius at [`CALIBRATION_CELL`] (BL).
pub const CALIBRATION_RADIUS_BL: f64 = 3.15;

/// The one parameter calibrated on [`CALIBRATION_CELL`]: its key in `configs/vehicle.toml`
/// and how to read and set it. Shipped: the forebody radius R of Table 2's cylinder (the paper
/// gives no diameter: the least certain body parameter; reasons and range in
/// `configs/vehicle.toml`).
pub struct CalibratedScalar {
    /// `section.key` in `configs/vehicle.toml`.
    pub key: &'static str,
    pub get: fn(&VehicleParams) -> f64,
    pub set: fn(&mut VehicleParams, f64),
}

impl CalibratedScalar {
    /// The scalar calibrated in the shipped `configs/vehicle.toml`.
    pub fn shipped() -> Self {
        CalibratedScalar {
            key: "body.forebody_radius_m",
            get: |p| p.body.forebody_radius_m,
            set: |p, k| p.body.forebody_radius_m = k,
        }
    }
}
use crate::lockstep::{Lockstep, LockstepSetup};
use crate::physics::vehicle::{FinDriveMode, PlantError, PlantInput, TailDriveMode, Vehicle};
use crate::studies::mission_run::{MissionRunError, start_cruise};
use scomber_daemon::ngc::Command;

/// A vehicle in trimmed straight cruise at `speed_m_s`, tail at constant frequency, fins
/// parked (prescribed crank rate 0). Returns it and the trimmed tail frequency, Hz.
pub fn cruising(params: &VehicleParams, speed_m_s: f64) -> Result<(Vehicle, f64), PlantError> {
    let mut v = Vehicle::new(params)?;
    v.set_fin_mode(FinDriveMode::ConstantCrankRate {
        crank_rate_rad_s: 0.0,
    });
    v.set_tail_mode(TailDriveMode::ConstantFrequency { tail_hz: 1.0 });
    let tail_hz = v.trim_cruise(speed_m_s)?;
    Ok((v, tail_hz))
}

/// Tail-beat frequency (Hz) of straight cruise at `speed_m_s`.
pub fn cruise_tail_hz(params: &VehicleParams, speed_m_s: f64) -> Result<f64, PlantError> {
    cruising(params, speed_m_s).map(|(_, f)| f)
}

/// Heading (rad, unwrapped) after running `v` for whole tail beats covering `duration_s`,
/// and the run's exact length, s.
fn run_for(v: &mut Vehicle, duration_s: f64) {
    let dt = v.step_size_s();
    let none = PlantInput::default();
    let steps = (duration_s / dt).round().max(1.0) as usize;
    for _ in 0..steps {
        v.step(&none, dt);
    }
}

/// Mean of the heading over the last whole tail beat of a run, rad.
fn beat_mean_heading(v: &mut Vehicle, tail_hz: f64) -> f64 {
    let dt = v.step_size_s();
    let n = ((1.0 / tail_hz) / dt).round().max(1.0) as usize;
    let none = PlantInput::default();
    let mut sum = 0.0;
    for _ in 0..n {
        v.step(&none, dt);
        sum += v.state().heading_rad;
    }
    sum / n as f64
}

/// A vehicle turning steadily: trimmed cruise at `speed_m_s`, the tail held at that trim (as the
/// daemon holds it), the fin crank at `motor_hz` for `settle_s`. Returns it and the tail Hz.
fn settled_turn(
    params: &VehicleParams,
    motor_hz: f64,
    speed_m_s: f64,
    settle_s: f64,
) -> Result<(Vehicle, f64), PlantError> {
    let (mut v, tail_hz) = cruising(params, speed_m_s)?;
    v.set_fin_mode(FinDriveMode::ConstantCrankRate {
        crank_rate_rad_s: TAU * motor_hz,
    });
    run_for(&mut v, settle_s);
    Ok((v, tail_hz))
}

/// Steady yaw rate (rad/s, magnitude) at fin crank `motor_hz` from trimmed cruise at
/// `speed_m_s`, tail held at the trim: after `settle_s`, the beat-averaged heading change over
/// `measure_s`.
pub fn steady_turn_rate_rad_s(
    params: &VehicleParams,
    motor_hz: f64,
    speed_m_s: f64,
    settle_s: f64,
    measure_s: f64,
) -> Result<f64, PlantError> {
    let (mut v, tail_hz) = settled_turn(params, motor_hz, speed_m_s, settle_s)?;
    let t0 = v.state().time_s;
    let h0 = beat_mean_heading(&mut v, tail_hz);
    run_for(&mut v, measure_s);
    let h1 = beat_mean_heading(&mut v, tail_hz);
    let t1 = v.state().time_s;
    Ok((h1 - h0).abs() / (t1 - t0 - 0.0).max(1e-9))
}

/// Mean surge speed (m/s) in a steady turn at constant fin-motor frequency `motor_hz` from a
/// trimmed cruise at `speed_m_s`, the tail held at its cruise trim (as the daemon does): the
/// fins' drag slows the fish in a turn, which the daemon's dead reckoning must know.
pub fn steady_turn_speed_m_s(
    params: &VehicleParams,
    motor_hz: f64,
    speed_m_s: f64,
    settle_s: f64,
    measure_s: f64,
) -> Result<f64, PlantError> {
    let (mut v, _) = settled_turn(params, motor_hz, speed_m_s, settle_s)?;
    let dt = v.step_size_s();
    let none = PlantInput::default();
    let (mut sum, mut n) = (0.0, 0usize);
    let t_end = v.state().time_s + measure_s;
    while v.state().time_s < t_end {
        v.step(&none, dt);
        sum += v.state().surge_m_s;
        n += 1;
    }
    Ok(sum / n.max(1) as f64)
}

/// The sway decay after a steady turn, for the dead reckoning's sideslip (`[ngc.sideslip]
/// lag_m`): trimmed cruise at `speed_m_s` (tail held at its trim), the fins at `motor_hz` for
/// `settle_s`, then parked for `decay_s`. Returns the area under the sway over the sway at the
/// release (a first-order lag's time constant), times the mean surge: the distance swum over
/// which the sway decays by e, m.
pub fn sway_decay_m(
    params: &VehicleParams,
    motor_hz: f64,
    speed_m_s: f64,
    settle_s: f64,
    decay_s: f64,
) -> Result<f64, PlantError> {
    let (mut v, tail_hz) = settled_turn(params, motor_hz, speed_m_s, settle_s)?;
    let dt = v.step_size_s();
    let none = PlantInput::default();
    // The sway at the release: its mean over the turn's last beat (the ripple averaged out).
    let beat = ((1.0 / tail_hz) / dt).round().max(1.0) as usize;
    let mut start = 0.0;
    for _ in 0..beat {
        v.step(&none, dt);
        start += v.state().sway_m_s / beat as f64;
    }
    v.set_fin_mode(FinDriveMode::ConstantCrankRate {
        crank_rate_rad_s: 0.0,
    });
    let (mut area, mut surge, mut n) = (0.0, 0.0, 0usize);
    for _ in 0..((decay_s / dt).round() as usize).div_ceil(beat) * beat {
        v.step(&none, dt);
        area += v.state().sway_m_s * dt;
        surge += v.state().surge_m_s;
        n += 1;
    }
    Ok(area / start * surge / n.max(1) as f64)
}

/// The lateral drift of a heading step in lockstep, for the dead reckoning's sideslip
/// (`[ngc.sideslip] gain_s`): from cruise at `speed_bl_s` (heading hold), a step of
/// `heading_deg`, then `run_s` of the whole response; `-∫ v dt / (u Δψ)`, the sway integrated
/// over the run over the mean surge and the heading change, s.
pub fn step_sideslip_gain_s(
    setup: &LockstepSetup,
    speed_bl_s: f64,
    heading_deg: f64,
    run_s: f64,
) -> Result<f64, MissionRunError> {
    let mut sim = start_cruise(setup, 0.0, 0.0, 0.0, speed_bl_s)?;
    let psi0 = sim.plant().heading_rad;
    sim.command(Command::SetHeading {
        heading_rad: heading_deg.to_radians(),
    })
    .map_err(|e| MissionRunError::Rejected {
        what: "the step",
        reason: e.message,
    })?;
    let dt = sim.control_dt_s();
    let (mut area, mut surge, mut n) = (0.0, 0.0, 0usize);
    for _ in 0..(run_s / dt).round() as usize {
        sim.step();
        area += sim.plant().sway_m_s * dt;
        surge += sim.plant().surge_m_s;
        n += 1;
    }
    let u = surge / n.max(1) as f64;
    Ok(-area / (u * (sim.plant().heading_rad - psi0)))
}

/// Mean yaw acceleration (rad/s²) in the first `window_s` of a turn at `motor_hz` from
/// trimmed cruise at `speed_m_s`: `2 Δψ / T²`, Δψ the heading difference to the same run
/// without fins (which cancels the tail's ripple exactly).
pub fn yaw_accel_rad_s2(
    params: &VehicleParams,
    motor_hz: f64,
    speed_m_s: f64,
    window_s: f64,
) -> Result<f64, PlantError> {
    let (straight, _) = cruising(params, speed_m_s)?;
    let mut turning = straight.clone();
    let mut straight = straight;
    turning.set_fin_mode(FinDriveMode::ConstantCrankRate {
        crank_rate_rad_s: TAU * motor_hz,
    });
    run_for(&mut straight, window_s);
    run_for(&mut turning, window_s);
    let d = turning.state().heading_rad - straight.state().heading_rad;
    Ok(2.0 * d.abs() / (window_s * window_s))
}

/// Which gearmotor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    Fin,
    Tail,
}

/// Mean crank frequency per unit duty (Hz) of a gearmotor driving its real load at `duty`,
/// from trimmed cruise at `speed_m_s` (the other drive at its cruise state: tail at the trim,
/// fins parked), measured over `measure_s` after `settle_s`.
pub fn crank_hz_per_duty(
    params: &VehicleParams,
    channel: Channel,
    duty: f64,
    speed_m_s: f64,
    settle_s: f64,
    measure_s: f64,
) -> Result<f64, PlantError> {
    let (mut v, _) = cruising(params, speed_m_s)?;
    let input = match channel {
        Channel::Fin => {
            v.set_fin_mode(FinDriveMode::Motor);
            PlantInput {
                fin_duty: duty,
                tail_duty: 0.0,
            }
        }
        Channel::Tail => {
            v.set_tail_mode(TailDriveMode::Motor);
            PlantInput {
                fin_duty: 0.0,
                tail_duty: duty,
            }
        }
    };
    let dt = v.step_size_s();
    let angle = |v: &Vehicle| match channel {
        Channel::Fin => v.state().fin_crank_rad,
        Channel::Tail => v.state().tail_crank_rad,
    };
    for _ in 0..(settle_s / dt).round() as usize {
        v.step(&input, dt);
    }
    let (a0, t0) = (angle(&v), v.state().time_s);
    for _ in 0..(measure_s / dt).round().max(1.0) as usize {
        v.step(&input, dt);
    }
    let hz = (angle(&v) - a0) / TAU / (v.state().time_s - t0);
    Ok(hz / duty)
}

/// Straight cruise as the daemon swims it, measured in lockstep (the control core, the link,
/// the emulated driver and the plant): the tail gearmotor under the core's tail speed loop at a
/// constant setpoint, the fins parked (manual drive, fin 0 Hz).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorCruise {
    /// The tail speed loop's setpoint, Hz.
    pub setpoint_hz: f64,
    /// Mean tail crank frequency over the measured beats (the truth; the encoder reports it on
    /// average), Hz.
    pub tail_hz: f64,
    /// Mean speed of the centre of mass over the measured beats (displacement over time), m/s.
    pub speed_m_s: f64,
}

/// Seconds of lockstep cruise before [`motor_cruise`] measures: the tail's speed loop settles in
/// ~1 s, the surge from the constant-frequency trim to the motor-driven speed within 0.05 %
/// (measured: 20 s and 80 s of settling give speeds within 0.04 % at 0.05 m/s, 0.001 % at
/// 0.2 and 0.8 m/s).
pub const MOTOR_CRUISE_SETTLE_S: f64 = 20.0;
/// Seconds of lockstep cruise [`motor_cruise`] averages over (whole tail beats).
pub const MOTOR_CRUISE_MEASURE_S: f64 = 20.0;

/// Straight lockstep cruise from the constant-frequency trim at `start_speed_m_s`, the tail
/// speed loop at `setpoint_hz`: after `settle_s`, the means over the whole tail beats that fit
/// in `measure_s`.
pub fn motor_cruise(
    setup: &LockstepSetup,
    start_speed_m_s: f64,
    setpoint_hz: f64,
    settle_s: f64,
    measure_s: f64,
) -> Result<MotorCruise, MissionRunError> {
    let mut sim = Lockstep::new(setup)?;
    sim.vehicle_mut().trim_cruise(start_speed_m_s)?;
    sim.command(Command::Manual {
        fin_hz_signed: 0.0,
        tail_hz: setpoint_hz,
    })
    .map_err(|e| MissionRunError::Rejected {
        what: "the manual tail frequency",
        reason: e.message,
    })?;
    let dt = sim.control_dt_s();
    for _ in 0..(settle_s / dt).round() as usize {
        sim.step();
    }
    let beats = (measure_s * setpoint_hz).round().max(1.0);
    let steps = (beats / setpoint_hz / dt).round().max(1.0) as usize;
    let p0 = *sim.plant();
    for _ in 0..steps {
        sim.step();
    }
    let p1 = *sim.plant();
    let elapsed_s = (p1.time_s - p0.time_s).max(1e-9);
    Ok(MotorCruise {
        setpoint_hz,
        tail_hz: (p1.tail_crank_rad - p0.tail_crank_rad) / TAU / elapsed_s,
        speed_m_s: (p1.com_x_m - p0.com_x_m).hypot(p1.com_y_m - p0.com_y_m) / elapsed_s,
    })
}

/// The tail setpoint that cruises at `speed_m_s` in lockstep ([`motor_cruise`]), from the
/// constant-frequency trim ([`cruise_tail_hz`]) by fixed-point steps on the speed ratio (speed
/// is nearly proportional to tail frequency, Eq. 12/13), to 0.1 % of the speed.
pub fn motor_cruise_at(
    setup: &LockstepSetup,
    speed_m_s: f64,
) -> Result<MotorCruise, MissionRunError> {
    let mut f = cruise_tail_hz(&setup.vehicle, speed_m_s)?;
    let mut best: Option<MotorCruise> = None;
    for _ in 0..6 {
        let c = motor_cruise(
            setup,
            speed_m_s,
            f,
            MOTOR_CRUISE_SETTLE_S,
            MOTOR_CRUISE_MEASURE_S,
        )?;
        let off = |c: &MotorCruise| (c.speed_m_s / speed_m_s - 1.0).abs();
        if best.is_none_or(|b| off(&c) < off(&b)) {
            best = Some(c);
        }
        if off(&c) < 1e-3 || c.speed_m_s <= 0.0 {
            break;
        }
        f *= speed_m_s / c.speed_m_s;
    }
    best.ok_or(MissionRunError::Rejected {
        what: "the cruise",
        reason: "no run".to_string(),
    })
}

/// The fin drive reversed from a steady turn, in lockstep ([`fin_reversal`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FinReversal {
    /// Time from the reversal command to the crank's rate crossing zero, s (mean).
    pub zero_s: f64,
    /// Time from the command to the crank first reaching 90 % of the reversed frequency, s.
    pub full_s: f64,
    /// Heading turned from the reversal command until the turn stops (the tail-beat centred
    /// average of the yaw rate crosses zero; the heading there, beat-averaged), rad (mean).
    pub stop_rad: f64,
    /// Mean yaw rate of the motor-driven turn before the reversal, rad/s.
    pub motor_rate_rad_s: f64,
    /// Mean yaw rate of the same turn with the crank rate prescribed at the frequency (what the
    /// manoeuvring map and `min_time_s` assume), from the same state, rad/s.
    pub ideal_rate_rad_s: f64,
}

impl FinReversal {
    /// The motor's reversal lead, s: until the crank passes zero the fins still
    /// turn the fish on; from there the reversed moment (about the blade speed squared, paper
    /// Eq. 14) grows with the crank's rate, so of a ramp of length `T` to full reverse it
    /// misses about `2 T / 3` against an instant reversal.
    pub fn lead_s(&self) -> f64 {
        self.zero_s + 2.0 / 3.0 * (self.full_s - self.zero_s).max(0.0)
    }
}

/// The fin gearmotor reversed in lockstep (the core's speed loop, Manual drive): cruise at
/// `speed_bl_s` with the tail at the core's setpoint, the fins at `max_hz` for `turn_s`, then
/// `-max_hz`; means over `phases` reversal moments spread over one tail beat (the load, and so
/// the crank's speed, varies over the stroke). The turn rates are over the last `turn_s / 2`
/// before the reversal, whole beats of the tail: the motor-driven crank's, and the ideal
/// crank's (prescribed rate, tail at the same frequency) from the same state, after as long
/// again to settle.
pub fn fin_reversal(
    setup: &LockstepSetup,
    speed_bl_s: f64,
    max_hz: f64,
    turn_s: f64,
    phases: usize,
) -> Result<FinReversal, MissionRunError> {
    let manual = |sim: &mut Lockstep, fin_hz_signed: f64, tail_hz: f64| {
        sim.command(Command::Manual {
            fin_hz_signed,
            tail_hz,
        })
        .map_err(|e| MissionRunError::Rejected {
            what: "the manual fin frequency",
            reason: e.message,
        })
    };
    let phases = phases.max(1);
    let mut sum = FinReversal {
        zero_s: 0.0,
        full_s: 0.0,
        stop_rad: 0.0,
        motor_rate_rad_s: 0.0,
        ideal_rate_rad_s: 0.0,
    };
    for k in 0..phases {
        let mut sim = start_cruise(setup, 0.0, 0.0, 0.0, speed_bl_s)?;
        let tail_hz = sim.output().telemetry.tail_hz_commanded;
        let dt = sim.control_dt_s();
        let beat_s = 1.0 / tail_hz.max(0.05);
        manual(&mut sim, max_hz, tail_hz)?;
        let half = ((0.5 * turn_s / beat_s).round().max(1.0) * beat_s / dt).round() as usize;
        let offset = (k as f64 / phases as f64 * beat_s / dt).round() as usize;
        for _ in 0..(0.5 * turn_s / dt).round() as usize + offset {
            sim.step();
        }
        // The ideal drive from the same state, over the same whole beats.
        let mut ideal = sim.vehicle().clone();
        ideal.set_tail_mode(TailDriveMode::ConstantFrequency {
            tail_hz: sim.plant().tail_crank_rate_rad_s.abs().max(TAU * 0.05) / TAU,
        });
        ideal.set_fin_mode(FinDriveMode::ConstantCrankRate {
            crank_rate_rad_s: TAU * max_hz,
        });
        let span_s = half as f64 * dt;
        let h0 = sim.plant().heading_rad;
        let mut headings = Vec::new();
        for _ in 0..half {
            sim.step();
            headings.push(sim.plant().heading_rad);
        }
        sum.motor_rate_rad_s += (sim.plant().heading_rad - h0) / span_s;
        run_for(&mut ideal, span_s);
        let h0 = ideal.state().heading_rad;
        run_for(&mut ideal, span_s);
        sum.ideal_rate_rad_s += (ideal.state().heading_rad - h0) / span_s;
        manual(&mut sim, -max_hz, tail_hz)?;
        let at_reversal = headings.len();
        let h_reversal = sim.plant().heading_rad;
        let (mut zero, mut full) = (None, None);
        let mut t = 0.0;
        while t < 5.0 + beat_s {
            sim.step();
            headings.push(sim.plant().heading_rad);
            t += dt;
            let crank_hz = sim.plant().fin_crank_rate_rad_s / TAU;
            if zero.is_none() && crank_hz <= 0.0 {
                zero = Some(t);
            }
            if full.is_none() && crank_hz <= -0.9 * max_hz {
                full = Some(t);
            }
        }
        // The stop: where the rate averaged over the beat centred on it crosses zero.
        let w = ((beat_s / dt).round() as usize / 2).max(1);
        let stop = (at_reversal.max(w)..headings.len().saturating_sub(w))
            .find(|&c| headings[c + w] <= headings[c - w])
            .map_or(h_reversal, |c| {
                headings[c - w..=c + w].iter().sum::<f64>() / (2 * w + 1) as f64
            });
        sum.stop_rad += stop - h_reversal;
        sum.zero_s += zero.unwrap_or(t);
        sum.full_s += full.unwrap_or(t);
    }
    let n = phases as f64;
    Ok(FinReversal {
        zero_s: sum.zero_s / n,
        full_s: sum.full_s / n,
        stop_rad: sum.stop_rad / n,
        motor_rate_rad_s: sum.motor_rate_rad_s / n,
        ideal_rate_rad_s: sum.ideal_rate_rad_s / n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::params::VehicleParams;
    use std::path::PathBuf;

    fn params() -> VehicleParams {
        let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs/vehicle.toml");
        VehicleParams::load(&p).unwrap_or_else(|e| panic!("{e}"))
    }

    fn setup() -> LockstepSetup {
        let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs/sim.toml");
        crate::sim_config::SimConfig::load(&p)
            .unwrap_or_else(|e| panic!("{e}"))
            .lockstep_setup()
    }

    /// The motor-driven tail (crank speed varying within the beat under its load) swims slower
    /// than the constant-frequency tail at the same mean frequency, and the search finds the
    /// setpoint that swims the speed.
    #[test]
    fn the_motor_driven_tail_needs_a_higher_mean_frequency_for_the_same_speed() {
        let setup = setup();
        let trim = cruise_tail_hz(&setup.vehicle, 0.2).unwrap();
        let same = motor_cruise(&setup, 0.2, trim, 20.0, 10.0).unwrap();
        assert!((same.tail_hz / trim - 1.0).abs() < 1e-3, "{same:?}");
        assert!(same.speed_m_s < 0.99 * 0.2, "{same:?}");
        let found = motor_cruise_at(&setup, 0.2).unwrap();
        assert!((found.speed_m_s / 0.2 - 1.0).abs() < 1e-3, "{found:?}");
        assert!(found.tail_hz > 1.01 * trim, "{found:?} vs {trim}");
    }

    /// Turning to port the body slips to starboard (positive gain), for some metres after.
    #[test]
    fn the_motor_driven_crank_turns_slower_than_the_ideal_and_reverses_in_a_fraction_of_a_second() {
        let setup = setup();
        for speed in [0.125, 0.25, 0.5, 1.0] {
            let r = fin_reversal(&setup, speed, 3.0, 20.0, 8).unwrap();
            println!("{speed} BL/s: {r:?}, lead {:.3} s", r.lead_s());
            let ratio = r.motor_rate_rad_s / r.ideal_rate_rad_s;
            assert!(r.ideal_rate_rad_s > 0.1, "{r:?}");
            assert!((0.5..0.95).contains(&ratio), "motor / ideal {ratio:.2}");
            assert!(
                0.0 < r.zero_s && r.zero_s < r.full_s && r.full_s < 1.0,
                "{r:?}"
            );
            assert!(r.zero_s < r.lead_s() && r.lead_s() < r.full_s, "{r:?}");
            // Stopped within a few degrees: short of the 5 deg band.
            assert!((0.0..5f64.to_radians()).contains(&r.stop_rad), "{r:?}");
        }
    }

    #[test]
    fn a_turn_slips_outwards_and_the_slip_decays_over_metres() {
        let setup = setup();
        for deg in [90.0, -90.0] {
            let g = step_sideslip_gain_s(&setup, 0.25, deg, 40.0).unwrap();
            assert!(g > 0.5 && g < 5.0, "{deg}: {g}");
        }
        let lag = sway_decay_m(&setup.vehicle, 2.0, 0.2, 20.0, 40.0).unwrap();
        assert!(lag > 0.3 && lag < 5.0, "{lag}");
    }

    #[test]
    fn faster_fins_turn_faster_and_the_turn_starts_with_a_positive_acceleration() {
        let p = params();
        let v = 0.2;
        let slow = steady_turn_rate_rad_s(&p, 1.0, v, 6.0, 4.0).unwrap();
        let fast = steady_turn_rate_rad_s(&p, 3.0, v, 6.0, 4.0).unwrap();
        assert!(slow > 0.01 && fast > 1.5 * slow, "slow {slow} fast {fast}");
        let a = yaw_accel_rad_s2(&p, 3.0, v, 1.0).unwrap();
        assert!(a > 0.05 && a < 5.0, "{a}");
        let f1 = cruise_tail_hz(&p, 0.1).unwrap();
        let f2 = cruise_tail_hz(&p, 0.2).unwrap();
        assert!(f2 > 1.5 * f1, "{f1} {f2}");
    }
}
