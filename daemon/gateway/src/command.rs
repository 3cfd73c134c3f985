//! Commands from shore: the JSON a query on `scomber/<vehicle-id>/command` carries, the
//! gateway's allow-list of command kinds, and the JSON reply shore gets.
//!
//! A command is one JSON object, the [`CommandRequest`] of the bus in SI units, named by its
//! [`CommandKind`] name:
//!
//! | `kind`           | fields                                      |
//! |------------------|---------------------------------------------|
//! | `stop`           | none                                        |
//! | `set-heading`    | `heading_rad` (rad, counter-clockwise from world +x) |
//! | `set-speed`      | `speed_bl_s` (BL/s)                         |
//! | `set-mode`       | `mode` (`idle`, `heading-hold`, `mission`, `manual`) |
//! | `manual`         | `fin_hz_signed` (Hz, + = port), `tail_hz` (Hz) |
//! | `upload-mission` | `waypoints` (`[[x_m, y_m], ...]`, m, 1..=64) |
//!
//! The reply is `{"accepted": bool, "by": "daemon"|"gateway", "reason": name|null,
//! "message": text}`: the daemon's own reply when the gateway passed the command on
//! (`by: daemon`, its [`RejectReason`](scomber_daemon::vocabulary::RejectReason) name), or the gateway's refusal (`by: gateway`,
//! [`Refusal::name`]) when commands are off, the kind is not allowed, the JSON is malformed or
//! the daemon did not answer. Plain functions: the gateway's shell sends what [`Gate::check`]
//! lets through on the bus and answers the query.

use std::collections::BTreeSet;

use scomber_daemon::bus::messages::reject_reason_from_u32;
use scomber_daemon::bus::{Command, CommandKind, CommandReply, CommandRequest, MAX_WAYPOINTS};
use scomber_daemon::vocabulary::Mode;
use serde_json::{Value, json};

/// The kind named `name` (`stop`, `set-heading`, ...).
pub fn kind_named(name: &str) -> Option<CommandKind> {
    CommandKind::ALL.into_iter().find(|k| k.name() == name)
}

/// Why the gateway did not pass a command on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Refusal {
    /// No allow-list (or no TLS): this gateway forwards no command.
    Disabled,
    /// The kind is not in the allow-list.
    NotAllowed(CommandKind),
    /// Not a command object (bad JSON, unknown kind, missing or non-finite field).
    Malformed(String),
    /// The daemon is not on the bus or did not answer in time.
    NoAnswer(String),
}

impl Refusal {
    pub fn name(&self) -> &'static str {
        match self {
            Refusal::Disabled => "commands-disabled",
            Refusal::NotAllowed(_) => "not-allowed",
            Refusal::Malformed(_) => "malformed",
            Refusal::NoAnswer(_) => "no-answer",
        }
    }

    pub fn message(&self) -> String {
        match self {
            Refusal::Disabled => "this gateway forwards no commands (no allow-list)".to_string(),
            Refusal::NotAllowed(k) => format!("{} is not in this gateway's allow-list", k.name()),
            Refusal::Malformed(m) | Refusal::NoAnswer(m) => m.clone(),
        }
    }

    /// The reply shore gets.
    pub fn json(&self) -> Value {
        json!({
            "accepted": false,
            "by": "gateway",
            "reason": self.name(),
            "message": self.message(),
        })
    }
}

/// The reply shore gets for the daemon's `reply`.
pub fn reply_json(reply: &CommandReply) -> Value {
    let reason = if reply.is_accepted() {
        Value::Null
    } else {
        Value::from(
            reject_reason_from_u32(reply.reason)
                .map(|r| r.name().to_string())
                .unwrap_or_else(|| format!("unknown({})", reply.reason)),
        )
    };
    json!({
        "accepted": reply.is_accepted(),
        "by": "daemon",
        "reason": reason,
        "message": reply.message(),
    })
}

