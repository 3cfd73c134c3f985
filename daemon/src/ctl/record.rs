//! Recording the bus to MCAP and exporting recordings.
//!
//! Each state and event is written as a JSON message (the objects of [`super::view`]) on the
//! topics `/scomber/state` and `/scomber/events`, in their recorded form with their JSON Schemas
//! ([`super::schema`]: unknown values omitted, one type per field), so Foxglove Studio opens
//! the file as it is. MCAP `log_time` is the wall-clock receive time
//! (CLOCK_REALTIME ns, so viewers show real dates); `publish_time` is the message's own
//! CLOCK_MONOTONIC `stamp_ns`.

use std::collections::BTreeMap;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

use serde_json::Value;

use crate::bus::{Event, VehicleState};

use super::{schema, view};

pub const STATE_TOPIC: &str = "/scomber/state";
pub const EVENTS_TOPIC: &str = "/scomber/events";

#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("cannot create {path}: {source}")]
    Create {
        path: String,
        source: std::io::Error,
    },
    #[error("cannot read {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("MCAP error in {path}: {detail}")]
    Mcap { path: String, detail: String },
    #[error("{path}: message {sequence} on {topic} is not valid JSON: {detail}")]
    BadMessage {
        path: String,
        topic: String,
        sequence: u32,
        detail: String,
    },
}

fn realtime_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

/// Writes states and events into an MCAP file.
pub struct Recorder<W: Write + Seek> {
    writer: mcap::Writer<W>,
    path: String,
    state_channel: u16,
    events_channel: u16,
    states: u32,
    events: u32,
}

impl Recorder<BufWriter<std::fs::File>> {
    pub fn create(path: &Path) -> Result<Self, RecordError> {
        let name = path.display().to_string();
        let file = std::fs::File::create(path).map_err(|source| RecordError::Create {
            path: name.clone(),
            source,
        })?;
        Recorder::new(BufWriter::new(file), name)
    }
}

impl<W: Write + Seek> Recorder<W> {
    pub fn new(out: W, path: String) -> Result<Self, RecordError> {
        let mcap_err = |e: mcap::McapError| RecordError::Mcap {
            path: path.clone(),
            detail: e.to_string(),
        };
        let mut writer = mcap::Writer::new(out).map_err(mcap_err)?;
        let state_schema = schema::state_schema().to_string();
        let event_schema = schema::event_schema().to_string();
        let no_metadata = BTreeMap::new();
        let s = writer
            .add_schema(
                schema::STATE_SCHEMA_NAME,
                "jsonschema",
                state_schema.as_bytes(),
            )
            .map_err(mcap_err)?;
        let state_channel = writer
            .add_channel(s, STATE_TOPIC, "json", &no_metadata)
            .map_err(mcap_err)?;
        let e = writer
            .add_schema(
                schema::EVENT_SCHEMA_NAME,
                "jsonschema",
                event_schema.as_bytes(),
            )
            .map_err(mcap_err)?;
        let events_channel = writer
            .add_channel(e, EVENTS_TOPIC, "json", &no_metadata)
            .map_err(mcap_err)?;
        Ok(Recorder {
            writer,
            path,
            state_channel,
            events_channel,
            states: 0,
            events: 0,
        })
    }

    fn write(
        &mut self,
        channel: u16,
        sequence: u32,
        stamp_ns: u64,
        data: &Value,
    ) -> Result<(), RecordError> {
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence,
            log_time: realtime_ns(),
            publish_time: stamp_ns,
        };
        self.writer
            .write_to_known_channel(&header, data.to_string().as_bytes())
            .map_err(|e| RecordError::Mcap {
                path: self.path.clone(),
                detail: e.to_string(),
            })
    }

    pub fn state(&mut self, state: &VehicleState) -> Result<(), RecordError> {
        self.states += 1;
        let (channel, seq) = (self.state_channel, self.states);
        let message = schema::recorded(&view::state_json(state));
        self.write(channel, seq, state.stamp_ns, &message)
    }

    pub fn event(&mut self, event: &Event) -> Result<(), RecordError> {
        self.events += 1;
        let (channel, seq) = (self.events_channel, self.events);
        let message = schema::recorded(&view::event_json(event));
        self.write(channel, seq, event.stamp_ns, &message)
    }

    /// (states, events) written so far.
    pub fn counts(&self) -> (u32, u32) {
        (self.states, self.events)
    }

    /// Writes the summary and footer: the file is complete and valid.
    pub fn finish(mut self) -> Result<(u32, u32), RecordError> {
        self.writer.finish().map_err(|e| RecordError::Mcap {
            path: self.path.clone(),
            detail: e.to_string(),
        })?;
        Ok((self.states, self.events))
    }
}

