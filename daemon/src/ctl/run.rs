//! What each scomberctl command does, over an already-parsed [`Cli`]. Output goes to the given
//! writers so it can be tested; the binary passes stdout/stderr.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::bus::{
    BusError, CommandBus, CommandRequest, EventKind, Ipc, MonitorBus, VehicleState,
    cleanup_stale_resources,
};

use super::cli::{Cli, CtlCommand};
use super::record::{EVENTS_TOPIC, Recorder, STATE_TOPIC, read_topic_recovering, write_csv};
use super::screen;
use super::view;
use crate::mission_file::Mission;

pub const EXIT_OK: i32 = 0;
pub const EXIT_REJECTED: i32 = 1;
pub const EXIT_NO_DAEMON: i32 = 2;
pub const EXIT_BAD_INPUT: i32 = 3;
pub const EXIT_BUS_FAILURE: i32 = 4;

/// How often the monitor polls the state queue.
const MONITOR_POLL: Duration = Duration::from_millis(2);
/// How often the text monitor polls (its frames come at most every `screen::REFRESH_PERIOD`).
const TEXT_POLL: Duration = Duration::from_millis(10);
/// Events kept on the terminal view.
const EVENTS_SHOWN: usize = 8;

/// Output sinks and the stop flag (set by SIGINT/SIGTERM in the binary).
pub struct Io<'a> {
    pub out: &'a mut dyn Write,
    pub err: &'a mut dyn Write,
    pub stop: &'a AtomicBool,
    /// Whether `out` is a terminal (the monitor then redraws in place).
    pub out_is_terminal: bool,
}

/// Runs one command; returns the process exit code.
pub fn run(cli: &Cli, io: &mut Io<'_>) -> i32 {
    match run_inner(cli, io) {
        Ok(code) => code,
        Err(Failure::Bus(e)) => {
            let _ = writeln!(io.err, "scomberctl: {e}");
            match e {
                BusError::NoDaemon { .. } => EXIT_NO_DAEMON,
                BusError::InvalidName { .. } => EXIT_BAD_INPUT,
                _ => EXIT_BUS_FAILURE,
            }
        }
        Err(Failure::BadInput(message)) => {
            let _ = writeln!(io.err, "scomberctl: {message}");
            EXIT_BAD_INPUT
        }
        // The reader went away (e.g. `| head`): nothing more to say.
        Err(Failure::Output) => EXIT_OK,
    }
}

enum Failure {
    Bus(BusError),
    BadInput(String),
    Output,
}

impl From<BusError> for Failure {
    fn from(e: BusError) -> Self {
        Failure::Bus(e)
    }
}
impl From<std::io::Error> for Failure {
    fn from(_: std::io::Error) -> Self {
        Failure::Output
    }
}

fn node_name() -> String {
    format!("scomberctl-{}", std::process::id())
}

fn cleanup() {
    // A crashed daemon's server would otherwise look attached and never answer.
    if let Err(e) = cleanup_stale_resources::<Ipc>() {
        tracing::warn!(error = %e, "stale bus resources could not be checked");
    }
}

fn open(cli: &Cli) -> Result<MonitorBus<Ipc>, BusError> {
    cleanup();
    MonitorBus::<Ipc>::open(&cli.prefix, &node_name())
}

/// A command needs only the command service: however many monitors fill the state and event
/// services, it gets through.
fn open_commands(cli: &Cli) -> Result<CommandBus<Ipc>, BusError> {
    cleanup();
    CommandBus::<Ipc>::open(&cli.prefix, &node_name())
}

fn no_daemon(cli: &Cli) -> Failure {
    Failure::Bus(BusError::NoDaemon {
        prefix: cli.prefix.clone(),
    })
}

fn request_for(cli: &Cli) -> Result<Option<CommandRequest>, Failure> {
    Ok(Some(match &cli.command {
        CtlCommand::Heading { deg } => CommandRequest::set_heading(deg.to_radians()),
        CtlCommand::Speed { bl_s } => CommandRequest::set_speed(*bl_s),
        CtlCommand::Mode { mode } => CommandRequest::set_mode((*mode).into()),
        CtlCommand::Manual { fin_hz, tail_hz } => CommandRequest::manual(*fin_hz, *tail_hz),
        CtlCommand::Stop => CommandRequest::stop(),
        CtlCommand::Mission { file } => mission_request(file).map_err(Failure::BadInput)?,
        CtlCommand::Monitor { .. }
        | CtlCommand::Status { .. }
        | CtlCommand::Faults { .. }
        | CtlCommand::Record { .. }
        | CtlCommand::Export { .. }
        | CtlCommand::Plot { .. } => {
            return Ok(None);
        }
    }))
}

