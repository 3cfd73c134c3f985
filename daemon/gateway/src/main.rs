//! scomber-gateway: publishes the vehicle bus's state and events on Zenoh (see the crate docs
//! and `scomber-gateway --help`). Exits 0 on SIGINT/SIGTERM, 2 on bad arguments, 4 when the
//! bus or the Zenoh session cannot be opened.

use std::io::IsTerminal;
use std::time::Duration;

use clap::Parser;
use scomber_daemon::bus::{Ipc, MonitorBus, monotonic_ns};
use scomber_gateway::forward::{Forwarder, Topic};
use scomber_gateway::keys::VehicleKeys;
use scomber_gateway::session::ZenohArgs;
use zenoh::Wait;
use zenoh::bytes::Encoding;

/// Publishes one vehicle's state (rate-limited) and events on Zenoh under
/// `scomber/<vehicle-id>/{state,events}`, as the JSON objects a recording holds.
#[derive(Debug, Parser)]
#[command(name = "scomber-gateway", version)]
struct Args {
    /// Bus service-name prefix (as in scomberd's config).
    #[arg(long, default_value = scomber_daemon::bus::DEFAULT_PREFIX)]
    prefix: String,
    /// This vehicle's id on Zenoh: one key chunk of A-Z a-z 0-9 _ -.
    #[arg(long)]
    vehicle_id: String,
    /// States published per second, Hz (the newest state of each period; events all go out).
    #[arg(long, default_value_t = 10.0, value_parser = rate)]
    state_rate_hz: f64,
    #[command(flatten)]
    zenoh: ZenohArgs,
}

fn rate(text: &str) -> Result<f64, String> {
    let hz: f64 = text.parse().map_err(|e| format!("{text:?}: {e}"))?;
    if hz.is_finite() && (0.1..=100.0).contains(&hz) {
        Ok(hz)
    } else {
        Err(format!("{text:?} is out of range: allowed [0.1, 100] Hz"))
    }
}

/// How often the bus is polled, and the longest a stop request waits.
const POLL: Duration = Duration::from_millis(5);

fn main() {
    let args = Args::parse();
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Warn);
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_env("SCOMBER_GATEWAY_LOG")
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .init();
    if let Err(e) = scomber_daemon::signals::install_stop_handler() {
        eprintln!("scomber-gateway: cannot install the SIGINT/SIGTERM handler: {e}");
    }
    let code = match run(&args) {
        Ok(()) => 0,
        Err(Failure::Usage(e)) => {
            eprintln!("scomber-gateway: {e}");
            2
        }
        Err(Failure::Runtime(e)) => {
            eprintln!("scomber-gateway: {e}");
            4
        }
    };
    std::process::exit(code);
}

enum Failure {
    Usage(String),
    Runtime(String),
}

fn run(args: &Args) -> Result<(), Failure> {
    let keys = VehicleKeys::new(&args.vehicle_id).map_err(|e| Failure::Usage(e.to_string()))?;
    let config = args.zenoh.config().map_err(Failure::Usage)?;
    let runtime = |what: &str, e: &dyn std::fmt::Display| Failure::Runtime(format!("{what}: {e}"));
    let mut bus = MonitorBus::<Ipc>::open(&args.prefix, &format!("gateway-{}", std::process::id()))
        .map_err(|e| runtime("vehicle bus", &e))?;
    let session = zenoh::open(config)
        .wait()
        .map_err(|e| runtime("zenoh session", &e))?;
    let declare = |key: &str| {
        session
            .declare_publisher(key.to_string())
            .encoding(Encoding::APPLICATION_JSON)
            .wait()
            .map_err(|e| runtime(&format!("zenoh publisher {key}"), &e))
    };
    let state_pub = declare(&keys.state)?;
    let events_pub = declare(&keys.events)?;
    tracing::info!(
        prefix = %args.prefix,
        state = %keys.state,
        events = %keys.events,
        state_rate_hz = args.state_rate_hz,
        zenoh_id = %session.zid(),
        "gateway running"
    );
    let mut forwarder = Forwarder::new(args.state_rate_hz);
    let mut published = 0u64;
    while !scomber_daemon::signals::stop_requested() {
        let states = bus.states().map_err(|e| runtime("vehicle bus", &e))?;
        let events = bus.events().map_err(|e| runtime("vehicle bus", &e))?;
        for message in forwarder.step(monotonic_ns(), &states, &events) {
            let publisher = match message.topic {
                Topic::State => &state_pub,
                Topic::Events => &events_pub,
            };
            // A put only queues for the network; a failure is the session's (closed), so say it
            // and go on: the vehicle never waits for shore.
            if let Err(e) = publisher.put(message.json.to_string()).wait() {
                tracing::warn!(error = %e, "zenoh put failed");
            } else {
                published += 1;
            }
        }
        std::thread::sleep(POLL);
    }
    tracing::info!(
        published,
        states_not_forwarded = forwarder.states_dropped,
        "gateway stopped"
    );
    Ok(())
}
