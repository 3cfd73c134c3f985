//! The mission file scomberctl uploads: TOML, one `[[waypoint]]` table per waypoint, world frame
//! (x, y in metres, see the common conventions), visited in file order.
//!
//! ```toml
//! # missions/square.toml
//! [[waypoint]]
//! x_m = 10.0
//! y_m = 0.0
//!
//! [[waypoint]]
//! x_m = 10.0
//! y_m = 10.0
//! ```
//!
//! 1..=64 waypoints ([`MAX_WAYPOINTS`]); every value finite; no other keys.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::bus::MAX_WAYPOINTS;

#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    #[error("cannot read mission file {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("mission file {path} is not valid: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("mission file {path} has no [[waypoint]] (1..={max} allowed)")]
    Empty { path: PathBuf, max: usize },
    #[error("mission file {path} has {count} waypoints; at most {max} allowed")]
    TooMany {
        path: PathBuf,
        count: usize,
        max: usize,
    },
    #[error("mission file {path}: waypoint {index} key {key} = {value} is not a finite number")]
    NotFinite {
        path: PathBuf,
        index: usize,
        key: &'static str,
        value: f64,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MissionFile {
    #[serde(default)]
    waypoint: Vec<WaypointEntry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WaypointEntry {
    x_m: f64,
    y_m: f64,
}

/// Parses mission text; `path` only names the source in errors. Waypoints are `[x_m, y_m]`.
pub fn parse_mission(text: &str, path: &Path) -> Result<Vec<[f64; 2]>, MissionError> {
    let file: MissionFile = toml::from_str(text).map_err(|e| MissionError::Parse {
        path: path.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    })?;
    let count = file.waypoint.len();
    if count == 0 {
        return Err(MissionError::Empty {
            path: path.to_path_buf(),
            max: MAX_WAYPOINTS,
        });
    }
    if count > MAX_WAYPOINTS {
        return Err(MissionError::TooMany {
            path: path.to_path_buf(),
            count,
            max: MAX_WAYPOINTS,
        });
    }
    let mut out = Vec::with_capacity(count);
    for (i, wp) in file.waypoint.iter().enumerate() {
        for (key, value) in [("x_m", wp.x_m), ("y_m", wp.y_m)] {
            if !value.is_finite() {
                return Err(MissionError::NotFinite {
                    path: path.to_path_buf(),
                    index: i + 1,
                    key,
                    value,
                });
            }
        }
        out.push([wp.x_m, wp.y_m]);
    }
    Ok(out)
}

/// Reads and parses a mission file.
pub fn load_mission(path: &Path) -> Result<Vec<[f64; 2]>, MissionError> {
    let text = std::fs::read_to_string(path).map_err(|source| MissionError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_mission(&text, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Vec<[f64; 2]>, MissionError> {
        parse_mission(text, Path::new("m.toml"))
    }

    #[test]
    fn waypoints_are_read_in_order() {
        let wps =
            parse("[[waypoint]]\nx_m = 10.0\ny_m = 0\n\n[[waypoint]]\nx_m = -2.5\ny_m = 7.25\n")
                .expect("valid");
        assert_eq!(wps, vec![[10.0, 0.0], [-2.5, 7.25]]);
    }

    #[test]
    fn bad_files_are_rejected_clearly() {
        let err = parse("").expect_err("empty");
        assert!(err.to_string().contains("no [[waypoint]]"), "{err}");

        let err = parse("[[waypoint]]\nx_m = 1.0\n").expect_err("missing y_m");
        assert!(err.to_string().contains("y_m"), "{err}");

        let err = parse("[[waypoint]]\nx_m = 1.0\ny_m = 2.0\nz_m = 3.0\n").expect_err("extra");
        assert!(err.to_string().contains("z_m"), "{err}");

        let err = parse("[[waypoint]]\nx_m = nan\ny_m = 2.0\n").expect_err("nan");
        assert!(
            err.to_string().contains("waypoint 1 key x_m = NaN"),
            "{err}"
        );

        let err = parse("[[waypoint]]\nx_m = 1.0\ny_m = \"north\"\n").expect_err("string");
        assert!(matches!(err, MissionError::Parse { .. }), "{err}");

        let many: String = (0..65)
            .map(|i| format!("[[waypoint]]\nx_m = {i}.0\ny_m = 0.0\n"))
            .collect();
        let err = parse(&many).expect_err("65 waypoints");
        assert!(
            err.to_string().contains("65 waypoints; at most 64"),
            "{err}"
        );

        let err = load_mission(Path::new("/nonexistent/mission.toml")).expect_err("no file");
        assert!(
            err.to_string().contains("/nonexistent/mission.toml"),
            "{err}"
        );
    }
}
