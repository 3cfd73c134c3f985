//! The controller's plant-derived maps (`configs/ngc.toml`), measured on the plant the way the
//! controller lives with it, and written back into the file by `scomber-plant calibrate
//! --write configs/ngc.toml`.
//!
//! - Cruise map `[ngc.navigation.cruise_map]` and its inverse, the tail map `[ngc.tail]`: the tail
//!   frequency that trims straight cruise at each speed ([`Vehicle::trim_cruise`]). The
//!   motor-driven tail under the core's speed loop swims 1.6-4.7 % slower at the same mean
//!   frequency (its crank speed varies within the beat under the load): [`tuning_figures`]
//!   prints it, measured in lockstep ([`motor_cruise_at`]). Writing those lockstep figures into
//!   the maps was tried: with them the heading steps' marginal cells (-30° at 0.125 BL/s, -90°
//!   at 1 BL/s) fall into limit cycles that `tests/ngc_lockstep.rs` catches, so the maps stay
//!   the constant-frequency trim until the heading control is robust to it (issue #13).
//! - Manoeuvring map `[ngc.heading_control.manoeuvring_map]`: the steady turn of the Table 3
//!   sweep ([`crate::studies::sweep`]) on the paper's grid — the tail held at its cruise trim (as
//!   the daemon holds it), the fin crank at the column's frequency; `turn_rate_rad_s` is its mean
//!   yaw rate, `turn_speed_factor` its mean path speed over the row's cruise speed (the dead
//!   reckoning needs it when the fins slow the fish), capped at 1 as the daemon requires.
//!
//! On the vehicle these come from straight and turning trials instead.

use crate::lockstep::LockstepSetup;
use crate::physics::params::VehicleParams;
use crate::physics::vehicle::Vehicle;
use crate::studies::calibration::{cruise_tail_hz, motor_cruise_at};
use crate::studies::sweep::{self, PAPER_MOTOR_HZ, PAPER_SPEED_BL_S, SweepSettings};
use crate::studies::toml_patch::{PatchError, replace_value};

/// Speeds of the cruise map (m/s); 0 maps to 0 Hz.
pub const CRUISE_MAP_SPEEDS_M_S: [f64; 9] = [0.0, 0.05, 0.10, 0.20, 0.30, 0.40, 0.60, 0.80, 1.00];
/// The tail map stops at 1 BL/s (paper §3.2's top speed).
pub const TAIL_MAP_SPEEDS_M_S: usize = 8;

/// Every plant-derived map of `configs/ngc.toml`.
#[derive(Debug, Clone, PartialEq)]
pub struct NgcMaps {
    pub cruise_speed_m_s: Vec<f64>,
    pub cruise_tail_hz: Vec<f64>,
    pub motor_hz: Vec<f64>,
    pub turn_speed_m_s: Vec<f64>,
    /// `[speed row][motor column]`, rad/s.
    pub turn_rate_rad_s: Vec<Vec<f64>>,
    /// `[speed row][motor column]`, turn speed over cruise speed.
    pub turn_speed_factor: Vec<Vec<f64>>,
}

/// Why the maps could not be measured or written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapsError {
    #[error("cruise trim at {speed_m_s} m/s: {reason}")]
    Trim { speed_m_s: f64, reason: String },
    #[error("{motor_hz} Hz, {speed_bl_s} BL/s: no steady turn to map ({note})")]
    Unsettled {
        motor_hz: f64,
        speed_bl_s: f64,
        note: String,
    },
    #[error("sweep: {0}")]
    Sweep(String),
    #[error("writing the maps: {0}")]
    Patch(#[from] PatchError),
}

