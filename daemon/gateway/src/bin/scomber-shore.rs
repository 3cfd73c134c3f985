//! scomber-shore: the shore side of scomber-gateway: `status`, `monitor`, `fleet`, `record` and
//! the commands (`stop`, `heading`, `speed`, `mode`, `manual`, `mission`) over Zenoh (what
//! `scomberctl` does over shared memory on the vehicle). Exit codes as scomberctl's: 0 done /
//! accepted, 1 rejected (by the daemon or the gateway), 2 no such vehicle heard or no reply in
//! time (or a usage error), 3 bad input (mission file, recording file), 4 Zenoh failure.

use std::io::Write;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use clap::{Parser, Subcommand};
use scomber_daemon::bus::{CommandRequest, monotonic_ns};
use scomber_daemon::ctl::ModeArg;
use scomber_daemon::ctl::record::Recorder;
use scomber_gateway::command;
use scomber_gateway::fleet::Fleet;
use scomber_gateway::keys::{self, VehicleKeys};
use scomber_gateway::session::ZenohArgs;
use serde_json::Value;
use zenoh::Wait;
use zenoh::sample::Sample;

/// Watch Scomber vehicles from shore through their gateways.
#[derive(Debug, Parser)]
#[command(name = "scomber-shore", version)]
struct Cli {
    #[command(flatten)]
    zenoh: ZenohArgs,
    /// How long to wait for the first state or a command's reply, ms.
    #[arg(long, global = true, default_value_t = 5000)]
    timeout_ms: u64,
    #[command(subcommand)]
    command: ShoreCommand,
}

#[derive(Debug, Subcommand)]
enum ShoreCommand {
    /// Print one vehicle's current state once.
    Status {
        #[arg(long)]
        vehicle: String,
        /// The state's JSON object (as a recording holds it) instead of a summary line.
        #[arg(long)]
        json: bool,
    },
    /// Print one vehicle's states and events as JSON lines (`{"type": "state"|"event", ...}`)
    /// until Ctrl-C / SIGTERM.
    Monitor {
        #[arg(long)]
        vehicle: String,
        /// Exit after the first state.
        #[arg(long)]
        once: bool,
    },
    /// List the vehicles heard within `--listen-ms`: age, mode, faults, battery.
    Fleet {
        #[arg(long, default_value_t = 2000)]
        listen_ms: u64,
        #[arg(long)]
        json: bool,
    },
    /// Record one vehicle's states and events to an MCAP file, as `scomberctl record` does,
    /// until Ctrl-C / SIGTERM (or `--max-states`); the file is finished and valid.
    Record {
        #[arg(long)]
        vehicle: String,
        #[arg(long)]
        out: PathBuf,
        /// Stop after this many states.
        #[arg(long)]
        max_states: Option<u64>,
    },
    /// Stop both motors, park the fins, mode idle.
    Stop {
        #[arg(long)]
        vehicle: String,
    },
    /// Hold heading DEG (degrees, counter-clockwise from world +x).
    Heading {
        #[arg(long)]
        vehicle: String,
        #[arg(allow_negative_numbers = true)]
        deg: f64,
    },
    /// Set the speed setpoint, body lengths per second.
    Speed {
        #[arg(long)]
        vehicle: String,
        #[arg(allow_negative_numbers = true)]
        bl_s: f64,
    },
    /// Switch mode.
    Mode {
        #[arg(long)]
        vehicle: String,
        mode: ModeArg,
    },
    /// Drive the motors directly (mode manual).
    Manual {
        #[arg(long)]
        vehicle: String,
        /// Fin-drive motor frequency, Hz; sign = direction (+ port / counter-clockwise).
        #[arg(long, allow_negative_numbers = true)]
        fin_hz: f64,
        /// Tail-beat frequency, Hz.
        #[arg(long, allow_negative_numbers = true)]
        tail_hz: f64,
    },
    /// Upload a mission file (TOML: `[[waypoint]]` x_m = .. y_m = ..).
    Mission {
        #[arg(long)]
        vehicle: String,
        file: PathBuf,
    },
}

enum Failure {
    Usage(String),
    NotHeard(String),
    BadInput(String),
    Zenoh(String),
}

fn main() {
    let cli = Cli::parse();
    if let Err(e) = scomber_daemon::signals::install_stop_handler() {
        eprintln!("scomber-shore: cannot install the SIGINT/SIGTERM handler: {e}");
    }
    let code = match run(&cli) {
        Ok(code) => code,
        Err(Failure::Usage(e) | Failure::NotHeard(e)) => {
            eprintln!("scomber-shore: {e}");
            2
        }
        Err(Failure::BadInput(e)) => {
            eprintln!("scomber-shore: {e}");
            3
        }
        Err(Failure::Zenoh(e)) => {
            eprintln!("scomber-shore: {e}");
            4
        }
    };
    std::process::exit(code);
}

