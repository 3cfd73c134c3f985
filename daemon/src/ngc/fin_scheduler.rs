//! Fin-drive scheduling: when to engage the pectoral-fin drive, at what signed frequency, and
//! how to park it feathered when it is not needed.
//!
//! The fins only help while they beat; a resting fin should be flat (feathered, paper §2.2
//! phase 3: the fin lies in the horizontal plane, the low-drag part of the beat). So:
//! - Engage when |heading error| > `engage_deg`, or when the setpoint itself turns faster than
//!   `release_rate_deg_s` (a shaped reference: the turn begins with it, not 3° behind it);
//!   release when |error| < `release_deg`, |yaw rate| < `release_rate_deg_s` and the setpoint
//!   no longer turns. Both transitions wait `min_dwell_s` after the previous
//!   one: hysteresis plus dwell means the drive never chatters.
//! - Engaged: the motor runs at the demand's sign (direction) and magnitude clamped to
//!   `[min_hz, max_hz]`, the mechanism's design range; a demand below `min_hz / 2` idles the
//!   motor (0 Hz, still engaged) rather than beating.
//! - Released: drive the crank to `park_crank_rad` at a frequency proportional to the angle
//!   left and at most `park_max_hz` (slow approach), then duty 0. Parked is latched until the
//!   crank drifts beyond 3x the tolerance. The way round never sweeps the power stroke when it
//!   can avoid it: the moment acts on the power stroke only (paper §3.2: `C_n` is zero in the
//!   recovery phases 2-4), at any crank speed (Eq. 14's `v²` holds the swimming speed as well
//!   as the blade's, so a slow parking sweep at speed turns the body as much as a beat: 5° at
//!   1 BL/s, re-engaging the drive). With four equal phases and the park angle in the middle
//!   of phase 3, the power stroke is the quarter revolution opposite it. A crank inside it
//!   leaves by the end whose part of the stroke (its fraction of a whole stroke's angle, the
//!   manoeuvring map's `r(f, V) / f` at the parking frequency) leaves the smaller error.
//! - Trim: an error under `engage_deg` would stand, since the smallest correction the fin
//!   makes is one power stroke. Parked, on a setpoint that does not turn, `trim_wait_s` after
//!   the last transition (the coast has died out), an error above `trim_fraction` of one
//!   parking stroke's turn gets exactly one stroke at `park_max_hz` towards the setpoint: it
//!   leaves a smaller error the other way, and below the threshold nothing more is done.

use super::config::{FinDriveConfig, HeadingControlConfig};
use super::table::wrap_pi;
use crate::vocabulary::FinDirection;
use std::f64::consts::TAU;

/// What the fin motor should do this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FinCommand {
    /// Run the speed loop at this signed crank frequency, Hz.
    Run { hz_signed: f64 },
    /// Parked: duty 0, speed loop reset.
    Hold,
}

/// How the heading tracks its setpoint, one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tracking {
    /// Setpoint minus estimate, wrapped, rad.
    pub err_rad: f64,
    /// Estimated yaw rate, rad/s.
    pub rate_rad_s: f64,
    /// The setpoint's own rate, rad/s (a shaped reference's; 0 for a held heading).
    pub setpoint_rate_rad_s: f64,
}

/// The crank and the smallest correction the fin makes, for the trim stroke.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stroke {
    /// Crank angle from the encoder, rad (0 = start of the power stroke), `None` when unknown.
    pub crank_rad: Option<f64>,
    /// Heading one power stroke at `fin_drive.park_max_hz` turns the body, rad (> 0).
    pub turn_rad: f64,
}

/// A trim stroke under way: its direction (+1 forwards, port) and the crank angle left.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Trim {
    sign: f64,
    left_rad: f64,
    last_crank_rad: f64,
}

/// Crank travel of a trim stroke from the park angle, rad: past the power stroke (which
/// ends 5 pi / 4 from it either way) with a margin; parking then finishes the revolution.
const TRIM_TRAVEL_RAD: f64 = 0.75 * TAU;

