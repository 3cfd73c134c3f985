//! Recording the bus to MCAP and exporting recordings.
//!
//! Each state and event is written as a JSON message (the objects of [`super::view`]) on the
//! topics `/scomber/state` and `/scomber/events`, in their recorded form with their JSON Schemas
//! ([`super::schema`]: unknown values omitted, one type per field), so Foxglove Studio opens
//! the file as it is. MCAP `log_time` is the wall-clock time of the message's own stamp
//! (CLOCK_REALTIME ns, so viewers show real dates: `stamp_ns` moved to the wall clock by the
//! current offset between the two clocks), so the event history a recording starts with keeps
//! the times the events happened, before the recording began; `publish_time` is the message's
//! CLOCK_MONOTONIC `stamp_ns`.
//!
//! Crash safety: messages go into MCAP chunks of at most [`CHUNK_MAX_MESSAGES`] messages or
//! [`CHUNK_MAX_AGE`] of recording, whichever comes first; each chunk is written and flushed to
//! the file as it completes (the schemas and channels in a first chunk at once). Whatever ends
//! the recording (SIGKILL, a full disk, a crash), the file holds every completed chunk, and
//! `export` reads a file without its summary or with a torn last chunk up to its last complete
//! chunk. The most that can be lost is the chunk in progress: [`CHUNK_MAX_AGE`] (1 s) of
//! recording, at most [`CHUNK_MAX_MESSAGES`] messages. A power cut can lose more (what the
//! kernel had not written to the disk yet).

use std::collections::BTreeMap;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

use serde_json::Value;

use crate::bus::{Event, VehicleState};

use super::{schema, view};

/// A chunk is closed and flushed after this many messages.
pub const CHUNK_MAX_MESSAGES: u32 = 250;
/// A chunk is closed and flushed once its first message is this old.
pub const CHUNK_MAX_AGE: std::time::Duration = std::time::Duration::from_secs(1);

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
    #[error(
        "no space left on the device (ENOSPC) writing {path}: recording stopped; the file is \
         readable up to its last completed chunk"
    )]
    DiskFull { path: String },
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

/// The CLOCK_REALTIME ns of a CLOCK_MONOTONIC stamp (taken on this machine), by the clocks'
/// offset now; an unknown (0) or future stamp is "now".
fn wall_time_of(stamp_ns: u64) -> u64 {
    let now_mono = crate::bus::monotonic_ns();
    let age = if stamp_ns == 0 {
        0
    } else {
        now_mono.saturating_sub(stamp_ns)
    };
    realtime_ns().saturating_sub(age)
}

/// Writes states and events into an MCAP file.
pub struct Recorder<W: Write + Seek> {
    writer: mcap::Writer<W>,
    path: String,
    state_channel: u16,
    events_channel: u16,
    states: u32,
    events: u32,
    /// Messages in the chunk in progress, and when its first one was written.
    chunk_messages: u32,
    chunk_started: Option<std::time::Instant>,
    max_chunk_messages: u32,
}

