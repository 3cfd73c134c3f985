//! Mission files (`configs/missions/*.toml`): what an operator uploads with
//! `scomberctl mission FILE` and what `scomber-plant sim --mission FILE` runs.
//!
//! A mission is either a list of **waypoints** (uploaded to the daemon as one waypoint mission,
//! followed with line-of-sight guidance) or a list of **heading legs** (a script of heading
//! commands, each held for a time or until the heading is reached: the heading-change demo and
//! the zig-zag manoeuvring test). Positions are metres in the world frame, headings degrees
//! counter-clockwise from +x.
//!
//! ```toml
//! name = "square"
//! speed_bl_s = 0.25            # cruise speed for the whole mission, body lengths per second
//! time_limit_s = 600           # the mission fails if not complete by then
//! [start]                      # initial pose for simulation (ignored on the vehicle)
//! x_m = 0.0
//! y_m = 0.0
//! heading_deg = 0.0
//! [[waypoint]]
//! x_m = 4.0
//! y_m = 0.0
//! ```
//!
//! or, instead of `[[waypoint]]`:
//!
//! ```toml
//! [[heading_leg]]
//! heading_deg = 20.0
//! until = "reached"            # "reached" (within `tolerance_deg`) or "elapsed" (after `hold_s`)
//! tolerance_deg = 2.0
//! hold_s = 0.0                 # extra hold after the condition
//! ```

use std::path::Path;

use serde::Deserialize;

/// Most waypoints a mission may carry: the bus's fixed-size upload.
pub use crate::bus::messages::MAX_WAYPOINTS;
/// Most heading legs.
pub const MAX_HEADING_LEGS: usize = 64;