fn json_of(sample: &Sample) -> Option<Value> {
    let text = sample.payload().try_to_string().ok()?;
    serde_json::from_str(&text).ok()
}

/// The bus request of a command subcommand (checked before any network), `None` for the others.
fn request_of(command: &ShoreCommand) -> Result<Option<(&str, CommandRequest)>, Failure> {
    Ok(Some(match command {
        ShoreCommand::Stop { vehicle } => (vehicle, CommandRequest::stop()),
        ShoreCommand::Heading { vehicle, deg } => {
            (vehicle, CommandRequest::set_heading(deg.to_radians()))
        }
        ShoreCommand::Speed { vehicle, bl_s } => (vehicle, CommandRequest::set_speed(*bl_s)),
        ShoreCommand::Mode { vehicle, mode } => (vehicle, CommandRequest::set_mode((*mode).into())),
        ShoreCommand::Manual {
            vehicle,
            fin_hz,
            tail_hz,
        } => (vehicle, CommandRequest::manual(*fin_hz, *tail_hz)),
        ShoreCommand::Mission { vehicle, file } => (
            vehicle,
            scomber_daemon::ctl::run::mission_request(file).map_err(Failure::BadInput)?,
        ),
        ShoreCommand::Status { .. }
        | ShoreCommand::Monitor { .. }
        | ShoreCommand::Fleet { .. }
        | ShoreCommand::Record { .. } => return Ok(None),
    }))
}

/// Sends `request` to `vehicle`'s gateway and prints its reply; the exit code.
fn send(
    session: &zenoh::Session,
    vehicle: &str,
    request: &CommandRequest,
    timeout: Duration,
    print: &mut dyn FnMut(String),
) -> Result<i32, Failure> {
    let zenoh = |e: zenoh::Error| Failure::Zenoh(format!("zenoh: {e}"));
    let keys = VehicleKeys::new(vehicle).map_err(|e| Failure::Usage(e.to_string()))?;
    let payload = command::request_json(request)
        .ok_or_else(|| Failure::Usage("a command's numbers must be finite".to_string()))?;
    let replies = session
        .get(&keys.command)
        .payload(payload.to_string())
        .timeout(timeout)
        .wait()
        .map_err(zenoh)?;
    // The first answer: one gateway serves a vehicle id.
    while let Ok(reply) = replies.recv() {
        let Ok(sample) = reply.result() else {
            continue;
        };
        let answer = json_of(sample).unwrap_or(Value::Null);
        let accepted = answer["accepted"].as_bool().unwrap_or(false);
        let message = answer["message"].as_str().unwrap_or("");
        print(if accepted {
            format!("accepted: {message}")
        } else {
            format!(
                "rejected by the {} ({}): {message}",
                answer["by"].as_str().unwrap_or("?"),
                answer["reason"].as_str().unwrap_or("?")
            )
        });
        return Ok(if accepted { 0 } else { 1 });
    }
    Err(Failure::NotHeard(format!(
        "no reply from vehicle {vehicle:?} within {} ms (is its gateway running and reachable, \
         and does its access control let this client query {}?)",
        timeout.as_millis(),
        keys.command
    )))
}