/// The command JSON of `request` (what `scomber-shore` sends); `None` for a request that does
/// not decode (unknown kind, non-finite number, bad mission length).
pub fn request_json(request: &CommandRequest) -> Option<Value> {
    let command = request.decode().ok()?;
    let kind = request.kind()?.name();
    Some(match command {
        Command::Stop => json!({"kind": kind}),
        Command::SetHeading { heading_rad } => json!({"kind": kind, "heading_rad": heading_rad}),
        Command::SetSpeed { speed_bl_s } => json!({"kind": kind, "speed_bl_s": speed_bl_s}),
        Command::SetMode(mode) => json!({"kind": kind, "mode": mode.name()}),
        Command::Manual {
            fin_hz_signed,
            tail_hz,
        } => json!({"kind": kind, "fin_hz_signed": fin_hz_signed, "tail_hz": tail_hz}),
        Command::UploadMission { waypoints } => json!({"kind": kind, "waypoints": waypoints}),
    })
}

fn malformed(text: String) -> Refusal {
    Refusal::Malformed(text)
}

fn number(command: &Value, field: &str) -> Result<f64, Refusal> {
    command[field]
        .as_f64()
        .filter(|v| v.is_finite())
        .ok_or_else(|| malformed(format!("{field}: a finite number is required")))
}

/// The bus request of the command JSON `command` (the inverse of [`request_json`]).
pub fn request_of(command: &Value) -> Result<CommandRequest, Refusal> {
    let name = command["kind"]
        .as_str()
        .ok_or_else(|| malformed("kind: a command kind name is required".to_string()))?;
    let kind =
        kind_named(name).ok_or_else(|| malformed(format!("kind {name:?} is not a command")))?;
    Ok(match kind {
        CommandKind::Stop => CommandRequest::stop(),
        CommandKind::SetHeading => CommandRequest::set_heading(number(command, "heading_rad")?),
        CommandKind::SetSpeed => CommandRequest::set_speed(number(command, "speed_bl_s")?),
        CommandKind::Manual => CommandRequest::manual(
            number(command, "fin_hz_signed")?,
            number(command, "tail_hz")?,
        ),
        CommandKind::SetMode => {
            let mode = command["mode"].as_str().unwrap_or_default();
            let mode = Mode::ALL
                .into_iter()
                .find(|m| m.name() == mode)
                .ok_or_else(|| malformed(format!("mode {mode:?} is not a mode")))?;
            CommandRequest::set_mode(mode)
        }
        CommandKind::UploadMission => {
            let points = command["waypoints"].as_array().ok_or_else(|| {
                malformed("waypoints: an array of [x_m, y_m] is required".to_string())
            })?;
            let waypoints = points
                .iter()
                .map(|p| match p.as_array().map(Vec::as_slice) {
                    Some([x, y]) => x
                        .as_f64()
                        .zip(y.as_f64())
                        .filter(|(x, y)| x.is_finite() && y.is_finite())
                        .map(|(x, y)| [x, y]),
                    _ => None,
                })
                .collect::<Option<Vec<[f64; 2]>>>()
                .ok_or_else(|| {
                    malformed("waypoints: each one [x_m, y_m], finite numbers".to_string())
                })?;
            CommandRequest::upload_mission(&waypoints).map_err(|_| {
                malformed(format!(
                    "waypoints: {} given, 1..={MAX_WAYPOINTS} allowed",
                    waypoints.len()
                ))
            })?
        }
    })
}

/// Which commands a gateway passes on: none (the default), or the kinds of an allow-list.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Gate {
    allowed: Option<BTreeSet<u32>>,
}

impl Gate {
    /// A gate passing the kinds of `allowed` (an empty list passes nothing: commands off).
    pub fn allowing(allowed: &[CommandKind]) -> Gate {
        Gate {
            allowed: (!allowed.is_empty()).then(|| allowed.iter().map(|k| *k as u32).collect()),
        }
    }

    /// Whether any command can pass.
    pub fn enabled(&self) -> bool {
        self.allowed.is_some()
    }

