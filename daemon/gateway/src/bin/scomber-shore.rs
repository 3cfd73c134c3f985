//! scomber-shore: the shore side of scomber-gateway: `status`, `monitor` and `fleet` over Zenoh
//! (what `scomberctl` does over shared memory on the vehicle). Exit codes as scomberctl's:
//! 0 done, 2 no such vehicle heard in time (or a usage error), 4 Zenoh failure.

use std::io::Write;
use std::time::{Duration, Instant};

use clap::{Parser, Subcommand};
use scomber_daemon::bus::monotonic_ns;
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
    /// How long to wait for the first state, ms.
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
}

enum Failure {
    Usage(String),
    NotHeard(String),
    Zenoh(String),
}

fn main() {
    let cli = Cli::parse();
    if let Err(e) = scomber_daemon::signals::install_stop_handler() {
        eprintln!("scomber-shore: cannot install the SIGINT/SIGTERM handler: {e}");
    }
    let code = match run(&cli) {
        Ok(()) => 0,
        Err(Failure::Usage(e) | Failure::NotHeard(e)) => {
            eprintln!("scomber-shore: {e}");
            2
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

fn run(cli: &Cli) -> Result<(), Failure> {
    let config = cli.zenoh.config().map_err(Failure::Usage)?;
    let zenoh = |e: zenoh::Error| Failure::Zenoh(format!("zenoh: {e}"));
    let session = zenoh::open(config).wait().map_err(zenoh)?;
    let timeout = Duration::from_millis(cli.timeout_ms);
    let mut out = std::io::stdout().lock();
    let mut print = |line: String| {
        // A closed pipe (`| head`) ends the output, not the tool with a panic.
        let _ = writeln!(out, "{line}");
        let _ = out.flush();
    };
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
            let keys = VehicleKeys::new(vehicle).map_err(|e| Failure::Usage(e.to_string()))?;
            let states = session
                .declare_subscriber(&keys.state)
                .wait()
                .map_err(zenoh)?;
            let events = session
                .declare_subscriber(&keys.events)
                .wait()
                .map_err(zenoh)?;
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
    }
    Ok(())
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