/// Measure every map on the plant (`threads` workers for the turns).
pub fn measure(params: &VehicleParams, threads: usize) -> Result<NgcMaps, MapsError> {
    let bl = Vehicle::new(params)
        .map_err(|e| MapsError::Sweep(e.to_string()))?
        .body_length_m();
    let mut cruise_tail_hz_list = Vec::with_capacity(CRUISE_MAP_SPEEDS_M_S.len());
    for &v in &CRUISE_MAP_SPEEDS_M_S {
        let f = if v == 0.0 {
            0.0
        } else {
            cruise_tail_hz(params, v).map_err(|e| MapsError::Trim {
                speed_m_s: v,
                reason: e.to_string(),
            })?
        };
        cruise_tail_hz_list.push(f);
    }
    let cells = sweep::run_sweep(
        params,
        &PAPER_MOTOR_HZ,
        &PAPER_SPEED_BL_S,
        &SweepSettings::default(),
        threads,
    )
    .map_err(|e| MapsError::Sweep(e.to_string()))?;
    let mut rate = vec![vec![0.0; PAPER_MOTOR_HZ.len()]; PAPER_SPEED_BL_S.len()];
    let mut factor = rate.clone();
    for c in &cells {
        if c.radius_bl.is_none() {
            return Err(MapsError::Unsettled {
                motor_hz: c.motor_hz,
                speed_bl_s: c.speed_bl_s,
                note: c.note.clone(),
            });
        }
        let i = PAPER_SPEED_BL_S.iter().position(|&s| s == c.speed_bl_s);
        let j = PAPER_MOTOR_HZ.iter().position(|&m| m == c.motor_hz);
        if let (Some(i), Some(j)) = (i, j) {
            rate[i][j] = c.yaw_rate_rad_s.abs();
            // The daemon accepts factors in [0.01, 1] (its dead reckoning assumes a turn never
            // speeds the fish up); the paper profile's printed coupling terms do, by up to ~3 %.
            factor[i][j] = c.turn_speed_ratio.clamp(0.01, 1.0);
        }
    }
    Ok(NgcMaps {
        cruise_speed_m_s: CRUISE_MAP_SPEEDS_M_S.to_vec(),
        cruise_tail_hz: cruise_tail_hz_list,
        motor_hz: PAPER_MOTOR_HZ.to_vec(),
        turn_speed_m_s: PAPER_SPEED_BL_S.iter().map(|s| s * bl).collect(),
        turn_rate_rad_s: rate,
        turn_speed_factor: factor,
    })
}

/// The plant figures behind the hand-set tuning values of `configs/ngc.toml` (printed by
/// `scomber-plant calibrate`, not written): the yaw acceleration over the first 0.5 s of a 3 Hz
/// turn at each map speed (`yaw_accel_max_rad_s2`), the sideslip of the dead reckoning per map
/// speed (`[ngc.sideslip]`: lateral drift of ±90° lockstep steps, sway decay after a turn),
/// the lockstep cruise against the cruise map, and crank Hz per duty of both gearmotors under
/// load (`speed_loops.*.hz_per_duty`).
pub fn tuning_figures(setup: &LockstepSetup) -> Result<String, String> {
    use crate::studies::calibration::{
        Channel, crank_hz_per_duty, fin_reversal, step_sideslip_gain_s, sway_decay_m,
        yaw_accel_rad_s2,
    };
    let params = &setup.vehicle;
    let mut out = String::new();
    let bl = Vehicle::new(params)
        .map_err(|e| e.to_string())?
        .body_length_m();
    for s in PAPER_SPEED_BL_S {
        let a = yaw_accel_rad_s2(params, 3.0, s * bl, 0.5).map_err(|e| e.to_string())?;
        out.push_str(&format!(
            "# yaw accel, 3 Hz from cruise at {s} BL/s, first 0.5 s: {a:.3} rad/s^2\n"
        ));
    }
    for s in PAPER_SPEED_BL_S {
        let mut gains = Vec::new();
        for deg in [90.0, -90.0] {
            gains.push(step_sideslip_gain_s(setup, s, deg, 60.0).map_err(|e| e.to_string())?);
        }
        let lag = sway_decay_m(params, 2.0, s * bl, 30.0, 60.0).map_err(|e| e.to_string())?;
        out.push_str(&format!(
            "# sideslip at {s} BL/s: gain {:.2} s (drift of a 90 deg step, mean of {:.2} / {:.2} port / starboard), lag {lag:.2} m (decay after a 2 Hz turn)\n",
            0.5 * (gains[0] + gains[1]),
            gains[0],
            gains[1]
        ));
    }
    for v in [0.1, 0.2, 0.4, 0.8] {
        let trim = cruise_tail_hz(params, v).map_err(|e| e.to_string())?;
        let c = motor_cruise_at(setup, v).map_err(|e| e.to_string())?;
        out.push_str(&format!(
            "# lockstep cruise at {v} m/s (tail motor under its speed loop): {:.4} Hz, {:+.1} % against the constant-frequency trim {trim:.4} Hz\n",
            c.tail_hz,
            100.0 * (c.tail_hz / trim - 1.0)
        ));
    }
    let max_hz = setup.ngc.fin_drive.max_hz;
    for s in PAPER_SPEED_BL_S {
        let r = fin_reversal(setup, s, max_hz, 20.0, 8).map_err(|e| e.to_string())?;
        out.push_str(&format!(
            "# fin reversal at {s} BL/s (lockstep, {max_hz} -> -{max_hz} Hz): crank through zero after {:.3} s, 90 % reversed after {:.3} s: brake_lead_s {:.2} s; stopped {:.1} deg after the command; motor-driven turn {:.4} rad/s = {:.2} x the ideal constant crank's {:.4} rad/s\n",
            r.zero_s,
            r.full_s,
            r.lead_s(),
            r.stop_rad.to_degrees(),
            r.motor_rate_rad_s,
            r.motor_rate_rad_s / r.ideal_rate_rad_s,
            r.ideal_rate_rad_s
        ));
    }
    for d in [0.5, 0.75, 1.0] {
        let f =
            crank_hz_per_duty(params, Channel::Fin, d, 0.2, 3.0, 5.0).map_err(|e| e.to_string())?;
        let t = crank_hz_per_duty(params, Channel::Tail, d, 0.2, 3.0, 5.0)
            .map_err(|e| e.to_string())?;
        out.push_str(&format!(
            "# hz_per_duty at duty {d}: fin {f:.3}, tail {t:.3}\n"
        ));
    }
    Ok(out)
}

