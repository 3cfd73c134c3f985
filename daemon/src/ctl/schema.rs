//! JSON Schemas of recorded messages, and the recorded form of a message, so that Foxglove
//! (and Lichtblick) open `scomberctl record` files as they are.
//!
//! Foxglove's JSON Schema parser takes exactly one type per field (no `["number", "null"]`) and
//! no `null` type, so an unknown value cannot be written as `null`: **an unknown value (NaN on
//! the bus) is omitted from the recorded message**, and its property is not `required` in the
//! schema. Which fields may be unknown: every floating-point quantity (`"type": "number"`).
//! Integers (stamps, sequences, counts, raw enum values), names (`"type": "string"`) and flags
//! are always there. An event's `fault` (fault kinds only) and `old`/`new` names (mode, fault
//! and link kinds only) are omitted where the kind has none; its raw `old_value`/`new_value`
//! (integers: modes, fault bit sets, waypoint indices, link states) are always there.

use serde_json::{Map, Value, json};

use crate::bus::{Event, VehicleState};
use crate::vocabulary::{Fault, FaultSet, Mode};

use super::view;

/// Name of the state schema in a recording.
pub const STATE_SCHEMA_NAME: &str = "scomber.VehicleState";
/// Name of the event schema in a recording.
pub const EVENT_SCHEMA_NAME: &str = "scomber.Event";

/// Event properties a kind may lack.
const EVENT_OPTIONAL: [&str; 3] = ["fault", "old", "new"];

/// `message` as recorded: every `null` (unknown) member removed, at every depth.
pub fn recorded(message: &Value) -> Value {
    match message {
        Value::Object(map) => Value::Object(
            map.iter()
                .filter(|(_, v)| !v.is_null())
                .map(|(k, v)| (k.clone(), recorded(v)))
                .collect(),
        ),
        other => other.clone(),
    }
}

/// The schema of recorded states.
pub fn state_schema() -> Value {
    // Every field known (no NaN), so each value shows its JSON type.
    let sample = view::state_json(&VehicleState::default());
    with_title(
        derive(&sample, &|_, v| v.is_f64()),
        STATE_SCHEMA_NAME,
        "scomberd's VehicleState (daemon/src/bus/README.md); unknown numbers omitted",
    )
}

/// The schema of recorded events.
pub fn event_schema() -> Value {
    // A kind that carries every optional field, so each shows its type.
    let sample = view::event_json(&Event::fault(
        0,
        true,
        Fault::LinkDown,
        FaultSet::EMPTY,
        FaultSet(Fault::LinkDown as u32),
    ));
    debug_assert!(
        view::event_json(&Event::mode_changed(0, Mode::Idle, Mode::Manual))["old"].is_string()
    );
    with_title(
        derive(&sample, &|key, _| EVENT_OPTIONAL.contains(&key)),
        EVENT_SCHEMA_NAME,
        "a scomberd Event; fault, old and new omitted where the kind has none",
    )
}

fn with_title(mut schema: Value, title: &str, description: &str) -> Value {
    if let Value::Object(map) = &mut schema {
        map.insert("title".into(), json!(title));
        map.insert("description".into(), json!(description));
    }
    schema
}

/// The schema of `sample`'s shape: one type per field (`integer` for whole numbers written as
/// integers, `number` for floats), arrays of strings; a property is required unless
/// `optional(key, value)`.
fn derive(sample: &Value, optional: &dyn Fn(&str, &Value) -> bool) -> Value {
    match sample {
        Value::Object(map) => {
            let properties: Map<String, Value> = map
                .iter()
                .map(|(k, v)| {
                    let mut field = derive(v, optional);
                    if optional(k, v)
                        && let Value::Object(f) = &mut field
                    {
                        f.insert("description".into(), json!("omitted when unknown"));
                    }
                    (k.clone(), field)
                })
                .collect();
            let required: Vec<&String> = map
                .iter()
                .filter(|(k, v)| !optional(k, v))
                .map(|(k, _)| k)
                .collect();
            json!({
                "type": "object",
                "properties": properties,
                "required": required,
                "additionalProperties": false,
            })
        }
        Value::Number(n) if n.is_f64() => json!({"type": "number"}),
        Value::Number(_) => json!({"type": "integer"}),
        Value::Bool(_) => json!({"type": "boolean"}),
        Value::String(_) => json!({"type": "string"}),
        Value::Array(_) => json!({"type": "array", "items": {"type": "string"}}),
        // A sample must show every field's type; a null would make the schema unusable.
        Value::Null => json!({}),
    }
}

