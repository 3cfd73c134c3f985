//! How scomberctl shows bus messages: a human view (terminal) and JSON (one object per line).
//! Enumerations are shown by name; unknown values as `unknown(N)`; NaN ("unknown") as `null`
//! in JSON and `—` in text.

use serde_json::{Value, json};

use crate::bus::messages::{link_state_name, reject_reason_from_u32};
use crate::bus::{CommandReply, Event, EventKind, VehicleState};
use crate::vocabulary::{Fault, FaultSet, FinDirection, LinkState, Mode};

use super::screen;

fn num(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

pub fn mode_name(value: u32) -> String {
    Mode::from_u32(value)
        .map(|m| m.name().to_string())
        .unwrap_or_else(|| format!("unknown({value})"))
}

pub fn link_name(state: &VehicleState) -> String {
    state
        .link_state()
        .map(|s| link_state_name(s).to_string())
        .unwrap_or_else(|| format!("unknown({})", state.link_state))
}

pub fn direction_name(state: &VehicleState) -> String {
    match state.fin_direction() {
        Some(FinDirection::Parked) => "parked".to_string(),
        Some(FinDirection::Port) => "port".to_string(),
        Some(FinDirection::Starboard) => "starboard".to_string(),
        None => format!("unknown({})", state.fin_direction),
    }
}

/// Names of the faults in `set`, plus `unknown-bit-N` for bits no [`Fault`] has.
pub fn fault_names(set: FaultSet) -> Vec<String> {
    let mut names: Vec<String> = set.iter().map(|f| f.name().to_string()).collect();
    let known: u32 = Fault::ALL.iter().map(|f| *f as u32).fold(0, |a, b| a | b);
    for bit in 0..32 {
        if set.0 & !known & (1 << bit) != 0 {
            names.push(format!("unknown-bit-{bit}"));
        }
    }
    names
}

/// The state as one JSON object (angles in rad and deg).
pub fn state_json(s: &VehicleState) -> Value {
    json!({
        "type": "state",
        "stamp_ns": s.stamp_ns,
        "sequence": s.sequence,
        "mode": mode_name(s.mode),
        "heading_rad": num(s.heading_rad),
        "heading_deg": num(s.heading_rad.to_degrees()),
        "yaw_rate_rad_s": num(s.yaw_rate_rad_s),
        "speed_bl_s": num(s.speed_bl_s),
        "x_m": num(s.x_m),
        "y_m": num(s.y_m),
        "position_sigma_x_m": num(s.position_sigma_x_m),
        "position_sigma_y_m": num(s.position_sigma_y_m),
        "speed_scale": num(s.speed_scale),
        "position_fixes": {
            "accepted": s.position_fixes_accepted,
            "rejected": s.position_fixes_rejected,
        },
        "imu_used": {
            "sequence": s.imu_sequence_used,
            "stamp_ns": s.imu_stamp_used_ns,
        },
        "heading_setpoint_rad": num(s.heading_setpoint_rad),
        "heading_setpoint_deg": num(s.heading_setpoint_rad.to_degrees()),
        "speed_setpoint_bl_s": num(s.speed_setpoint_bl_s),
        "fin": {
            "engaged": s.fin_engaged == 1,
            "direction": direction_name(s),
            "motor_hz_commanded": num(s.fin_motor_hz_commanded),
            "motor_hz_measured": num(s.fin_motor_hz_measured),
            "crank_angle_rad": num(s.fin_crank_angle_rad),
            "duty": num(s.fin_duty),
            "current_a": num(s.fin_current_a),
            "driver_temperature_c": num(s.fin_driver_temperature_c),
        },
        "tail": {
            "hz_commanded": num(s.tail_hz_commanded),
            "hz_measured": num(s.tail_hz_measured),
            "duty": num(s.tail_duty),
            "current_a": num(s.tail_current_a),
            "driver_temperature_c": num(s.tail_driver_temperature_c),
        },
        "link": link_name(s),
        "battery_v": num(s.battery_v),
        "faults": fault_names(s.faults()),
        "fault_flags": s.fault_flags,
        "mission": {
            "waypoint_index": s.mission_waypoint_index,
            "waypoint_count": s.mission_waypoint_count,
            "complete": s.mission_complete == 1,
        },
        "loop": {
            "lateness_p50_ns": s.loop_lateness_p50_ns,
            "lateness_p99_ns": s.loop_lateness_p99_ns,
            "lateness_max_ns": s.loop_lateness_max_ns,
            "overruns": s.loop_overruns,
            "count": s.loop_count,
        },
    })
}

fn event_values(e: &Event) -> (String, String) {
    let plain = (e.old_value.to_string(), e.new_value.to_string());
    match e.kind() {
        Some(EventKind::ModeChanged) => {
            (mode_name(e.old_value as u32), mode_name(e.new_value as u32))
        }
        Some(EventKind::FaultRaised | EventKind::FaultCleared) => (
            fault_names(FaultSet(e.old_value as u32)).join(","),
            fault_names(FaultSet(e.new_value as u32)).join(","),
        ),
        Some(EventKind::LinkStateChanged) => {
            let name = |v: i64| {
                crate::bus::messages::link_state_from_u32(v as u32)
                    .map(|s| link_state_name(s).to_string())
                    .unwrap_or_else(|| format!("unknown({v})"))
            };
            (name(e.old_value), name(e.new_value))
        }
        _ => plain,
    }
}

fn event_kind_name(e: &Event) -> String {
    e.kind()
        .map(|k| k.name().to_string())
        .unwrap_or_else(|| format!("unknown({})", e.kind))
}

/// The event as one JSON object: the raw `old_value`/`new_value` (integers: modes, fault sets,
/// waypoint indices, link states) always; their names `old`/`new` for the kinds whose values
/// have names (mode, fault, link changes); `fault` for fault kinds (else `null`).
pub fn event_json(e: &Event) -> Value {
    let mut j = json!({
        "type": "event",
        "stamp_ns": e.stamp_ns,
        "sequence": e.sequence,
        "kind": event_kind_name(e),
        "fault": fault_names(FaultSet(e.fault_bit)).first(),
        "old_value": e.old_value,
        "new_value": e.new_value,
    });
    let named = matches!(
        e.kind(),
        Some(
            EventKind::ModeChanged
                | EventKind::FaultRaised
                | EventKind::FaultCleared
                | EventKind::LinkStateChanged
        )
    );
    if named {
        let (old, new) = event_values(e);
        j["old"] = json!(old);
        j["new"] = json!(new);
    }
    j
}

pub fn event_text(e: &Event) -> String {
    let (old, new) = event_values(e);
    let fault = fault_names(FaultSet(e.fault_bit));
    let fault = fault.first().map(|f| format!(" {f}")).unwrap_or_default();
    format!(
        "#{} {}{fault}: {old} -> {new} (t={:.3} s)",
        e.sequence,
        event_kind_name(e),
        e.stamp_ns as f64 * 1e-9
    )
}

pub fn reply_text(reply: &CommandReply) -> String {
    if reply.is_accepted() {
        format!("accepted: {}", reply.message())
    } else {
        let reason = reject_reason_from_u32(reply.reason)
            .map(|r| r.name().to_string())
            .unwrap_or_else(|| format!("unknown({})", reply.reason));
        format!("rejected ({reason}): {}", reply.message())
    }
}

fn opt(v: f64, decimals: usize, unit: &str) -> String {
    if v.is_finite() && unit.is_empty() {
        format!("{v:.decimals$}")
    } else if v.is_finite() {
        format!("{v:.decimals$} {unit}")
    } else {
        "—".to_string()
    }
}

fn deg(v_rad: f64) -> String {
    opt(v_rad.to_degrees(), 1, "°")
}

/// The human view of one state (several lines), as [`state_lines`].
pub fn state_text(s: &VehicleState) -> String {
    state_lines(s).join("\n")
}

/// The human view of one state, each line at most [`screen::COLUMNS`] characters. An empty fault
/// set reads "none"; the mission line is there in mission mode only.
pub fn state_lines(s: &VehicleState) -> Vec<String> {
    let mut faults = fault_names(s.faults());
    if faults.is_empty() {
        faults.push("none".to_string());
    }
    let mut lines = vec![
        format!(
            "mode {:<12}  state #{}  t={:.3} s  imu #{}",
            mode_name(s.mode),
            s.sequence,
            s.stamp_ns as f64 * 1e-9,
            s.imu_sequence_used
        ),
        format!(
            "heading {:>8}  setpoint {:>8}  yaw rate {:>9}",
            deg(s.heading_rad),
            deg(s.heading_setpoint_rad),
            opt(s.yaw_rate_rad_s.to_degrees(), 1, "°/s")
        ),
        format!(
            "speed {:>9}  setpoint {:>9}  x {:>9}  y {:>9}",
            opt(s.speed_bl_s, 2, "BL/s"),
            opt(s.speed_setpoint_bl_s, 2, "BL/s"),
            opt(s.x_m, 2, "m"),
            opt(s.y_m, 2, "m")
        ),
        format!(
            "nav    σ x/y {:>7}/{:>9}  speed ×{:>6}  fixes {} ok {} refused",
            opt(s.position_sigma_x_m, 2, ""),
            opt(s.position_sigma_y_m, 2, "m"),
            opt(s.speed_scale, 3, ""),
            s.position_fixes_accepted,
            s.position_fixes_rejected,
        ),
        format!(
            "fin    {:<7} {:<9} {:>8} (meas. {:>8})  crank {:>7}  duty {:>5}",
            if s.fin_engaged == 1 {
                "engaged"
            } else {
                "idle"
            },
            direction_name(s),
            opt(s.fin_motor_hz_commanded, 2, "Hz"),
            opt(s.fin_motor_hz_measured, 2, "Hz"),
            deg(s.fin_crank_angle_rad),
            opt(s.fin_duty, 2, "")
        ),
        format!(
            "tail   {:>8} (meas. {:>8})  duty {:>5}",
            opt(s.tail_hz_commanded, 2, "Hz"),
            opt(s.tail_hz_measured, 2, "Hz"),
            opt(s.tail_duty, 2, "")
        ),
        format!(
            "driver link {:<10} battery {:>6}  fin {:>6} {:>5}  tail {:>6} {:>5}",
            link_name(s),
            opt(s.battery_v, 1, "V"),
            opt(s.fin_current_a, 1, "A"),
            opt(s.fin_driver_temperature_c, 0, "°C"),
            opt(s.tail_current_a, 1, "A"),
            opt(s.tail_driver_temperature_c, 0, "°C")
        ),
    ];
    lines.extend(link_hint(s));
    lines.extend(screen::wrap_list("faults ", &faults, screen::COLUMNS));
    if s.mode() == Some(Mode::Mission) {
        let mission = if s.mission_waypoint_count == 0 {
            "no waypoints".to_string()
        } else if s.mission_complete == 1 {
            format!("complete ({} waypoints)", s.mission_waypoint_count)
        } else {
            format!(
                "waypoint {}/{}",
                s.mission_waypoint_index + 1,
                s.mission_waypoint_count
            )
        };
        lines.push(format!("mission {mission}"));
    }
    lines.push(format!(
        "loop   late p50/p99/max {:.2}/{:.2}/{:.2} ms  overruns {}  ticks {}",
        s.loop_lateness_p50_ns as f64 * 1e-6,
        s.loop_lateness_p99_ns as f64 * 1e-6,
        s.loop_lateness_max_ns as f64 * 1e-6,
        s.loop_overruns,
        s.loop_count
    ));
    lines
        .into_iter()
        .map(|l| screen::fit(&l, screen::COLUMNS))
        .collect()
}

/// What the operator should check when the link state says something is likely wrong, as
/// lines that fit the monitor's width.
fn link_hint(s: &VehicleState) -> Vec<String> {
    let lines: &[&str] = match s.link_state() {
        Some(LinkState::NoReply) => &[
            "       no reply from the driver at link.address after several connects:",
            "       check the DIP switches, the baud rate and the wiring",
        ],
        Some(LinkState::UpUnverified) => {
            &["       legacy protocol: no read-back, the driver's presence cannot be verified"]
        }
        _ => &[],
    };
    lines.iter().map(|l| l.to_string()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_names_enums_and_nulls_unknowns() {
        let s = VehicleState {
            mode: Mode::Mission as u32,
            fault_flags: Fault::LinkDown as u32 | (1 << 31),
            fin_direction: -1,
            heading_rad: core::f64::consts::FRAC_PI_2,
            ..VehicleState::unknown()
        };
        let j = state_json(&s);
        assert_eq!(j["mode"], "mission");
        assert_eq!(j["fin"]["direction"], "starboard");
        assert_eq!(j["faults"], json!(["link-down", "unknown-bit-31"]));
        assert!(j["battery_v"].is_null());
        assert!((j["heading_deg"].as_f64().expect("number") - 90.0).abs() < 1e-9);
        let text = state_text(&s);
        assert!(text.contains("mission"));
        assert!(text.contains("link-down"));
        assert!(text.contains("90.0 °"));

        let bad = VehicleState {
            mode: 42,
            link_state: 9,
            ..VehicleState::unknown()
        };
        assert_eq!(state_json(&bad)["mode"], "unknown(42)");
        assert_eq!(state_json(&bad)["link"], "unknown(9)");
    }

    /// A state with the widest value of every field a monitor shows.
    fn widest_state() -> VehicleState {
        VehicleState {
            stamp_ns: 99_999_999_999_999,
            sequence: 99_999_999,
            mode: Mode::HeadingHold as u32,
            link_state: crate::vocabulary::LinkState::ShutDown as u32,
            fault_flags: Fault::ALL.iter().map(|f| *f as u32).fold(0, |a, b| a | b),
            fin_direction: -1,
            fin_engaged: 1,
            heading_rad: -3.1,
            heading_setpoint_rad: -3.1,
            yaw_rate_rad_s: -99.0,
            speed_bl_s: -10.0,
            speed_setpoint_bl_s: 1.0,
            x_m: -9999.99,
            y_m: -9999.99,
            fin_motor_hz_commanded: 10.0,
            fin_motor_hz_measured: -10.0,
            fin_crank_angle_rad: 6.2,
            fin_duty: -1.0,
            tail_hz_commanded: 10.0,
            tail_hz_measured: 10.0,
            tail_duty: -1.0,
            battery_v: 100.0,
            // The driver's read-back range: ±99.9 A, -40..=100 °C.
            fin_current_a: -99.9,
            tail_current_a: -99.9,
            fin_driver_temperature_c: -40.0,
            tail_driver_temperature_c: 100.0,
            // Ten times the 10 ms period; 115 days at 100 Hz.
            loop_lateness_p50_ns: 99_990_000,
            loop_lateness_p99_ns: 99_990_000,
            loop_lateness_max_ns: 99_990_000,
            loop_overruns: 99_999,
            loop_count: 999_999_999,
            mission_waypoint_index: 63,
            mission_waypoint_count: 64,
            mission_complete: 0,
            // 115 days of samples at 100 Hz; σ of a vehicle lost for hours.
            imu_sequence_used: 999_999_999,
            imu_stamp_used_ns: 99_999_999_999_999,
            position_sigma_x_m: 9999.99,
            position_sigma_y_m: 9999.99,
            speed_scale: -9.999,
            position_fixes_accepted: 99_999,
            position_fixes_rejected: 99_999,
        }
    }

    #[test]
    fn every_line_fits_80_columns_uncut_even_with_the_widest_values() {
        for s in [
            widest_state(),
            VehicleState {
                mode: Mode::Mission as u32,
                ..widest_state()
            },
            VehicleState::unknown(),
        ] {
            for line in state_lines(&s) {
                assert!(
                    line.chars().count() <= 80,
                    "{} chars: {line}",
                    line.chars().count()
                );
                assert!(!line.ends_with('…'), "cut: {line}");
            }
        }
        // Every fault is named, over as many lines as it takes.
        let text = state_text(&widest_state());
        for f in Fault::ALL {
            assert!(text.contains(f.name()), "{} missing:\n{text}", f.name());
        }
    }

    #[test]
    fn no_faults_read_none_and_the_mission_line_shows_in_mission_mode_only() {
        let idle = VehicleState {
            mission_waypoint_count: 4,
            ..VehicleState::unknown()
        };
        let lines = state_lines(&idle);
        assert!(lines.iter().any(|l| l == "faults none"), "{lines:?}");
        assert!(!lines.iter().any(|l| l.starts_with("mission")), "{lines:?}");
        let mission = VehicleState {
            mode: Mode::Mission as u32,
            mission_waypoint_index: 1,
            ..idle
        };
        let lines = state_lines(&mission);
        assert!(
            lines.iter().any(|l| l == "mission waypoint 2/4"),
            "{lines:?}"
        );
    }

    #[test]
    fn a_silent_driver_is_explained_in_the_status() {
        let s = VehicleState {
            link_state: LinkState::NoReply as u32,
            ..VehicleState::unknown()
        };
        let text = state_text(&s);
        assert!(text.contains("link no-reply"), "{text}");
        assert!(
            text.contains("check the DIP switches, the baud rate and the wiring"),
            "{text}"
        );
        let up = VehicleState {
            link_state: LinkState::Up as u32,
            ..VehicleState::unknown()
        };
        assert!(!state_text(&up).contains("check"));
    }

    #[test]
    fn events_and_replies_read_well() {
        let e = Event::mode_changed(2_000_000_000, Mode::Idle, Mode::HeadingHold);
        assert_eq!(
            event_text(&e),
            "#0 mode-changed: idle -> heading-hold (t=2.000 s)"
        );
        let f = Event::fault(0, true, Fault::ImuStale, FaultSet(0), FaultSet(1));
        assert_eq!(event_json(&f)["fault"], "imu-stale");
        let r = CommandReply::rejected(crate::vocabulary::RejectReason::WrongMode, "not in idle");
        assert_eq!(reply_text(&r), "rejected (wrong-mode): not in idle");
        assert_eq!(reply_text(&CommandReply::accepted("ok")), "accepted: ok");
    }
}