/// The JSON messages of `topic` in a recording, in file order.
pub fn read_topic(path: &Path, topic: &str) -> Result<Vec<Value>, RecordError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| RecordError::Read {
        path: name.clone(),
        source,
    })?;
    let stream = mcap::MessageStream::new(&bytes).map_err(|e| RecordError::Mcap {
        path: name.clone(),
        detail: e.to_string(),
    })?;
    let mut out = Vec::new();
    for message in stream {
        let message = message.map_err(|e| RecordError::Mcap {
            path: name.clone(),
            detail: e.to_string(),
        })?;
        if message.channel.topic != topic {
            continue;
        }
        let value: Value =
            serde_json::from_slice(&message.data).map_err(|e| RecordError::BadMessage {
                path: name.clone(),
                topic: topic.to_string(),
                sequence: message.sequence,
                detail: e.to_string(),
            })?;
        out.push(value);
    }
    Ok(out)
}

/// Flattens nested objects to `a.b` keys (arrays joined with `;`), in key order.
fn flatten(prefix: &str, value: &Value, out: &mut Vec<(String, String)>) {
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, v, out);
            }
        }
        Value::Array(items) => {
            let joined: Vec<String> = items
                .iter()
                .map(|v| {
                    v.as_str()
                        .map(str::to_string)
                        .unwrap_or_else(|| v.to_string())
                })
                .collect();
            out.push((prefix.to_string(), joined.join(";")));
        }
        Value::String(s) => out.push((prefix.to_string(), s.clone())),
        Value::Null => out.push((prefix.to_string(), String::new())),
        other => out.push((prefix.to_string(), other.to_string())),
    }
}

fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// Writes messages as CSV: a header of flattened keys (every key of any message, in order of
/// first appearance: a recording omits unknown values), one row per message, unknown values
/// empty.
pub fn write_csv(messages: &[Value], out: &mut dyn Write) -> std::io::Result<()> {
    if messages.is_empty() {
        return Ok(());
    }
    let mut keys: Vec<String> = Vec::new();
    let mut seen = std::collections::BTreeSet::new();
    for message in messages {
        let mut columns = Vec::new();
        flatten("", message, &mut columns);
        for (k, _) in columns {
            if seen.insert(k.clone()) {
                keys.push(k);
            }
        }
    }
    writeln!(
        out,
        "{}",
        keys.iter()
            .map(|k| csv_field(k))
            .collect::<Vec<_>>()
            .join(",")
    )?;
    for message in messages {
        let mut fields = Vec::new();
        flatten("", message, &mut fields);
        let row: BTreeMap<String, String> = fields.into_iter().collect();
        let line: Vec<String> = keys
            .iter()
            .map(|k| csv_field(row.get(k).map(String::as_str).unwrap_or("")))
            .collect();
        writeln!(out, "{}", line.join(","))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_recording_reads_back_with_its_schema_shape() {
        let mut buf = std::io::Cursor::new(Vec::new());
        let mut rec = Recorder::new(&mut buf, "mem".to_string()).expect("writer");
        for i in 1..=3 {
            rec.state(&VehicleState {
                sequence: i,
                x_m: i as f64,
                ..VehicleState::unknown()
            })
            .expect("write");
        }
        rec.event(&Event::mode_changed(
            5,
            crate::vocabulary::Mode::Idle,
            crate::vocabulary::Mode::Manual,
        ))
        .expect("write");
        assert_eq!(rec.finish().expect("finish"), (3, 1));
        let dir = std::env::temp_dir().join(format!("scomber-rec-{}.mcap", std::process::id()));
        std::fs::write(&dir, buf.into_inner()).expect("write file");
        let states = read_topic(&dir, STATE_TOPIC).expect("read");
        assert_eq!(states.len(), 3);
        assert_eq!(states[2]["x_m"], 3.0);
        assert!(states[0]["battery_v"].is_null());
        let events = read_topic(&dir, EVENTS_TOPIC).expect("read");
        assert_eq!(events[0]["new"], "manual");

        let mut csv = Vec::new();
        write_csv(&states, &mut csv).expect("csv");
        let csv = String::from_utf8(csv).expect("utf-8");
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 4);
        let header: Vec<&str> = lines[0].split(',').collect();
        let col = header.iter().position(|h| *h == "x_m").expect("x_m column");
        assert_eq!(lines[3].split(',').nth(col), Some("3.0"));
        assert!(header.contains(&"fin.motor_hz_commanded"));
        let _ = std::fs::remove_file(&dir);

        // A field unknown in the first message (omitted) still gets its column.
        let later = vec![
            serde_json::json!({"a": 1}),
            serde_json::json!({"a": 2, "battery_v": 12.5}),
        ];
        let mut csv = Vec::new();
        write_csv(&later, &mut csv).expect("csv");
        assert_eq!(
            String::from_utf8(csv).expect("utf-8"),
            "a,battery_v\n1,\n2,12.5\n"
        );
    }
}
