//! Guidance: line-of-sight (LOS) waypoint following.
//!
//! Each leg runs from the previous waypoint (the vehicle's position when the mission started,
//! for the first leg) to the active waypoint. With leg angle `alpha`, along-track distance `s`
//! and cross-track error `e` (positive to port of the leg), the lookahead-based LOS law is
//! `psi_d = alpha + atan2(-e, Delta)` (Fossen, *Handbook of Marine Craft Hydrodynamics and
//! Motion Control*, §12.4). The active waypoint switches when the vehicle is within the
//! acceptance radius, or has passed the end of the leg (`s >= leg length`), or — turning onto
//! a next leg — is within the wheel-over distance of it along the leg: a turn of radius `R`
//! through the course change `dchi` leaves a leg `R tan(|dchi| / 2)` before the corner to
//! arrive tangent to the next leg (Fossen §12.4's switching before the waypoint), plus the
//! distance swum while the turn builds up, `V t_build / 2`. The caller gives that lead
//! ([`TurnLead`]), from the manoeuvring map's radius at the current speed; the last waypoint
//! has no next leg and is reached by its own (smaller) acceptance radius or by passing it.

use super::config::GuidanceConfig;
use super::mission::Waypoint;
use super::table::wrap_pi;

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

/// How early to turn onto the next leg (see the module doc).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TurnLead {
    /// Radius of the turn the vehicle will swim onto the next leg, m (0: no anticipation).
    pub radius_m: f64,
    /// Distance swum while the turn builds up to its rate, m.
    pub build_up_m: f64,
}

impl TurnLead {
    /// Along-track distance before the corner at which to turn through `dchi_rad`, m.
    /// At most the shorter of the two legs' lengths (`max_m`): a U-turn's `tan` is unbounded.
    pub fn wheel_over_m(&self, dchi_rad: f64, max_m: f64) -> f64 {
        if !(self.radius_m.is_finite() && self.radius_m > 0.0 && dchi_rad.is_finite()) {
            return 0.0;
        }
        let half = (0.5 * dchi_rad.abs()).min(1.5);
        let build_up = if self.build_up_m.is_finite() {
            self.build_up_m.max(0.0)
        } else {
            0.0
        };
        (self.radius_m * half.tan() + build_up).min(max_m.max(0.0))
    }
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

    /// One step at position `(x_m, y_m)`, turning onto the next leg `lead` early. Returns
    /// `None` once the mission is complete.
    pub fn step(
        &mut self,
        cfg: &GuidanceConfig,
        waypoints: &[Waypoint],
        x_m: f64,
        y_m: f64,
        lead: TurnLead,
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
            let wheel_over = match waypoints.get(self.index + 1) {
                Some(next) if leg_len > 1e-9 => {
                    let (nx, ny) = (next.x_m - target.x_m, next.y_m - target.y_m);
                    let next_len = nx.hypot(ny);
                    let dchi = wrap_pi(ny.atan2(nx) - leg_rad);
                    next_len > 1e-9
                        && leg_len - along <= lead.wheel_over_m(dchi, leg_len.min(next_len))
                }
                _ => false,
            };
            let radius = if self.index + 1 < waypoints.len() {
                cfg.acceptance_radius_m
            } else {
                cfg.final_acceptance_radius_m
            };
            if dist <= radius || passed || wheel_over {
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

    const NO_LEAD: TurnLead = TurnLead {
        radius_m: 0.0,
        build_up_m: 0.0,
    };

    fn cfg() -> GuidanceConfig {
        GuidanceConfig {
            lookahead_m: 2.0,
            acceptance_radius_m: 0.5,
            final_acceptance_radius_m: 0.2,
            turn_rate_fraction: 0.5,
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
        let o = g.step(&cfg(), &wps, 1.0, 0.0, NO_LEAD).unwrap();
        assert!(o.heading_rad.abs() < 1e-12);
        // 2 m to port with 2 m lookahead: steer 45 deg to starboard.
        let o = g.step(&cfg(), &wps, 1.0, 2.0, NO_LEAD).unwrap();
        assert!((o.heading_rad + FRAC_PI_4).abs() < 1e-12);
        assert!((o.cross_track_m - 2.0).abs() < 1e-12);
        let o = g.step(&cfg(), &wps, 1.0, -2.0, NO_LEAD).unwrap();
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
        g.step(&cfg(), &wps, 5.0, 0.0, NO_LEAD).unwrap();
        assert_eq!(g.index, 0);
        // Within acceptance radius of wp 0: next leg points +y.
        let o = g.step(&cfg(), &wps, 9.7, 0.1, NO_LEAD).unwrap();
        assert_eq!(g.index, 1);
        assert!(o.leg_rad > 1.5 && o.leg_rad < 1.6);
        // Passing the end of leg 1 far to the side still completes it.
        assert!(g.step(&cfg(), &wps, 13.0, 10.5, NO_LEAD).is_none());
        assert!(g.complete);
        assert!((g.last_leg_rad() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn turns_onto_the_next_leg_at_the_wheel_over_distance() {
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
        // A 90 deg turn of radius 2 m leaves the leg 2 tan(45 deg) = 2 m, plus 0.5 m of build-up,
        // before the corner.
        let lead = TurnLead {
            radius_m: 2.0,
            build_up_m: 0.5,
        };
        assert!((lead.wheel_over_m(std::f64::consts::FRAC_PI_2, 100.0) - 2.5).abs() < 1e-12);
        let mut g = LosGuidance::start(0.0, 0.0);
        g.step(&cfg(), &wps, 7.4, 0.0, lead).unwrap();
        assert_eq!(g.index, 0);
        let o = g.step(&cfg(), &wps, 7.6, 0.0, lead).unwrap();
        assert_eq!(g.index, 1);
        assert!((o.leg_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // The last waypoint has no next leg: no anticipation, and only its own smaller
        // acceptance radius (0.2 m here, 0.5 m for the others) ends it.
        assert!(g.step(&cfg(), &wps, 10.0, 7.6, lead).is_some());
        assert!(g.step(&cfg(), &wps, 10.0, 9.6, lead).is_some());
        assert!(g.step(&cfg(), &wps, 10.0, 9.85, lead).is_none());
        // A U-turn's lead is bounded by the legs' length.
        assert_eq!(lead.wheel_over_m(std::f64::consts::PI, 3.0), 3.0);
        assert_eq!(NO_LEAD.wheel_over_m(1.0, 100.0), 0.0);
    }
}