#[derive(Debug, thiserror::Error)]
pub enum MissionFileError {
    #[error("cannot read mission file {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("mission file {path} is not valid TOML for a mission: {message}")]
    Parse { path: String, message: String },
    #[error("mission file {path}: {key} = {value} is invalid: {allowed}")]
    Invalid {
        path: String,
        key: String,
        value: String,
        allowed: String,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartPose {
    pub x_m: f64,
    pub y_m: f64,
    pub heading_deg: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointSpec {
    pub x_m: f64,
    pub y_m: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LegEnd {
    /// The leg ends once the heading is within `tolerance_deg` of the leg's heading.
    Reached,
    /// The leg ends `hold_s` after it started.
    Elapsed,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeadingLeg {
    pub heading_deg: f64,
    pub until: LegEnd,
    #[serde(default = "default_tolerance_deg")]
    pub tolerance_deg: f64,
    #[serde(default)]
    pub hold_s: f64,
}

fn default_tolerance_deg() -> f64 {
    2.0
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMission {
    name: String,
    speed_bl_s: f64,
    time_limit_s: f64,
    start: Option<StartPose>,
    #[serde(default)]
    waypoint: Vec<WaypointSpec>,
    #[serde(default)]
    heading_leg: Vec<HeadingLeg>,
}

/// What the mission asks the vehicle to do.
#[derive(Debug, Clone, PartialEq)]
pub enum MissionPlan {
    Waypoints(Vec<WaypointSpec>),
    HeadingLegs(Vec<HeadingLeg>),
}

/// A validated mission.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    pub name: String,
    pub speed_bl_s: f64,
    pub time_limit_s: f64,
    pub start: StartPose,
    pub plan: MissionPlan,
}

impl Mission {
    /// The waypoints as the bus uploads them (`[x_m, y_m]`), or `None` for a heading-leg script.
    pub fn waypoint_pairs(&self) -> Option<Vec<[f64; 2]>> {
        match &self.plan {
            MissionPlan::Waypoints(list) => Some(list.iter().map(|w| [w.x_m, w.y_m]).collect()),
            MissionPlan::HeadingLegs(_) => None,
        }
    }

    pub fn load(path: &Path) -> Result<Mission, MissionFileError> {
        let text = std::fs::read_to_string(path).map_err(|source| MissionFileError::Read {
            path: path.display().to_string(),
            source,
        })?;
        Mission::parse(&text, &path.display().to_string())
    }

    /// Parses and validates `text`; `origin` names the file in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Mission, MissionFileError> {
        let raw: RawMission = toml::from_str(text).map_err(|e| MissionFileError::Parse {
            path: origin.to_string(),
            message: e.to_string(),
        })?;
        let invalid = |key: String, value: String, allowed: &str| MissionFileError::Invalid {
            path: origin.to_string(),
            key,
            value,
            allowed: allowed.to_string(),
        };
        let finite_in = |key: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(invalid(
                    key.to_string(),
                    v.to_string(),
                    &format!("must be a finite number in [{lo}, {hi}]"),
                ))
            }
        };
        finite_in("speed_bl_s", raw.speed_bl_s, 0.05, 2.0)?;
        finite_in("time_limit_s", raw.time_limit_s, 1.0, 86_400.0)?;
        let start = raw.start.unwrap_or(StartPose {
            x_m: 0.0,
            y_m: 0.0,
            heading_deg: 0.0,
        });
        finite_in("start.x_m", start.x_m, -1e6, 1e6)?;
        finite_in("start.y_m", start.y_m, -1e6, 1e6)?;
        finite_in("start.heading_deg", start.heading_deg, -360.0, 360.0)?;
        let plan = match (raw.waypoint.is_empty(), raw.heading_leg.is_empty()) {
            (false, true) => {
                if raw.waypoint.len() > MAX_WAYPOINTS {
                    return Err(invalid(
                        "waypoint".into(),
                        format!("{} entries", raw.waypoint.len()),
                        &format!("at most {MAX_WAYPOINTS} waypoints"),
                    ));
                }
                for (i, w) in raw.waypoint.iter().enumerate() {
                    finite_in(&format!("waypoint[{i}].x_m"), w.x_m, -1e6, 1e6)?;
                    finite_in(&format!("waypoint[{i}].y_m"), w.y_m, -1e6, 1e6)?;
                }
                MissionPlan::Waypoints(raw.waypoint)
            }
            (true, false) => {
                if raw.heading_leg.len() > MAX_HEADING_LEGS {
                    return Err(invalid(
                        "heading_leg".into(),
                        format!("{} entries", raw.heading_leg.len()),
                        &format!("at most {MAX_HEADING_LEGS} legs"),
                    ));
                }
                for (i, leg) in raw.heading_leg.iter().enumerate() {
                    finite_in(
                        &format!("heading_leg[{i}].heading_deg"),
                        leg.heading_deg,
                        -360.0,
                        360.0,
                    )?;
                    finite_in(
                        &format!("heading_leg[{i}].tolerance_deg"),
                        leg.tolerance_deg,
                        0.1,
                        45.0,
                    )?;
                    finite_in(&format!("heading_leg[{i}].hold_s"), leg.hold_s, 0.0, 3600.0)?;
                    if leg.until == LegEnd::Elapsed && leg.hold_s <= 0.0 {
                        return Err(invalid(
                            format!("heading_leg[{i}].hold_s"),
                            leg.hold_s.to_string(),
                            "must be > 0 when until = \"elapsed\"",
                        ));
                    }
                }
                MissionPlan::HeadingLegs(raw.heading_leg)
            }
            (true, true) => {
                return Err(invalid(
                    "waypoint / heading_leg".into(),
                    "none".into(),
                    "a mission needs at least one [[waypoint]] or one [[heading_leg]]",
                ));
            }
            (false, false) => {
                return Err(invalid(
                    "waypoint / heading_leg".into(),
                    "both".into(),
                    "a mission has either [[waypoint]]s or [[heading_leg]]s, not both",
                ));
            }
        };
        Ok(Mission {
            name: raw.name,
            speed_bl_s: raw.speed_bl_s,
            time_limit_s: raw.time_limit_s,
            start,
            plan,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SQUARE: &str = r#"
name = "square"
speed_bl_s = 0.25
time_limit_s = 300
[[waypoint]]
x_m = 4.0
y_m = 0.0
[[waypoint]]
x_m = 4.0
y_m = 4.0
"#;

    #[test]
    fn parses_waypoint_and_heading_missions() {
        let m = Mission::parse(SQUARE, "square.toml").unwrap();
        assert_eq!(
            m.plan,
            MissionPlan::Waypoints(vec![
                WaypointSpec { x_m: 4.0, y_m: 0.0 },
                WaypointSpec { x_m: 4.0, y_m: 4.0 }
            ])
        );
        assert_eq!(m.start.heading_deg, 0.0);
        let z = Mission::parse(
            "name='z'\nspeed_bl_s=0.5\ntime_limit_s=100\n[[heading_leg]]\nheading_deg=20\nuntil='reached'\n",
            "z",
        )
        .unwrap();
        match z.plan {
            MissionPlan::HeadingLegs(legs) => {
                assert_eq!(legs[0].until, LegEnd::Reached);
                assert_eq!(legs[0].tolerance_deg, 2.0);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bad_files_name_the_key_and_value() {
        let cases = [
            (SQUARE.replace("speed_bl_s = 0.25", "speed_bl_s = nan"), "speed_bl_s"),
            (SQUARE.replace("x_m = 4.0\ny_m = 4.0", "x_m = inf\ny_m = 4.0"), "waypoint[1].x_m"),
            ("name='e'\nspeed_bl_s=0.2\ntime_limit_s=10\n".to_string(), "at least one"),
            (SQUARE.replace("name", "nmae"), "unknown field"),
            (SQUARE.to_string() + "[[heading_leg]]\nheading_deg=1\nuntil='reached'\n", "not both"),
            (
                "name='z'\nspeed_bl_s=0.5\ntime_limit_s=100\n[[heading_leg]]\nheading_deg=20\nuntil='elapsed'\n".into(),
                "hold_s",
            ),
        ];
        for (text, needle) in cases {
            let err = Mission::parse(&text, "m.toml").unwrap_err().to_string();
            assert!(err.contains(needle), "{err:?} should mention {needle:?}");
        }
        let mut many = String::from("name='m'\nspeed_bl_s=0.2\ntime_limit_s=10\n");
        for i in 0..=MAX_WAYPOINTS {
            many += &format!("[[waypoint]]\nx_m={i}\ny_m=0\n");
        }
        assert!(
            Mission::parse(&many, "m")
                .unwrap_err()
                .to_string()
                .contains("at most 64")
        );
    }
}

#[cfg(test)]
mod shipped_missions {
    use super::*;

    /// Every mission in configs/missions/ parses and validates.
    #[test]
    fn shipped_missions_are_valid() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/missions");
        let mut count = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                Mission::load(&path).unwrap_or_else(|e| panic!("{e}"));
                count += 1;
            }
        }
        assert!(
            count >= 3,
            "expected the demo, square and zig-zag missions, found {count}"
        );
    }
}