/// The error for a failed MCAP write, naming a full disk.
fn mcap_error(path: &str, e: mcap::McapError) -> RecordError {
    const ENOSPC: i32 = 28;
    match &e {
        mcap::McapError::Io(io) if io.raw_os_error() == Some(ENOSPC) => RecordError::DiskFull {
            path: path.to_string(),
        },
        _ => RecordError::Mcap {
            path: path.to_string(),
            detail: e.to_string(),
        },
    }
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
        Self::with_chunk_messages(out, path, CHUNK_MAX_MESSAGES)
    }

    /// A recorder whose chunks close after `max_chunk_messages` messages (or
    /// [`CHUNK_MAX_AGE`]).
    pub fn with_chunk_messages(
        out: W,
        path: String,
        max_chunk_messages: u32,
    ) -> Result<Self, RecordError> {
        let mcap_err = |e: mcap::McapError| mcap_error(&path, e);
        // Chunks are closed by message count and age here, never by the library's size limit
        // alone (its default, 768 KiB, would be minutes of recording).
        let mut writer = mcap::WriteOptions::new()
            .chunk_size(None)
            .create(out)
            .map_err(mcap_err)?;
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
        // Schemas and channels in a first, complete chunk: readable from the start.
        writer.flush().map_err(mcap_err)?;
        Ok(Recorder {
            writer,
            path,
            state_channel,
            events_channel,
            states: 0,
            events: 0,
            chunk_messages: 0,
            chunk_started: None,
            max_chunk_messages: max_chunk_messages.max(1),
        })
    }

    /// Close and flush the chunk in progress if it is full or old enough.
    fn end_chunk_if_due(&mut self) -> Result<(), RecordError> {
        let old = self
            .chunk_started
            .is_some_and(|t| t.elapsed() >= CHUNK_MAX_AGE);
        if self.chunk_messages >= self.max_chunk_messages || old {
            self.writer.flush().map_err(|e| mcap_error(&self.path, e))?;
            self.chunk_messages = 0;
            self.chunk_started = None;
        }
        Ok(())
    }

    /// Writes `data`, logged at `log_time` (CLOCK_REALTIME ns), published at `stamp_ns`.
    fn write(
        &mut self,
        channel: u16,
        sequence: u32,
        log_time: u64,
        stamp_ns: u64,
        data: &Value,
    ) -> Result<(), RecordError> {
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence,
            log_time,
            publish_time: stamp_ns,
        };
        self.writer
            .write_to_known_channel(&header, data.to_string().as_bytes())
            .map_err(|e| mcap_error(&self.path, e))?;
        self.chunk_messages += 1;
        self.chunk_started
            .get_or_insert_with(std::time::Instant::now);
        self.end_chunk_if_due()
    }

    pub fn state(&mut self, state: &VehicleState) -> Result<(), RecordError> {
        self.states += 1;
        let (channel, seq) = (self.state_channel, self.states);
        let message = schema::recorded(&view::state_json(state));
        self.write(
            channel,
            seq,
            wall_time_of(state.stamp_ns),
            state.stamp_ns,
            &message,
        )
    }

    pub fn event(&mut self, event: &Event) -> Result<(), RecordError> {
        self.events += 1;
        let (channel, seq) = (self.events_channel, self.events);
        let message = schema::recorded(&view::event_json(event));
        self.write(
            channel,
            seq,
            wall_time_of(event.stamp_ns),
            event.stamp_ns,
            &message,
        )
    }

    /// A state already in its recorded form, received from another machine (a gateway's
    /// `scomber/<id>/state`): logged at the wall-clock time it arrived here, since its
    /// `stamp_ns` is the vehicle's CLOCK_MONOTONIC, not this machine's.
    pub fn recorded_state(&mut self, message: &Value) -> Result<(), RecordError> {
        self.states += 1;
        let (channel, seq) = (self.state_channel, self.states);
        let stamp_ns = message["stamp_ns"].as_u64().unwrap_or(0);
        self.write(channel, seq, realtime_ns(), stamp_ns, message)
    }

    /// An event already in its recorded form, received from another machine (see
    /// [`Self::recorded_state`]).
    pub fn recorded_event(&mut self, message: &Value) -> Result<(), RecordError> {
        self.events += 1;
        let (channel, seq) = (self.events_channel, self.events);
        let stamp_ns = message["stamp_ns"].as_u64().unwrap_or(0);
        self.write(channel, seq, realtime_ns(), stamp_ns, message)
    }

    /// (states, events) written so far.
    pub fn counts(&self) -> (u32, u32) {
        (self.states, self.events)
    }

    /// Writes the summary and footer: the file is complete and valid.
    pub fn finish(mut self) -> Result<(u32, u32), RecordError> {
        self.writer
            .finish()
            .map_err(|e| mcap_error(&self.path, e))?;
        Ok((self.states, self.events))
    }
}

/// The JSON messages of `topic` in a recording, in file order (up to the last complete chunk
/// of a damaged file: see [`read_topic_recovering`]).
pub fn read_topic(path: &Path, topic: &str) -> Result<Vec<Value>, RecordError> {
    read_topic_recovering(path, topic).map(|(messages, _)| messages)
}