fn run(cli: &Cli) -> Result<i32, Failure> {
    let config = cli.zenoh.config().map_err(Failure::Usage)?;
    let request = request_of(&cli.command)?;
    let zenoh = |e: zenoh::Error| Failure::Zenoh(format!("zenoh: {e}"));
    let session = zenoh::open(config).wait().map_err(zenoh)?;
    let timeout = Duration::from_millis(cli.timeout_ms);
    let mut out = std::io::stdout().lock();
    let mut print = |line: String| {
        // A closed pipe (`| head`) ends the output, not the tool with a panic.
        let _ = writeln!(out, "{line}");
        let _ = out.flush();
    };
    if let Some((vehicle, request)) = request {
        return send(&session, vehicle, &request, timeout, &mut print);
    }
    match &cli.command {
        ShoreCommand::Status { vehicle, json } => {
            let keys = VehicleKeys::new(vehicle).map_err(|e| Failure::Usage(e.to_string()))?;
            let states = session
                .declare_subscriber(&keys.state)
                .wait()
                .map_err(zenoh)?;
            let sample = states
                .recv_timeout(timeout)
                .map_err(zenoh)?
                .ok_or_else(|| not_heard(vehicle, timeout))?;
            let state = json_of(&sample).unwrap_or(Value::Null);
            print(if *json {
                state.to_string()
            } else {
                summary(vehicle, &state)
            });
        }
        ShoreCommand::Monitor { vehicle, once } => {
            let (states, events) = vehicle_feed(&session, vehicle)?;
            let started = Instant::now();
            let mut heard = false;
            while !scomber_daemon::signals::stop_requested() {
                while let Some(e) = events.try_recv().map_err(zenoh)? {
                    print(json_of(&e).unwrap_or(Value::Null).to_string());
                }
                if let Some(s) = states
                    .recv_timeout(Duration::from_millis(50))
                    .map_err(zenoh)?
                {
                    heard = true;
                    print(json_of(&s).unwrap_or(Value::Null).to_string());
                    if *once {
                        break;
                    }
                }
                if !heard && started.elapsed() > timeout {
                    return Err(not_heard(vehicle, timeout));
                }
            }
        }
        ShoreCommand::Fleet { listen_ms, json } => {
            let states = session
                .declare_subscriber(keys::ALL_STATES)
                .wait()
                .map_err(zenoh)?;
            let mut fleet = Fleet::default();
            let end = Instant::now() + Duration::from_millis(*listen_ms);
            while !scomber_daemon::signals::stop_requested() {
                let left = end.saturating_duration_since(Instant::now());
                if left.is_zero() {
                    break;
                }
                if let Some(s) = states.recv_timeout(left).map_err(zenoh)?
                    && let Some(state) = json_of(&s)
                {
                    fleet.observe(s.key_expr().as_str(), state, monotonic_ns());
                }
            }
            let rows = fleet.rows(monotonic_ns());
            if *json {
                print(Value::from(rows.iter().map(|r| r.json()).collect::<Vec<_>>()).to_string());
            } else if rows.is_empty() {
                print(format!("no vehicle heard within {listen_ms} ms"));
            } else {
                rows.iter().for_each(|r| print(r.text()));
            }
        }
        ShoreCommand::Record {
            vehicle,
            out,
            max_states,
        } => {
            let (states, events) = vehicle_feed(&session, vehicle)?;
            let first = states
                .recv_timeout(timeout)
                .map_err(zenoh)?
                .ok_or_else(|| not_heard(vehicle, timeout))?;
            let bad =
                |e: scomber_daemon::ctl::record::RecordError| Failure::BadInput(e.to_string());
            let mut recorder = Recorder::create(out).map_err(bad)?;
            let limit = max_states.unwrap_or(u64::MAX);
            let mut next = Some(first);
            while !scomber_daemon::signals::stop_requested()
                && u64::from(recorder.counts().0) < limit
            {
                while let Some(e) = events.try_recv().map_err(zenoh)? {
                    if let Some(event) = json_of(&e) {
                        recorder.recorded_event(&event).map_err(bad)?;
                    }
                }
                if let Some(state) = next.take().as_ref().and_then(json_of) {
                    recorder.recorded_state(&state).map_err(bad)?;
                }
                next = states
                    .recv_timeout(Duration::from_millis(50))
                    .map_err(zenoh)?;
            }
            let (n_states, n_events) = recorder.finish().map_err(bad)?;
            print(format!(
                "recorded {n_states} states and {n_events} events to {}",
                out.display()
            ));
        }
        ShoreCommand::Stop { .. }
        | ShoreCommand::Heading { .. }
        | ShoreCommand::Speed { .. }
        | ShoreCommand::Mode { .. }
        | ShoreCommand::Manual { .. }
        | ShoreCommand::Mission { .. } => {}
    }
    Ok(0)
}

/// Subscribers to one vehicle's state and events (what `monitor` and `record` take).
type Feed = zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<Sample>>;

fn vehicle_feed(session: &zenoh::Session, vehicle: &str) -> Result<(Feed, Feed), Failure> {
    let keys = VehicleKeys::new(vehicle).map_err(|e| Failure::Usage(e.to_string()))?;
    let subscribe = |key: &str| {
        session
            .declare_subscriber(key.to_string())
            .wait()
            .map_err(|e| Failure::Zenoh(format!("zenoh: {e}")))
    };
    Ok((subscribe(&keys.state)?, subscribe(&keys.events)?))
}

fn not_heard(vehicle: &str, timeout: Duration) -> Failure {
    Failure::NotHeard(format!(
        "no state from vehicle {vehicle:?} within {} ms (is its gateway running and reachable?)",
        timeout.as_millis()
    ))
}

/// `fish-1  mode heading-hold  heading 12.0°  speed 0.25 BL/s  battery 15.8 V  faults none`.
fn summary(vehicle: &str, s: &Value) -> String {
    let num = |key: &str, scale: f64, unit: &str| {
        s[key]
            .as_f64()
            .map_or_else(|| "?".to_string(), |v| format!("{:.2}{unit}", v * scale))
    };
    let faults = s["faults"]
        .as_array()
        .filter(|a| !a.is_empty())
        .map_or_else(
            || "none".to_string(),
            |a| {
                a.iter()
                    .filter_map(Value::as_str)
                    .collect::<Vec<_>>()
                    .join(",")
            },
        );
    format!(
        "{vehicle}  mode {}  heading {}  speed {}  battery {}  faults {faults}",
        s["mode"].as_str().unwrap_or("unknown"),
        num("heading_rad", 180.0 / std::f64::consts::PI, "°"),
        num("speed_bl_s", 1.0, " BL/s"),
        num("battery_v", 1.0, " V"),
    )
}
