//! Guidance: line-of-sight (LOS) waypoint following.
//!
//! Each leg runs from the previous waypoint (the vehicle's position when the mission started,
//! for the first leg) to the active waypoint. With leg angle `alpha`, along-track distance `s`
//! and cross-track error `e` (positive to port of the leg), the lookahead-based LOS law is
//! `psi_d = alpha + atan2(-e, Delta)` (Fossen, *Handbook of Marine Craft Hydrodynamics and
//! Motion Control*, §12.4). The active waypoint switches when the vehicle is within the
//! acceptance radius, or has passed the end of the leg (`s >= leg length`).

use super::config::GuidanceConfig;
use super::mission::Waypoint;

/// Heading command of one guidance step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LosOutput {
    /// Desired heading, rad.
    pub heading_rad: f64,
    /// Cross-track error of the active leg, m (positive: vehicle to port of the leg).
    pub cross_track_m: f64,
    /// Angle of the active leg, rad.
    pub leg_rad: f64,
}

/// Progress along a mission.
#[derive(Debug, Clone, Default)]
pub struct LosGuidance {
    /// Index of the active waypoint.
    pub index: usize,
    /// Start of the active leg, m.
    pub leg_start: Option<Waypoint>,
    /// All waypoints reached.
    pub complete: bool,
    last_leg_rad: f64,
}

impl LosGuidance {
    /// Start a mission from position `(x_m, y_m)`.
    pub fn start(x_m: f64, y_m: f64) -> LosGuidance {
        LosGuidance {
            index: 0,
            leg_start: Some(Waypoint { x_m, y_m }),
            complete: false,
            last_leg_rad: 0.0,
        }
    }

    /// Angle of the last leg flown, rad (for a hold-heading end of mission).
    pub fn last_leg_rad(&self) -> f64 {
        self.last_leg_rad
    }

    /// One step at position `(x_m, y_m)`. Returns `None` once the mission is complete.
    pub fn step(
        &mut self,
        cfg: &GuidanceConfig,
        waypoints: &[Waypoint],
        x_m: f64,
        y_m: f64,
    ) -> Option<LosOutput> {
        // Bounded: at most one switch per waypoint per step.
        for _ in 0..=waypoints.len() {
            if self.complete {
                return None;
            }
            let Some(target) = waypoints.get(self.index).copied() else {
                self.complete = true;
                return None;
            };
            let start = self.leg_start.unwrap_or(Waypoint { x_m, y_m });
            let (lx, ly) = (target.x_m - start.x_m, target.y_m - start.y_m);
            let leg_len = lx.hypot(ly);
            let (dx, dy) = (target.x_m - x_m, target.y_m - y_m);
            let dist = dx.hypot(dy);
            let leg_rad = if leg_len > 1e-9 {
                ly.atan2(lx)
            } else {
                dy.atan2(dx)
            };
            let (c, s) = (leg_rad.cos(), leg_rad.sin());
            let (px, py) = (x_m - start.x_m, y_m - start.y_m);
            let along = px * c + py * s;
            let cross = -px * s + py * c;
            let passed = leg_len > 1e-9 && along >= leg_len;
            if dist <= cfg.acceptance_radius_m || passed {
                self.last_leg_rad = leg_rad;
                self.leg_start = Some(target);
                self.index += 1;
                if self.index >= waypoints.len() {
                    self.complete = true;
                    return None;
                }
                continue;
            }
            self.last_leg_rad = leg_rad;
            return Some(LosOutput {
                heading_rad: leg_rad + (-cross).atan2(cfg.lookahead_m),
                cross_track_m: cross,
                leg_rad,
            });
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ngc::config::EndOfMission;
    use std::f64::consts::FRAC_PI_4;

    fn cfg() -> GuidanceConfig {
        GuidanceConfig {
            lookahead_m: 2.0,
            acceptance_radius_m: 0.5,
            end_of_mission: EndOfMission::Idle,
            max_waypoints: 10,
            max_abs_coord_m: 1e3,
        }
    }

    #[test]
    fn los_steers_back_onto_the_leg() {
        let wps = [Waypoint {
            x_m: 10.0,
            y_m: 0.0,
        }];
        let mut g = LosGuidance::start(0.0, 0.0);
        // On the leg: heading along it.
        let o = g.step(&cfg(), &wps, 1.0, 0.0).unwrap();
        assert!(o.heading_rad.abs() < 1e-12);
        // 2 m to port with 2 m lookahead: steer 45 deg to starboard.
        let o = g.step(&cfg(), &wps, 1.0, 2.0).unwrap();
        assert!((o.heading_rad + FRAC_PI_4).abs() < 1e-12);
        assert!((o.cross_track_m - 2.0).abs() < 1e-12);
        let o = g.step(&cfg(), &wps, 1.0, -2.0).unwrap();
        assert!((o.heading_rad - FRAC_PI_4).abs() < 1e-12);
    }

    #[test]
    fn switches_on_acceptance_and_on_passing_and_completes() {
        let wps = [
            Waypoint {
                x_m: 10.0,
                y_m: 0.0,
            },
            Waypoint {
                x_m: 10.0,
                y_m: 10.0,
            },
        ];
        let mut g = LosGuidance::start(0.0, 0.0);
        g.step(&cfg(), &wps, 5.0, 0.0).unwrap();
        assert_eq!(g.index, 0);
        // Within acceptance radius of wp 0: next leg points +y.
        let o = g.step(&cfg(), &wps, 9.7, 0.1).unwrap();
        assert_eq!(g.index, 1);
        assert!(o.leg_rad > 1.5 && o.leg_rad < 1.6);
        // Passing the end of leg 1 far to the side still completes it.
        assert!(g.step(&cfg(), &wps, 13.0, 10.5).is_none());
        assert!(g.complete);
        assert!((g.last_leg_rad() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }
}