fn row(xs: &[f64], decimals: usize) -> String {
    let items: Vec<String> = xs.iter().map(|x| format!("{x:.decimals$}")).collect();
    format!("[{}]", items.join(", "))
}

fn matrix(rows: &[Vec<f64>], decimals: usize) -> String {
    let lines: Vec<String> = rows
        .iter()
        .map(|r| format!("  {},", row(r, decimals)))
        .collect();
    format!("[\n{}\n]", lines.join("\n"))
}

impl NgcMaps {
    /// `text` (a `configs/ngc.toml`) with every map replaced by these values.
    pub fn write_into(&self, text: &str) -> Result<String, MapsError> {
        let n = TAIL_MAP_SPEEDS_M_S;
        let edits: [(&str, &str, String); 8] = [
            (
                "ngc.navigation.cruise_map",
                "tail_hz",
                row(&self.cruise_tail_hz, 4),
            ),
            (
                "ngc.navigation.cruise_map",
                "speed_m_s",
                row(&self.cruise_speed_m_s, 2),
            ),
            ("ngc.tail", "speed_m_s", row(&self.cruise_speed_m_s[..n], 2)),
            ("ngc.tail", "tail_hz", row(&self.cruise_tail_hz[..n], 4)),
            (
                "ngc.heading_control.manoeuvring_map",
                "motor_hz",
                row(&self.motor_hz, 1),
            ),
            (
                "ngc.heading_control.manoeuvring_map",
                "speed_m_s",
                row(&self.turn_speed_m_s, 2),
            ),
            (
                "ngc.heading_control.manoeuvring_map",
                "turn_rate_rad_s",
                matrix(&self.turn_rate_rad_s, 4),
            ),
            (
                "ngc.heading_control.manoeuvring_map",
                "turn_speed_factor",
                matrix(&self.turn_speed_factor, 3),
            ),
        ];
        let mut out = text.to_owned();
        for (table, key, value) in edits {
            out = replace_value(&out, table, key, &value)?;
        }
        Ok(out)
    }

    /// The maps as they stand in an ngc file's text (`None` if a key is missing or mistyped).
    pub fn read_from(text: &str) -> Option<NgcMaps> {
        let t: toml::Table = toml::from_str(text).ok()?;
        let ngc = t.get("ngc")?;
        let list = |v: &toml::Value| -> Option<Vec<f64>> {
            v.as_array()?
                .iter()
                .map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
                .collect()
        };
        let mat = |v: &toml::Value| -> Option<Vec<Vec<f64>>> {
            v.as_array()?.iter().map(&list).collect()
        };
        let cruise = ngc.get("navigation")?.get("cruise_map")?;
        let mm = ngc.get("heading_control")?.get("manoeuvring_map")?;
        Some(NgcMaps {
            cruise_speed_m_s: list(cruise.get("speed_m_s")?)?,
            cruise_tail_hz: list(cruise.get("tail_hz")?)?,
            motor_hz: list(mm.get("motor_hz")?)?,
            turn_speed_m_s: list(mm.get("speed_m_s")?)?,
            turn_rate_rad_s: mat(mm.get("turn_rate_rad_s")?)?,
            turn_speed_factor: mat(mm.get("turn_speed_factor")?)?,
        })
    }