/// Engagement state of the fin drive.
#[derive(Debug, Clone, Default)]
pub struct FinScheduler {
    engaged: bool,
    since_change_s: f64,
    direction: FinDirection,
    parked: bool,
    engagements: u32,
    trim: Option<Trim>,
}

impl FinScheduler {
    pub fn new() -> FinScheduler {
        FinScheduler {
            since_change_s: f64::INFINITY,
            ..FinScheduler::default()
        }
    }

    pub fn engaged(&self) -> bool {
        self.engaged
    }
    /// Direction of the drive (Parked while disengaged).
    pub fn direction(&self) -> FinDirection {
        if self.engaged {
            self.direction
        } else {
            FinDirection::Parked
        }
    }
    /// Crank at the feathered angle and motor unpowered.
    pub fn parked(&self) -> bool {
        !self.engaged && self.parked
    }
    /// Number of engagements since start.
    pub fn engagements(&self) -> u32 {
        self.engagements
    }

    /// Release at once (mode change, failsafe): no dwell.
    pub fn force_release(&mut self) {
        self.trim = None;
        if self.engaged {
            self.engaged = false;
            self.since_change_s = 0.0;
        }
    }

    /// Decide engagement from the tracking; `demand_hz_signed` is the heading controller's
    /// signed frequency. Returns the signed frequency to run at, or `None` when
    /// disengaged (the caller then parks with [`FinScheduler::park`]).
    ///
    /// Trim: parked on a setpoint that does not turn, `trim_wait_s` after the last transition,
    /// with `trim_fraction` x `stroke.turn_rad` < |error| <= `engage_deg`, the drive engages
    /// for one trim stroke: the crank runs at `park_max_hz` towards the setpoint until past the
    /// power stroke (then [`FinScheduler::park`] finishes the revolution). A larger error or a
    /// turning setpoint hands the engaged drive to the heading controller.
    pub fn schedule(
        &mut self,
        hc: &HeadingControlConfig,
        fd: &FinDriveConfig,
        tracking: Tracking,
        stroke: Stroke,
        demand_hz_signed: f64,
        dt_s: f64,
    ) -> Option<f64> {
        let Tracking {
            err_rad,
            rate_rad_s,
            setpoint_rate_rad_s,
        } = tracking;
        self.since_change_s += dt_s;
        let dwell_ok = self.since_change_s >= hc.min_dwell_s;
        let e = err_rad.abs();
        let setpoint_turns = setpoint_rate_rad_s.abs() > hc.release_rate_deg_s.to_radians();
        let engage_rad = hc.engage_deg.to_radians();
        if let Some(t) = self.trim.as_mut() {
            match stroke.crank_rad {
                Some(c) => {
                    t.left_rad -= wrap_pi(c - t.last_crank_rad).abs();
                    t.last_crank_rad = c;
                }
                None => t.left_rad = 0.0,
            }
            if e > engage_rad || setpoint_turns {
                // The error grew: the heading controller takes over, engaged.
                self.trim = None;
            } else if t.left_rad > 0.0 {
                return Some(t.sign * fd.park_max_hz);
            } else {
                self.trim = None;
                self.engaged = false;
                self.since_change_s = 0.0;
                return None;
            }
        }
        if self.engaged {
            let settled = e < hc.release_deg.to_radians()
                && rate_rad_s.abs() < hc.release_rate_deg_s.to_radians()
                && !setpoint_turns;
            if settled && dwell_ok {
                self.engaged = false;
                self.since_change_s = 0.0;
            }
        } else if let (true, Some(c)) = (
            self.parked
                && !setpoint_turns
                && hc.trim_fraction > 0.0
                && e > hc.trim_fraction * stroke.turn_rad.abs()
                && e <= engage_rad
                && self.since_change_s >= hc.trim_wait_s,
            stroke.crank_rad,
        ) {
            // A standing error one stroke reduces: one revolution towards the setpoint.
            let sign = if err_rad >= 0.0 { 1.0 } else { -1.0 };
            self.engage(sign);
            self.trim = Some(Trim {
                sign,
                left_rad: TRIM_TRAVEL_RAD,
                last_crank_rad: c,
            });
            return Some(sign * fd.park_max_hz);
        } else if (e > engage_rad || setpoint_turns) && dwell_ok {
            // Seed the direction with the turn's sign for a zero demand.
            self.engage(if setpoint_turns {
                setpoint_rate_rad_s
            } else {
                err_rad
            });
        }
        if !self.engaged {
            return None;
        }
        if demand_hz_signed > 0.0 {
            self.direction = FinDirection::Port;
        } else if demand_hz_signed < 0.0 {
            self.direction = FinDirection::Starboard;
        }
        let sign = f64::from(self.direction as i32);
        let f = demand_hz_signed.abs();
        // Below half the mechanism's minimum the motor idles (engaged, crank still): the
        // smallest beat at min_hz is already a sizeable correction.
        if f < 0.5 * fd.min_hz {
            return Some(0.0);
        }
        Some(sign * f.clamp(fd.min_hz, fd.max_hz))
    }