/// The upload request of the mission file `file` (scomberctl's and scomber-shore's `mission`),
/// or what is wrong with it.
pub fn mission_request(file: &std::path::Path) -> Result<CommandRequest, String> {
    let mission = Mission::load(file).map_err(|e| e.to_string())?;
    let waypoints = mission.waypoint_pairs().ok_or_else(|| {
        format!(
            "mission file {}: heading-leg missions are operator scripts (run them with \
             `scomber-plant sim`); only [[waypoint]] missions upload",
            file.display()
        )
    })?;
    CommandRequest::upload_mission(&waypoints).map_err(|r| {
        format!(
            "mission file {}: {} waypoints is {}: 1..={} per mission",
            file.display(),
            waypoints.len(),
            r.name(),
            crate::bus::messages::MAX_WAYPOINTS
        )
    })
}

fn run_inner(cli: &Cli, io: &mut Io<'_>) -> Result<i32, Failure> {
    let timeout = Duration::from_millis(cli.timeout_ms);
    if let CtlCommand::Export {
        file, events, out, ..
    } = &cli.command
    {
        return export(file, *events, out.as_deref(), io);
    }
    if let CtlCommand::Plot { file, out } = &cli.command {
        super::plot::plot(file, out).map_err(|e| Failure::BadInput(e.to_string()))?;
        writeln!(io.out, "wrote {}", out.display())?;
        return Ok(EXIT_OK);
    }
    // Build (and validate) the request before touching the bus.
    let request = request_for(cli)?;
    if let Some(request) = request {
        let mut bus = open_commands(cli)?;
        let reply = bus.send_command(&request, timeout)?;
        writeln!(io.out, "{}", view::reply_text(&reply))?;
        return Ok(if reply.is_accepted() {
            EXIT_OK
        } else {
            EXIT_REJECTED
        });
    }
    let mut bus = open(cli)?;
    match &cli.command {
        CtlCommand::Status { json } => {
            let state = first_state(cli, &mut bus, timeout)?;
            if *json {
                writeln!(io.out, "{}", view::state_json(&state))?;
            } else {
                writeln!(io.out, "{}", view::state_text(&state))?;
            }
            Ok(EXIT_OK)
        }
        CtlCommand::Faults { json } => {
            let state = first_state(cli, &mut bus, timeout)?;
            let recent: Vec<_> = bus
                .events()?
                .into_iter()
                .filter(|e| {
                    matches!(
                        e.kind(),
                        Some(EventKind::FaultRaised | EventKind::FaultCleared)
                    )
                })
                .collect();
            let active = view::fault_names(state.faults());
            if *json {
                let recent: Vec<_> = recent.iter().map(view::event_json).collect();
                let doc = serde_json::json!({"faults": active, "recent_events": recent});
                writeln!(io.out, "{doc}")?;
            } else {
                if active.is_empty() {
                    writeln!(io.out, "active faults: none")?;
                } else {
                    writeln!(io.out, "active faults: {}", active.join(", "))?;
                }
                for e in &recent {
                    writeln!(io.out, "  {}", view::event_text(e))?;
                }
            }
            Ok(EXIT_OK)
        }
        CtlCommand::Monitor { json, once } => monitor(cli, &mut bus, io, *json, *once, timeout),
        CtlCommand::Record { file, max_states } => {
            record(cli, &mut bus, io, file, *max_states, timeout)
        }
        _ => Ok(EXIT_OK),
    }
}

/// The newest state, waiting up to `timeout` for one; no publisher = no daemon.
fn first_state(
    cli: &Cli,
    bus: &mut MonitorBus<Ipc>,
    timeout: Duration,
) -> Result<VehicleState, Failure> {
    let deadline = Instant::now() + timeout;
    loop {
        if let Some(state) = bus.latest_state()? {
            return Ok(state);
        }
        if bus.state_publishers() == 0 {
            return Err(no_daemon(cli));
        }
        if Instant::now() >= deadline {
            return Err(Failure::Bus(BusError::Timeout {
                prefix: cli.prefix.clone(),
                timeout_ms: cli.timeout_ms,
            }));
        }
        std::thread::sleep(MONITOR_POLL);
    }
}

