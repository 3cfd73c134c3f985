//! Missions: a bounded list of plane waypoints, checked once at upload.
//!
//! The waypoint list is the only allocation the core makes after construction, and it is
//! made when a mission is uploaded (a command), never while stepping.

use super::config::GuidanceConfig;
use crate::vocabulary::RejectReason;

/// A waypoint in the world frame (x east-like, y north-like; plane, z up), m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    pub x_m: f64,
    pub y_m: f64,
}

/// Check a mission against the configured bounds.
pub fn check_mission(
    cfg: &GuidanceConfig,
    waypoints: &[Waypoint],
) -> Result<(), (RejectReason, String)> {
    if waypoints.is_empty() {
        return Err((RejectReason::BadMission, "mission has no waypoints".into()));
    }
    if waypoints.len() > cfg.max_waypoints {
        return Err((
            RejectReason::BadMission,
            format!(
                "mission has {} waypoints, at most {} allowed",
                waypoints.len(),
                cfg.max_waypoints
            ),
        ));
    }
    for (i, w) in waypoints.iter().enumerate() {
        if !w.x_m.is_finite() || !w.y_m.is_finite() {
            return Err((
                RejectReason::NotFinite,
                format!("waypoint {i} = ({}, {}) is not finite", w.x_m, w.y_m),
            ));
        }
        if w.x_m.abs() > cfg.max_abs_coord_m || w.y_m.abs() > cfg.max_abs_coord_m {
            return Err((
                RejectReason::OutOfRange,
                format!(
                    "waypoint {i} = ({}, {}) m outside +-{} m",
                    w.x_m, w.y_m, cfg.max_abs_coord_m
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ngc::config::EndOfMission;

    #[test]
    fn rejects_empty_too_long_nan_and_far() {
        let cfg = GuidanceConfig {
            lookahead_m: 1.0,
            acceptance_radius_m: 0.5,
            final_acceptance_radius_m: 0.2,
            turn_rate_fraction: 0.5,
            end_of_mission: EndOfMission::Idle,
            max_waypoints: 3,
            max_abs_coord_m: 100.0,
        };
        let w = |x, y| Waypoint { x_m: x, y_m: y };
        assert_eq!(
            check_mission(&cfg, &[]).unwrap_err().0,
            RejectReason::BadMission
        );
        assert_eq!(
            check_mission(&cfg, &[w(0., 0.); 4]).unwrap_err().0,
            RejectReason::BadMission
        );
        assert_eq!(
            check_mission(&cfg, &[w(0., f64::NAN)]).unwrap_err().0,
            RejectReason::NotFinite
        );
        assert_eq!(
            check_mission(&cfg, &[w(0., 101.0)]).unwrap_err().0,
            RejectReason::OutOfRange
        );
        assert!(check_mission(&cfg, &[w(1., 2.), w(3., 4.)]).is_ok());
    }
}