    /// Engages the drive (one engagement more), direction from the sign of `towards` (>= 0:
    /// port).
    fn engage(&mut self, towards: f64) {
        self.engaged = true;
        self.parked = false;
        self.since_change_s = 0.0;
        self.engagements = self.engagements.saturating_add(1);
        self.direction = if towards >= 0.0 {
            FinDirection::Port
        } else {
            FinDirection::Starboard
        };
    }

    /// Parking command from the crank angle (rad), or `Hold` when the crank is unknown. Out
    /// of the power stroke by the end that leaves the smaller heading error, `err_rad`
    /// (setpoint minus heading), with a whole stroke turning the body `stroke_rad` towards
    /// port when run forwards (see the module docs; a zero or non-finite error or stroke:
    /// the shorter way).
    pub fn park(
        &mut self,
        fd: &FinDriveConfig,
        crank_rad: Option<f64>,
        err_rad: f64,
        stroke_rad: f64,
    ) -> FinCommand {
        let Some(crank) = crank_rad else {
            self.parked = false;
            return FinCommand::Hold;
        };
        let err = wrap_pi(fd.park_crank_rad - crank);
        if self.parked && err.abs() <= 3.0 * fd.park_tolerance_rad {
            return FinCommand::Hold;
        }
        if err.abs() <= fd.park_tolerance_rad {
            self.parked = true;
            return FinCommand::Hold;
        }
        self.parked = false;
        // Crank angle ahead of the park angle, [0, 2 pi); the power stroke is [3 pi/4, 5 pi/4].
        let ahead = (crank - fd.park_crank_rad).rem_euclid(TAU);
        let (stroke_start, stroke_end) = (0.375 * TAU, 0.625 * TAU);
        let forward = if ahead > stroke_end {
            true
        } else if ahead < stroke_start {
            false
        } else if err_rad != 0.0 && err_rad.is_finite() && stroke_rad.is_finite() {
            // Forward through the power stroke = positive yaw moment (Port).
            let quarter = 0.25 * TAU;
            let turn_forward = stroke_rad * (stroke_end - ahead) / quarter;
            let turn_backward = -stroke_rad * (ahead - stroke_start) / quarter;
            (err_rad - turn_forward).abs() < (err_rad - turn_backward).abs()
        } else {
            ahead > 0.5 * TAU
        };
        let left_rad = if forward { TAU - ahead } else { -ahead };
        FinCommand::Run {
            hz_signed: (fd.park_gain_hz_per_rad * left_rad).clamp(-fd.park_max_hz, fd.park_max_hz),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ngc::config::ManoeuvringMap;

    fn hc() -> HeadingControlConfig {
        HeadingControlConfig {
            engage_deg: 3.0,
            release_deg: 1.0,
            release_rate_deg_s: 1.0,
            min_dwell_s: 1.0,
            trim_fraction: 0.0,
            trim_wait_s: 0.0,
            rate_gain_hz_per_rad_s: vec![20.0; 2],
            yaw_accel_max_rad_s2: 0.3,
            brake_accel_fraction: vec![0.8; 2],
            brake_lead_s: vec![0.2; 2],
            turn_rate_fraction: 1.0,
            approach_time_s: vec![1.0; 2],
            manoeuvring_map: ManoeuvringMap {
                motor_hz: vec![0.5, 3.0],
                speed_m_s: vec![0.1, 0.8],
                turn_rate_rad_s: vec![vec![0.04, 0.24], vec![0.02, 0.12]],
                turn_speed_factor: vec![vec![1.0; 2], vec![1.0; 2]],
            },
        }
    }
    fn trk(err_rad: f64, rate_rad_s: f64, setpoint_rate_rad_s: f64) -> Tracking {
        Tracking {
            err_rad,
            rate_rad_s,
            setpoint_rate_rad_s,
        }
    }

    fn fd() -> FinDriveConfig {
        FinDriveConfig {
            min_hz: 0.5,
            max_hz: 3.0,
            park_crank_rad: 3.9,
            park_tolerance_rad: 0.05,
            park_max_hz: 0.5,
            park_gain_hz_per_rad: 1.0,
        }
    }

    #[test]
    fn hysteresis_and_dwell_prevent_chatter() {
        let (h, f) = (hc(), fd());
        let mut s = FinScheduler::new();
        let dt = 0.01;
        // 2 deg: inside the engage threshold, stays released.
        assert_eq!(
            s.schedule(&h, &f, trk(2f64.to_radians(), 0.0, 0.0), NO_STROKE, 1.0, dt),
            None
        );
        // 4 deg: engages, frequency clamped up to min_hz, direction from the demand.
        let hz = s
            .schedule(&h, &f, trk(4f64.to_radians(), 0.0, 0.0), NO_STROKE, 0.3, dt)
            .unwrap();
        assert_eq!(hz, 0.5);
        assert_eq!(
            s.schedule(&h, &f, trk(4f64.to_radians(), 0.0, 0.0), NO_STROKE, 0.2, dt),
            Some(0.0)
        );
        assert_eq!(s.direction(), FinDirection::Port);
        assert_eq!(s.engagements(), 1);
        // Settled at once, but the dwell holds it engaged for 1 s.
        let mut released_at = None;
        for k in 0..200 {
            if s.schedule(&h, &f, trk(0.0, 0.0, 0.0), NO_STROKE, -5.0, dt)
                .is_none()
            {
                released_at = Some(k);
                break;
            }
            assert_eq!(s.direction(), FinDirection::Starboard);
        }
        let k = released_at.unwrap();
        assert!((98..=101).contains(&k), "released after {k} steps");
        // Error jumps back: no re-engagement until the dwell has passed again.
        let mut engaged_at = None;
        for k in 0..200 {
            if s.schedule(&h, &f, trk(5f64.to_radians(), 0.0, 0.0), NO_STROKE, 3.5, dt)
                .is_some()
            {
                engaged_at = Some(k);
                break;
            }
        }
        assert!((98..=101).contains(&engaged_at.unwrap()));
        assert_eq!(s.engagements(), 2);
        // Between release and engage thresholds while engaged: stays engaged.
        for _ in 0..300 {
            assert_eq!(
                s.schedule(&h, &f, trk(2f64.to_radians(), 0.0, 0.0), NO_STROKE, 4.0, dt),
                Some(3.0)
            );
        }
    }

    #[test]
    fn a_turning_setpoint_engages_at_once_and_holds_until_it_stops() {
        let (h, f) = (hc(), fd());
        let mut s = FinScheduler::new();
        let dt = 0.01;
        let turning = -2f64.to_radians();
        // No heading error yet, but the reference turns at 2 deg/s to starboard: engaged.
        assert_eq!(
            s.schedule(&h, &f, trk(0.0, 0.0, turning), NO_STROKE, -1.0, dt),
            Some(-1.0)
        );
        assert_eq!(s.direction(), FinDirection::Starboard);
        // On the reference and past the dwell: held while the reference turns...
        for _ in 0..300 {
            assert!(
                s.schedule(&h, &f, trk(0.0, 0.0, turning), NO_STROKE, 0.0, dt)
                    .is_some()
            );
        }
        // ... released once it stops.
        assert_eq!(
            s.schedule(&h, &f, trk(0.0, 0.0, 0.0), NO_STROKE, 0.0, dt),
            None
        );
        assert_eq!(s.engagements(), 1);
    }

    /// Crank unknown: no trim.
    const NO_STROKE: Stroke = Stroke {
        crank_rad: None,
        turn_rad: 0.0,
    };

    #[test]
    fn a_standing_error_gets_one_trim_stroke_towards_the_setpoint_then_parks() {
        let (mut h, f) = (hc(), fd());
        h.trim_fraction = 0.5;
        h.trim_wait_s = 5.0;
        let dt = 0.01;
        // One stroke turns the body 4 deg: trims above 2 deg, engages above 3 deg.
        let turn_rad = 4f64.to_radians();
        let at = |crank: f64| Stroke {
            crank_rad: Some(crank),
            turn_rad,
        };
        let park = f.park_crank_rad;
        let mut s = FinScheduler::new();
        assert_eq!(s.park(&f, Some(park), 0.0, turn_rad), FinCommand::Hold);
        assert!(s.parked());
        let err = -2.5f64.to_radians();
        // At once: a new scheduler is long past any transition.
        let hz = s.schedule(&h, &f, trk(err, 0.0, 0.0), at(park), 3.0, dt);
        // Towards the setpoint (starboard: backwards), at the parking frequency, whatever the
        // heading controller demands; it counts as an engagement.
        assert_eq!(hz, Some(-0.5));
        assert!(s.engaged());
        assert_eq!(s.direction(), FinDirection::Starboard);
        assert_eq!(s.engagements(), 1);
        // Runs until the crank has gone 3/4 of a revolution backwards, through the stroke.
        let mut crank = park;
        let mut steps = 0;
        while let Some(hz) = s.schedule(&h, &f, trk(err, 0.0, 0.0), at(crank), 3.0, dt) {
            assert_eq!(hz, -0.5);
            crank -= TAU * 0.5 * dt;
            steps += 1;
            assert!(steps < 200, "no end");
        }
        let travel = park - crank;
        assert!((0.75 * TAU..0.76 * TAU).contains(&travel), "{travel}");
        assert!(!s.engaged());
        // Parking then goes on backwards (out of the stroke, the rest of the revolution).
        assert!(matches!(
            s.park(&f, Some(crank), err, turn_rad),
            FinCommand::Run { hz_signed } if hz_signed < 0.0
        ));
        // Parked again: no second trim within the wait, nor for an error under the threshold.
        assert_eq!(s.park(&f, Some(park), 0.0, turn_rad), FinCommand::Hold);
        for _ in 0..400 {
            assert_eq!(
                s.schedule(&h, &f, trk(err, 0.0, 0.0), at(park), 3.0, dt),
                None
            );
        }
        let mut quiet = FinScheduler::new();
        quiet.park(&f, Some(park), 0.0, turn_rad);
        let small = 1.5f64.to_radians();
        assert_eq!(
            quiet.schedule(&h, &f, trk(small, 0.0, 0.0), at(park), 3.0, dt),
            None
        );
        // Nor while the setpoint turns (the heading controller engages then), nor with
        // trim_fraction 0.
        let mut off = h.clone();
        off.trim_fraction = 0.0;
        assert_eq!(
            quiet.schedule(&off, &f, trk(-err, 0.0, 0.0), at(park), 3.0, dt),
            None
        );
        // A trim whose error grows past engage_deg is the heading controller's.
        let hz = quiet.schedule(&h, &f, trk(-err, 0.0, 0.0), at(park), 3.0, dt);
        assert_eq!(hz, Some(0.5));
        let big = 4f64.to_radians();
        assert_eq!(
            quiet.schedule(&h, &f, trk(big, 0.0, 0.0), at(park + 0.1), 2.0, dt),
            Some(2.0)
        );
        assert!(quiet.engaged());
    }

    fn park_hz(s: &mut FinScheduler, crank: f64, err_rad: f64) -> f64 {
        // A whole stroke turns the body 0.06 rad.
        match s.park(&fd(), Some(crank), err_rad, 0.06) {
            FinCommand::Run { hz_signed } => hz_signed,
            c => panic!("{c:?}"),
        }
    }

    #[test]
    fn parks_slowly_then_holds() {
        let f = fd();
        let mut s = FinScheduler::new();
        assert!((park_hz(&mut s, 3.0, 0.0) - 0.5).abs() < 1e-12);
        assert!((park_hz(&mut s, 3.8, 0.0) - 0.1).abs() < 1e-9);
        // From just past the park angle, go backwards.
        assert!(park_hz(&mut s, 4.3, 0.0) < 0.0);
        assert_eq!(s.park(&f, Some(3.92), 0.0, 0.06), FinCommand::Hold);
        assert!(s.parked());
        // Small drift inside 3x tolerance stays parked; more re-parks.
        assert_eq!(s.park(&f, Some(3.9 + 0.12), 0.0, 0.06), FinCommand::Hold);
        assert!(matches!(
            s.park(&f, Some(3.9 + 0.2), 0.0, 0.06),
            FinCommand::Run { .. }
        ));
        assert_eq!(s.park(&f, None, 0.0, 0.06), FinCommand::Hold);
        assert!(!s.parked());
    }

    #[test]
    fn parking_does_not_sweep_the_power_stroke_and_leaves_it_towards_the_setpoint() {
        let mut s = FinScheduler::new();
        // Park at 3.9 rad: the power stroke spans 3.9 + [3 pi/4, 5 pi/4] rad, i.e. about
        // [-0.03, 1.54] rad. Before it (5.5 rad: 1.6 rad past the park angle going forwards,
        // the shorter way round going on): backwards, whatever the error.
        assert!(park_hz(&mut s, 5.5, 0.0) < 0.0);
        assert!(park_hz(&mut s, 5.5, 0.1) < 0.0);
        // Past it (2.0 rad): forwards, whatever the error.
        assert!(park_hz(&mut s, 2.0, 0.0) > 0.0);
        assert!(park_hz(&mut s, 2.0, -0.1) > 0.0);
        // Inside it (the start 0.0, the end 1.57 rad), by the end that leaves less error:
        // from 0.5 rad, forwards turns +0.040 rad, backwards -0.020 rad.
        assert!(park_hz(&mut s, 0.5, 0.04) > 0.0);
        assert!(park_hz(&mut s, 0.5, -0.01) < 0.0);
        // A small error towards port: backwards (-0.020 leaves 0.025 off), not the 0.040 rad
        // forwards that would overshoot to -0.035.
        assert!(park_hz(&mut s, 0.5, 0.005) < 0.0);
        assert!(park_hz(&mut s, 1.2, -0.05) < 0.0);
        // No error: the shorter way out (0.5 rad is nearer the start, 1.2 the end).
        assert!(park_hz(&mut s, 0.5, 0.0) < 0.0);
        assert!(park_hz(&mut s, 1.2, 0.0) > 0.0);
    }
}