/// The JSON messages of `topic`, in file order, and what was wrong with the file if it ended
/// early (a recording cut by SIGKILL, a crash or a full disk has no summary and maybe a torn
/// last chunk): every message before the first unreadable record is returned.
pub fn read_topic_recovering(
    path: &Path,
    topic: &str,
) -> Result<(Vec<Value>, Option<String>), RecordError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| RecordError::Read {
        path: name.clone(),
        source,
    })?;
    // Without the end magic check: a recording that did not finish has none.
    let stream =
        mcap::MessageStream::new_with_options(&bytes, mcap::read::Options::IgnoreEndMagic.into())
            .map_err(|e| RecordError::Mcap {
            path: name.clone(),
            detail: e.to_string(),
        })?;
    let mut out = Vec::new();
    let mut damage = None;
    for message in stream {
        let message = match message {
            Ok(m) => m,
            Err(e) => {
                damage = Some(format!(
                    "{name} ends early ({e}): read up to its last complete chunk, {} messages \
                     of {topic}",
                    out.len()
                ));
                break;
            }
        };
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
    Ok((out, damage))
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

    /// A file as the kernel has it: what the process wrote, whatever it still buffered.
    #[derive(Clone, Default)]
    struct Kernel(std::rc::Rc<std::cell::RefCell<std::io::Cursor<Vec<u8>>>>);

    impl Write for Kernel {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.borrow_mut().write(buf)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl Seek for Kernel {
        fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
            self.0.borrow_mut().seek(pos)
        }
    }

    #[test]
    fn a_killed_recording_reads_back_all_but_its_last_chunk() {
        let kernel = Kernel::default();
        let per_chunk = 10u32;
        let mut rec = Recorder::with_chunk_messages(
            BufWriter::new(kernel.clone()),
            "killed".to_string(),
            per_chunk,
        )
        .expect("writer");
        // Two chunks complete, a third in progress when the process dies.
        for i in 1..=(2 * per_chunk + 5) {
            rec.state(&VehicleState {
                sequence: u64::from(i),
                ..VehicleState::unknown()
            })
            .expect("write");
        }
        let on_disk = kernel.0.borrow().get_ref().clone();
        // SIGKILL: nothing more reaches the file (no finish, no drop).
        std::mem::forget(rec);
        let path = std::env::temp_dir().join(format!("scomber-killed-{}.mcap", std::process::id()));
        std::fs::write(&path, &on_disk).expect("write file");
        let (states, damage) = read_topic_recovering(&path, STATE_TOPIC).expect("readable");
        let sequences: Vec<u64> = states
            .iter()
            .filter_map(|s| s["sequence"].as_u64())
            .collect();
        assert_eq!(
            sequences,
            (1..=u64::from(2 * per_chunk)).collect::<Vec<_>>()
        );
        assert!(damage.is_some(), "an unfinished file is reported");
        // A file cut in the middle of a chunk (a full disk) reads the same way.
        let torn = &on_disk[..on_disk.len() - 7];
        std::fs::write(&path, torn).expect("write file");
        let (states, _) = read_topic_recovering(&path, STATE_TOPIC).expect("readable");
        assert!(states.len() as u32 >= per_chunk, "{}", states.len());
        let _ = std::fs::remove_file(&path);
    }

    #[test]
    fn a_new_recording_is_readable_before_its_first_message() {
        let kernel = Kernel::default();
        let rec =
            Recorder::new(BufWriter::new(kernel.clone()), "empty".to_string()).expect("writer");
        let on_disk = kernel.0.borrow().get_ref().clone();
        std::mem::forget(rec);
        let path = std::env::temp_dir().join(format!("scomber-empty-{}.mcap", std::process::id()));
        std::fs::write(&path, &on_disk).expect("write file");
        let (states, _) = read_topic_recovering(&path, STATE_TOPIC).expect("readable");
        assert!(states.is_empty());
        let _ = std::fs::remove_file(&path);
    }

    #[test]
    fn a_full_disk_is_named() {
        let e = mcap_error(
            "/mnt/full/rec.mcap",
            mcap::McapError::Io(std::io::Error::from_raw_os_error(28)),
        );
        assert!(matches!(e, RecordError::DiskFull { .. }));
        assert!(e.to_string().contains("ENOSPC"), "{e}");
        assert!(e.to_string().contains("last completed chunk"), "{e}");
    }

    #[test]
    fn an_event_from_before_the_recording_keeps_its_own_time() {
        let mut buf = std::io::Cursor::new(Vec::new());
        let mut rec = Recorder::new(&mut buf, "mem".to_string()).expect("writer");
        let now = crate::bus::monotonic_ns();
        let ten_s = 10_000_000_000u64;
        rec.event(&Event::mode_changed(
            now.saturating_sub(ten_s),
            crate::vocabulary::Mode::Idle,
            crate::vocabulary::Mode::Manual,
        ))
        .expect("write");
        rec.finish().expect("finish");
        let bytes = buf.into_inner();
        let wall_now = realtime_ns();
        let logged: Vec<u64> = mcap::MessageStream::new(&bytes)
            .expect("stream")
            .map(|m| m.expect("message").log_time)
            .collect();
        assert_eq!(logged.len(), 1);
        let age_s = wall_now.saturating_sub(logged[0]) as f64 * 1e-9;
        assert!((age_s - 10.0).abs() < 5.0, "logged {age_s} s ago");
    }

    #[test]
    fn a_message_from_another_machine_is_written_as_it_came_and_logged_on_arrival() {
        let mut buf = std::io::Cursor::new(Vec::new());
        let mut rec = Recorder::new(&mut buf, "mem".to_string()).expect("writer");
        // The vehicle's monotonic clock: unrelated to this machine's.
        let state = schema::recorded(&view::state_json(&VehicleState {
            stamp_ns: 7,
            sequence: 3,
            ..VehicleState::unknown()
        }));
        let event = schema::recorded(&view::event_json(&Event::mode_changed(
            5,
            crate::vocabulary::Mode::Idle,
            crate::vocabulary::Mode::Manual,
        )));
        let before = realtime_ns();
        rec.recorded_state(&state).expect("write");
        rec.recorded_event(&event).expect("write");
        assert_eq!(rec.finish().expect("finish"), (1, 1));
        let after = realtime_ns();
        let bytes = buf.into_inner();
        let messages: Vec<(u64, u64, Value)> = mcap::MessageStream::new(&bytes)
            .expect("stream")
            .map(|m| m.expect("message"))
            .map(|m| {
                let data = serde_json::from_slice(&m.data).expect("json");
                (m.log_time, m.publish_time, data)
            })
            .collect();
        assert_eq!(messages.len(), 2);
        assert_eq!(messages[0].2, state);
        assert_eq!(messages[1].2, event);
        assert_eq!((messages[0].1, messages[1].1), (7, 5));
        for (logged, _, _) in &messages {
            assert!(
                (before..=after).contains(logged),
                "{before} {logged} {after}"
            );
        }
    }
}