    /// The allowed kinds' names, in wire order.
    pub fn allowed_names(&self) -> Vec<&'static str> {
        CommandKind::ALL
            .into_iter()
            .filter(|k| {
                self.allowed
                    .as_ref()
                    .is_some_and(|a| a.contains(&(*k as u32)))
            })
            .map(CommandKind::name)
            .collect()
    }

    /// The bus request for a query's payload, or why it does not pass.
    pub fn check(&self, payload: &[u8]) -> Result<CommandRequest, Refusal> {
        let allowed = self.allowed.as_ref().ok_or(Refusal::Disabled)?;
        let command: Value = serde_json::from_slice(payload)
            .map_err(|e| malformed(format!("not a JSON command object: {e}")))?;
        let request = request_of(&command)?;
        let kind = request
            .kind()
            .ok_or_else(|| malformed("unknown kind".to_string()))?;
        if allowed.contains(&(kind as u32)) {
            Ok(request)
        } else {
            Err(Refusal::NotAllowed(kind))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scomber_daemon::vocabulary::RejectReason;

    fn every_kind() -> Vec<CommandRequest> {
        vec![
            CommandRequest::stop(),
            CommandRequest::set_heading(-1.25),
            CommandRequest::set_speed(0.3),
            CommandRequest::set_mode(Mode::HeadingHold),
            CommandRequest::manual(-1.5, 2.0),
            CommandRequest::upload_mission(&[[1.0, 2.0], [-3.5, 4.0]]).unwrap(),
        ]
    }

    #[test]
    fn every_command_goes_through_its_json_unchanged() {
        for request in every_kind() {
            let json = request_json(&request).unwrap();
            assert_eq!(request_of(&json), Ok(request), "{json}");
        }
        assert_eq!(
            request_json(&CommandRequest::set_heading(-1.25)).unwrap(),
            json!({"kind": "set-heading", "heading_rad": -1.25})
        );
        assert_eq!(request_json(&CommandRequest::set_speed(f64::NAN)), None);
    }

    #[test]
    fn only_allowed_kinds_pass_and_none_without_an_allow_list() {
        let gate = Gate::allowing(&[CommandKind::Stop, CommandKind::SetSpeed]);
        assert!(gate.enabled());
        assert_eq!(gate.allowed_names(), vec!["set-speed", "stop"]);
        for request in every_kind() {
            let payload = request_json(&request).unwrap().to_string();
            let kind = request.kind().unwrap();
            match gate.check(payload.as_bytes()) {
                Ok(r) => {
                    assert!(matches!(kind, CommandKind::Stop | CommandKind::SetSpeed));
                    assert_eq!(r, request);
                }
                Err(refusal) => {
                    assert_eq!(refusal, Refusal::NotAllowed(kind));
                    let reply = refusal.json();
                    assert_eq!(reply["reason"], "not-allowed");
                    assert_eq!(reply["accepted"], false);
                    assert!(
                        reply["message"].as_str().unwrap().contains(kind.name()),
                        "{reply}"
                    );
                }
            }
        }
        let off = Gate::allowing(&[]);
        assert!(!off.enabled());
        assert_eq!(off, Gate::default());
        assert_eq!(off.check(br#"{"kind": "stop"}"#), Err(Refusal::Disabled));
        assert_eq!(Refusal::Disabled.json()["reason"], "commands-disabled");
    }

    #[test]
    fn malformed_commands_are_refused_with_what_is_wrong() {
        let gate = Gate::allowing(&CommandKind::ALL);
        for (payload, says) in [
            (&b"not json"[..], "not a JSON command object"),
            (br#"{"heading_rad": 1}"#, "kind: a command kind name"),
            (br#"{"kind": "self-destruct"}"#, "is not a command"),
            (
                br#"{"kind": "set-heading"}"#,
                "heading_rad: a finite number",
            ),
            (
                br#"{"kind": "set-speed", "speed_bl_s": "fast"}"#,
                "speed_bl_s",
            ),
            (
                br#"{"kind": "set-mode", "mode": "failsafe-off"}"#,
                "is not a mode",
            ),
            (br#"{"kind": "upload-mission", "waypoints": []}"#, "0 given"),
            (
                br#"{"kind": "upload-mission", "waypoints": [[1]]}"#,
                "each one",
            ),
        ] {
            match gate.check(payload) {
                Err(Refusal::Malformed(m)) => assert!(m.contains(says), "{m}"),
                other => panic!("{}: {other:?}", String::from_utf8_lossy(payload)),
            }
        }
    }

    #[test]
    fn the_daemons_reply_reaches_shore_with_its_reason() {
        let ok = reply_json(&CommandReply::accepted("idle"));
        assert_eq!(
            ok,
            json!({"accepted": true, "by": "daemon", "reason": null, "message": "idle"})
        );
        let no = reply_json(&CommandReply::rejected(
            RejectReason::OutOfRange,
            "speed 9 BL/s",
        ));
        assert_eq!(no["accepted"], false);
        assert_eq!(no["reason"], RejectReason::OutOfRange.name());
        assert_eq!(no["message"], "speed 9 BL/s");
    }
}