fn monitor(
    cli: &Cli,
    bus: &mut MonitorBus<Ipc>,
    io: &mut Io<'_>,
    json: bool,
    once: bool,
    timeout: Duration,
) -> Result<i32, Failure> {
    let first = first_state(cli, bus, timeout)?;
    let mut recent_events: Vec<String> = Vec::new();
    // The newest state not yet shown; text frames are drawn at most at REFRESH_PERIOD.
    let mut unshown = Some(first);
    let mut gate = screen::RefreshGate::new(screen::REFRESH_PERIOD);
    let mut first_frame = true;
    loop {
        let events = bus.events()?;
        if json {
            if !once {
                for e in &events {
                    writeln!(io.out, "{}", view::event_json(e))?;
                }
            }
        } else {
            recent_events.extend(events.iter().map(view::event_text));
            let excess = recent_events.len().saturating_sub(EVENTS_SHOWN);
            recent_events.drain(..excess);
        }
        if let Some(state) = unshown {
            if json {
                writeln!(io.out, "{}", view::state_json(&state))?;
                unshown = None;
            } else if gate.due(Instant::now()) {
                let mut lines = view::state_lines(&state);
                if !recent_events.is_empty() {
                    lines.push("recent events:".to_string());
                    lines.extend(recent_events.iter().map(|e| format!("  {e}")));
                }
                if io.out_is_terminal {
                    write!(io.out, "{}", screen::frame(&lines, first_frame))?;
                } else {
                    for line in &lines {
                        writeln!(io.out, "{}", screen::fit(line, screen::COLUMNS))?;
                    }
                    writeln!(io.out)?;
                }
                first_frame = false;
                unshown = None;
            }
            io.out.flush()?;
            if once && unshown.is_none() {
                return Ok(EXIT_OK);
            }
        }
        if io.stop.load(Ordering::Relaxed) {
            return Ok(EXIT_OK);
        }
        std::thread::sleep(if json { MONITOR_POLL } else { TEXT_POLL });
        // Keep only the newest of what arrived meanwhile.
        let newest = bus.latest_state()?;
        if newest.is_some() {
            unshown = newest;
        } else if unshown.is_none() && bus.state_publishers() == 0 {
            writeln!(
                io.err,
                "scomberctl: scomberd left the bus prefix {:?}",
                cli.prefix
            )?;
            return Ok(EXIT_NO_DAEMON);
        }
    }
}

fn record(
    cli: &Cli,
    bus: &mut MonitorBus<Ipc>,
    io: &mut Io<'_>,
    file: &std::path::Path,
    max_states: Option<u64>,
    timeout: Duration,
) -> Result<i32, Failure> {
    let first = first_state(cli, bus, timeout)?;
    let bad = |e: super::record::RecordError| Failure::BadInput(e.to_string());
    let mut recorder = Recorder::create(file).map_err(bad)?;
    let limit = max_states.unwrap_or(u64::MAX);
    let mut pending = vec![first];
    let mut daemon_left = false;
    loop {
        for e in bus.events()? {
            recorder.event(&e).map_err(bad)?;
        }
        for s in pending.drain(..) {
            if u64::from(recorder.counts().0) < limit {
                recorder.state(&s).map_err(bad)?;
            }
        }
        if u64::from(recorder.counts().0) >= limit || io.stop.load(Ordering::Relaxed) {
            break;
        }
        std::thread::sleep(MONITOR_POLL);
        pending = bus.states()?;
        if pending.is_empty() && bus.state_publishers() == 0 {
            daemon_left = true;
            break;
        }
    }
    let (states, events) = recorder.finish().map_err(bad)?;
    if daemon_left {
        writeln!(
            io.err,
            "scomberctl: scomberd left the bus prefix {:?}",
            cli.prefix
        )?;
    }
    writeln!(
        io.out,
        "recorded {states} states and {events} events to {}",
        file.display()
    )?;
    Ok(EXIT_OK)
}

fn export(
    file: &std::path::Path,
    events: bool,
    out: Option<&std::path::Path>,
    io: &mut Io<'_>,
) -> Result<i32, Failure> {
    let topic = if events { EVENTS_TOPIC } else { STATE_TOPIC };
    let (messages, damage) =
        read_topic_recovering(file, topic).map_err(|e| Failure::BadInput(e.to_string()))?;
    if let Some(damage) = damage {
        writeln!(io.err, "scomberctl: {damage}")?;
    }
    match out {
        Some(path) => {
            let mut f = std::fs::File::create(path)
                .map_err(|e| Failure::BadInput(format!("cannot create {}: {e}", path.display())))?;
            write_csv(&messages, &mut f)
                .map_err(|e| Failure::BadInput(format!("cannot write {}: {e}", path.display())))?;
        }
        None => write_csv(&messages, io.out)?,
    }
    Ok(EXIT_OK)
}