/// Why `value` does not satisfy `schema` (empty: it does). Covers what [`state_schema`] and
/// [`event_schema`] use: `type` (one of object, array, string, number, integer, boolean),
/// `properties`, `required`, `additionalProperties: false`, `items`.
pub fn validate(schema: &Value, value: &Value) -> Vec<String> {
    let mut errors = Vec::new();
    check(schema, value, "$", &mut errors);
    errors
}

fn check(schema: &Value, value: &Value, at: &str, errors: &mut Vec<String>) {
    let ty = schema["type"].as_str().unwrap_or("");
    let ok = match ty {
        "object" => value.is_object(),
        "array" => value.is_array(),
        "string" => value.is_string(),
        "number" => value.is_number(),
        "integer" => value.is_u64() || value.is_i64(),
        "boolean" => value.is_boolean(),
        other => {
            errors.push(format!("{at}: schema type {other:?} not understood"));
            return;
        }
    };
    if !ok {
        errors.push(format!("{at}: {value} is not of type {ty}"));
        return;
    }
    if let (Some(map), Some(props)) = (value.as_object(), schema["properties"].as_object()) {
        for key in schema["required"].as_array().into_iter().flatten() {
            if let Some(key) = key.as_str()
                && !map.contains_key(key)
            {
                errors.push(format!("{at}: required {key:?} missing"));
            }
        }
        for (key, v) in map {
            match props.get(key) {
                Some(s) => check(s, v, &format!("{at}.{key}"), errors),
                None if schema["additionalProperties"] == json!(false) => {
                    errors.push(format!("{at}: {key:?} not in the schema"))
                }
                None => {}
            }
        }
    }
    if let (Some(items), Some(item_schema)) = (value.as_array(), schema.get("items")) {
        for (i, v) in items.iter().enumerate() {
            check(item_schema, v, &format!("{at}[{i}]"), errors);
        }
    }
}