    /// Where `self` and `other` differ by more than `rel` (relative, on rates and frequencies)
    /// or `abs_factor` (absolute, on turn-speed factors); empty if they match.
    pub fn differences(&self, other: &NgcMaps, rel: f64, abs_factor: f64) -> Vec<String> {
        let mut out = Vec::new();
        let close = |a: f64, b: f64| (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-9);
        let cmp = |out: &mut Vec<String>,
                   name: &str,
                   a: &[f64],
                   b: &[f64],
                   ok: &dyn Fn(f64, f64) -> bool| {
            if a.len() != b.len() {
                out.push(format!("{name}: {} values vs {}", a.len(), b.len()));
                return;
            }
            for (k, (x, y)) in a.iter().zip(b).enumerate() {
                if !ok(*x, *y) {
                    out.push(format!("{name}[{k}]: {x} vs {y}"));
                }
            }
        };
        cmp(
            &mut out,
            "cruise_map.speed_m_s",
            &self.cruise_speed_m_s,
            &other.cruise_speed_m_s,
            &close,
        );
        cmp(
            &mut out,
            "cruise_map.tail_hz",
            &self.cruise_tail_hz,
            &other.cruise_tail_hz,
            &close,
        );
        cmp(
            &mut out,
            "manoeuvring_map.motor_hz",
            &self.motor_hz,
            &other.motor_hz,
            &close,
        );
        cmp(
            &mut out,
            "manoeuvring_map.speed_m_s",
            &self.turn_speed_m_s,
            &other.turn_speed_m_s,
            &close,
        );
        let n = self.turn_rate_rad_s.len().min(other.turn_rate_rad_s.len());
        if self.turn_rate_rad_s.len() != other.turn_rate_rad_s.len() {
            out.push("turn_rate_rad_s: row counts differ".to_string());
        }
        for i in 0..n {
            cmp(
                &mut out,
                &format!("turn_rate_rad_s[{i}]"),
                &self.turn_rate_rad_s[i],
                &other.turn_rate_rad_s[i],
                &close,
            );
        }
        let n = self
            .turn_speed_factor
            .len()
            .min(other.turn_speed_factor.len());
        if self.turn_speed_factor.len() != other.turn_speed_factor.len() {
            out.push("turn_speed_factor: row counts differ".to_string());
        }
        for i in 0..n {
            cmp(
                &mut out,
                &format!("turn_speed_factor[{i}]"),
                &self.turn_speed_factor[i],
                &other.turn_speed_factor[i],
                &|a, b| (a - b).abs() <= abs_factor,
            );
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped_ngc() -> String {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/ngc.toml");
        std::fs::read_to_string(path).expect("configs/ngc.toml is readable")
    }

    /// The shipped configs/ngc.toml carries the shipped plant's maps: regenerate them and compare
    /// (rates and frequencies within 0.5 %, turn-speed factors within 0.005: the file rounds to
    /// 4 and 3 decimals). Fails when the plant changes and `scomber-plant calibrate --write
    /// configs/ngc.toml` was not run.
    #[test]
    fn the_shipped_maps_match_the_shipped_plant() {
        let p = VehicleParams::default_vehicle().expect("shipped vehicle");
        let measured = measure(&p, 2).expect("maps");
        let shipped = NgcMaps::read_from(&shipped_ngc()).expect("shipped maps parse");
        let diff = measured.differences(&shipped, 0.005, 0.005);
        assert!(
            diff.is_empty(),
            "configs/ngc.toml does not match the plant; run `scomber-plant calibrate --write configs/ngc.toml`:\n{}",
            diff.join("\n")
        );
    }

    #[test]
    fn written_maps_read_back_and_differences_are_found() {
        let text = shipped_ngc();
        let mut maps = NgcMaps::read_from(&text).expect("parse");
        maps.turn_rate_rad_s[1][2] *= 1.5;
        maps.cruise_tail_hz[3] += 0.25;
        let written = maps.write_into(&text).expect("write");
        let back = NgcMaps::read_from(&written).expect("parse written");
        assert!(back.differences(&maps, 1e-3, 1e-3).is_empty());
        let original = NgcMaps::read_from(&text).expect("parse");
        let diff = back.differences(&original, 0.005, 0.005);
        assert_eq!(diff.len(), 2, "{diff:?}");
        // Everything else in the file (comments, other keys) is kept.
        let kept = |t: &str| {
            t.lines()
                .filter(|l| l.trim_start().starts_with('#'))
                .count()
        };
        assert_eq!(kept(&written), kept(&text));
        assert!(written.contains("yaw_accel_max_rad_s2"));
    }
}