/// Checks every message of the MCAP recording at `path` against the JSON Schema its channel
/// names (read from the file itself); returns how many were checked, or the first problems.
pub fn check_recording(path: &std::path::Path) -> Result<usize, String> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {name}: {e}"))?;
    let stream = mcap::MessageStream::new(&bytes).map_err(|e| format!("{name}: {e}"))?;
    let mut checked = 0;
    let mut problems = Vec::new();
    for message in stream {
        let message = message.map_err(|e| format!("{name}: {e}"))?;
        let topic = &message.channel.topic;
        let Some(schema) = message.channel.schema.as_ref() else {
            problems.push(format!("{topic}: channel without a schema"));
            continue;
        };
        if schema.encoding != "jsonschema" || message.channel.message_encoding != "json" {
            problems.push(format!(
                "{topic}: schema {:?} / message {:?}, expected jsonschema / json",
                schema.encoding, message.channel.message_encoding
            ));
            continue;
        }
        let schema: Value = serde_json::from_slice(&schema.data)
            .map_err(|e| format!("{topic}: schema is not JSON: {e}"))?;
        let value: Value = match serde_json::from_slice(&message.data) {
            Ok(v) => v,
            Err(e) => {
                problems.push(format!("{topic} #{}: not JSON: {e}", message.sequence));
                continue;
            }
        };
        problems.extend(
            validate(&schema, &value)
                .into_iter()
                .map(|e| format!("{topic} #{}: {e}", message.sequence)),
        );
        checked += 1;
        if problems.len() > 20 {
            break;
        }
    }
    if problems.is_empty() {
        Ok(checked)
    } else {
        Err(problems.join("\n"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bus::EventKind;
    use crate::vocabulary::LinkState;

    /// What the JSON Schema parser of Foxglove Studio (open source, `parseJsonSchema` of its
    /// mcap-support package) and of Lichtblick accepts, as rules:
    /// 1. The root and every nested object schema has `"type": "object"` (the string) and a
    ///    `properties` map.
    /// 2. Every property has a `type` that is a single string, one of `boolean`, `string`,
    ///    `number`, `integer`, `object`, `array` (an array of types such as `["number","null"]`,
    ///    the type `null` or a missing type is an "Unsupported type" error), unless it is a
    ///    `oneOf` whose alternatives all have a numeric `const`.
    /// 3. A `string` property has no `contentEncoding` other than `base64`.
    /// 4. An `array` property has `items` whose `type` is one of `boolean`, `string` (without
    ///    `contentEncoding`), `number`, `integer`, `object` (then rule 1 for the items).
    /// 5. Other keywords (`required`, `additionalProperties`, `title`, `description`) are
    ///    ignored by the parser, so they may be there.
    fn foxglove_accepts(schema: &Value, at: &str) -> Result<(), String> {
        if schema["type"] != "object" {
            return Err(format!(
                "{at}: expected \"type\": \"object\", got {}",
                schema["type"]
            ));
        }
        let props = schema["properties"]
            .as_object()
            .ok_or_else(|| format!("{at}: no properties map"))?;
        for (name, field) in props {
            let here = format!("{at}.{name}");
            if let Some(alternatives) = field["oneOf"].as_array() {
                if alternatives.iter().all(|a| a["const"].is_number()) {
                    continue;
                }
                return Err(format!(
                    "{here}: oneOf alternatives must have number values"
                ));
            }
            match field["type"].as_str() {
                Some("boolean" | "number" | "integer") => {}
                Some("string") => match field.get("contentEncoding") {
                    None => {}
                    Some(e) if e == "base64" => {}
                    Some(e) => return Err(format!("{here}: unsupported contentEncoding {e}")),
                },
                Some("object") => foxglove_accepts(field, &here)?,
                Some("array") => {
                    let items = &field["items"];
                    match items["type"].as_str() {
                        Some("boolean" | "number" | "integer") => {}
                        Some("string") if items.get("contentEncoding").is_none() => {}
                        Some("object") => foxglove_accepts(items, &here)?,
                        _ => return Err(format!("{here}: unsupported array item {items}")),
                    }
                }
                _ => return Err(format!("{here}: unsupported type {}", field["type"])),
            }
        }
        Ok(())
    }

    #[test]
    fn both_schemas_follow_the_foxglove_parser_rules() {
        for schema in [state_schema(), event_schema()] {
            foxglove_accepts(&schema, "$").unwrap_or_else(|e| panic!("{e}\n{schema:#}"));
        }
    }

    #[test]
    fn the_rules_catch_what_foxglove_refuses() {
        let bad = [
            json!({"type": "object", "properties": {"v": {"type": ["number", "null"]}}}),
            json!({"type": "object", "properties": {"v": {"type": "null"}}}),
            json!({"type": "object", "properties": {"v": {}}}),
            json!({"type": "object", "properties": {"v": {"type": "array", "items": {}}}}),
            json!({"type": "object", "properties": {"o": {"type": "object"}}}),
            json!({"type": ["object"], "properties": {}}),
        ];
        for schema in bad {
            assert!(foxglove_accepts(&schema, "$").is_err(), "{schema}");
        }
    }

    #[test]
    fn unknowns_are_omitted_and_known_values_kept() {
        let r = recorded(&view::state_json(&VehicleState::unknown()));
        assert!(r.get("battery_v").is_none(), "{r}");
        assert!(r["fin"].get("motor_hz_measured").is_none());
        assert_eq!(r["mode"], "idle");
        assert_eq!(r["fin"]["motor_hz_commanded"], 0.0);
        let schema = state_schema();
        assert_eq!(schema["properties"]["battery_v"]["type"], "number");
        assert_eq!(schema["properties"]["sequence"]["type"], "integer");
        let required = schema["required"].as_array().expect("required");
        assert!(required.contains(&json!("sequence")));
        assert!(!required.contains(&json!("battery_v")));
    }

    /// States and events of every kind, as the daemon can send them.
    fn messages() -> Vec<(Value, &'static str)> {
        let mut out = Vec::new();
        for s in [
            VehicleState::unknown(),
            VehicleState::default(),
            VehicleState {
                heading_rad: 1.0,
                fault_flags: u32::MAX,
                fin_direction: 7,
                mode: 99,
                ..VehicleState::unknown()
            },
        ] {
            out.push((recorded(&view::state_json(&s)), "state"));
        }
        for kind in EventKind::ALL {
            out.push((
                recorded(&view::event_json(&Event::new(3, kind, 1, 2))),
                "event",
            ));
        }
        out.push((
            recorded(&view::event_json(&Event::fault(
                4,
                false,
                Fault::ImuStale,
                FaultSet(1),
                FaultSet(0),
            ))),
            "event",
        ));
        let link = Event::new(
            5,
            EventKind::LinkStateChanged,
            LinkState::Up as i64,
            LinkState::Down as i64,
        );
        out.push((recorded(&view::event_json(&link)), "event"));
        out.push((
            recorded(&view::event_json(&Event {
                kind: 77,
                ..Event::default()
            })),
            "event",
        ));
        out
    }

    #[test]
    fn every_message_the_daemon_can_send_satisfies_its_schema() {
        let (state, event) = (state_schema(), event_schema());
        for (m, which) in messages() {
            let schema = if which == "state" { &state } else { &event };
            let errors = validate(schema, &m);
            assert!(errors.is_empty(), "{m}: {errors:?}");
        }
    }

    #[test]
    fn a_recording_passes_its_own_schemas_message_by_message() {
        let mut buf = std::io::Cursor::new(Vec::new());
        let mut rec =
            super::super::record::Recorder::new(&mut buf, "mem".to_string()).expect("writer");
        for s in [VehicleState::unknown(), VehicleState::default()] {
            rec.state(&s).expect("state");
        }
        for kind in EventKind::ALL {
            rec.event(&Event::new(3, kind, 1, 2)).expect("event");
        }
        rec.finish().expect("finish");
        let path = std::env::temp_dir().join(format!("scomber-schema-{}.mcap", std::process::id()));
        std::fs::write(&path, buf.into_inner()).expect("write");
        let checked = check_recording(&path);
        let _ = std::fs::remove_file(&path);
        assert_eq!(checked, Ok(2 + EventKind::ALL.len()));

        // And a message the schema refuses is reported with its topic.
        let mut buf = std::io::Cursor::new(Vec::new());
        let mut writer = mcap::Writer::new(&mut buf).expect("writer");
        let id = writer
            .add_schema(
                STATE_SCHEMA_NAME,
                "jsonschema",
                state_schema().to_string().as_bytes(),
            )
            .expect("schema");
        let channel = writer
            .add_channel(id, "/scomber/state", "json", &Default::default())
            .expect("channel");
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: 1,
            log_time: 0,
            publish_time: 0,
        };
        writer
            .write_to_known_channel(&header, br#"{"type":"state","battery_v":null}"#)
            .expect("message");
        writer.finish().expect("finish");
        drop(writer);
        std::fs::write(&path, buf.into_inner()).expect("write");
        let checked = check_recording(&path);
        let _ = std::fs::remove_file(&path);
        let err = checked.expect_err("a null and missing fields are refused");
        assert!(err.contains("/scomber/state #1"), "{err}");
        assert!(err.contains("battery_v"), "{err}");
    }

    #[test]
    fn the_validator_finds_wrong_types_missing_and_extra_fields() {
        let schema = event_schema();
        let good = recorded(&view::event_json(&Event::new(
            3,
            EventKind::WaypointReached,
            2,
            3,
        )));
        assert!(validate(&schema, &good).is_empty());
        assert_eq!(good["old_value"], 2, "waypoint indices are numbers");
        assert!(
            good.get("old").is_none() && good.get("fault").is_none(),
            "{good}"
        );
        let mut wrong = good.clone();
        wrong["old_value"] = json!("2");
        assert_eq!(validate(&schema, &wrong).len(), 1);
        let mut missing = good.clone();
        missing.as_object_mut().expect("object").remove("sequence");
        assert_eq!(validate(&schema, &missing).len(), 1);
        let mut extra = good;
        extra["surprise"] = json!(1);
        assert_eq!(validate(&schema, &extra).len(), 1);
        let mut fault_number = recorded(&view::event_json(&Event::fault(
            4,
            true,
            Fault::ImuStale,
            FaultSet(0),
            FaultSet(1),
        )));
        assert_eq!(fault_number["fault"], "imu-stale");
        fault_number["fault"] = json!(1);
        assert_eq!(validate(&schema, &fault_number).len(), 1);
    }
}
