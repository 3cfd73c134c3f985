//! scomber-gateway: publishes the vehicle bus's state and events on Zenoh, and answers commands
//! from shore when allowed (see the crate docs and `scomber-gateway --help`). Exits 0 on
//! SIGINT/SIGTERM, 2 on bad arguments (also: an allow-list without a TLS-only Zenoh config), 4
//! when the bus or the Zenoh session cannot be opened.

use std::io::IsTerminal;
use std::time::Duration;

use clap::Parser;
use scomber_daemon::bus::{CommandBus, CommandKind, Ipc, MonitorBus, monotonic_ns};
use scomber_gateway::command::{self, Gate, Refusal};
use scomber_gateway::forward::{Forwarder, Topic};
use scomber_gateway::keys::VehicleKeys;
use scomber_gateway::session::{ZenohArgs, command_transport};
use serde_json::Value;
use zenoh::Wait;
use zenoh::bytes::Encoding;
use zenoh::query::Query;

/// Publishes one vehicle's state (rate-limited) and events on Zenoh under
/// `scomber/<vehicle-id>/{state,events}`, as the JSON objects a recording holds, and answers
/// queries on `scomber/<vehicle-id>/command`: commands of the allow-list go to scomberd (only
/// with a TLS-only Zenoh config), everything else is refused with a reason.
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
    /// A command kind shore may send (repeatable): stop, set-heading, set-speed, set-mode,
    /// manual, upload-mission. None (the default): commands off. Needs a Zenoh config whose
    /// links are TLS only (`transport/link/protocols: ["tls"]`, `tls/` endpoints).
    #[arg(long, value_parser = kind)]
    allow_command: Vec<CommandKind>,
    /// How long a command waits for scomberd's reply, ms.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u64).range(1..=10_000))]
    command_timeout_ms: u64,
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

fn kind(text: &str) -> Result<CommandKind, String> {
    command::kind_named(text).ok_or_else(|| {
        let names: Vec<_> = CommandKind::ALL.iter().map(|k| k.name()).collect();
        format!(
            "{text:?} is not a command kind: one of {}",
            names.join(", ")
        )
    })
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
    let gate = Gate::allowing(&args.allow_command);
    if gate.enabled() {
        let transport = command_transport(&config)
            .map_err(|e| Failure::Usage(format!("--allow-command: {e}")))?;
        if !transport.mtls {
            tracing::warn!(
                "commands over TLS without mTLS: any client that trusts this vehicle's \
                 certificate may send the allowed kinds (set transport/link/tls/enable_mtls)"
            );
        }
        if !transport.access_control {
            tracing::warn!(
                "commands without Zenoh access control: every connected client may query \
                 the command key (configure access_control with cert_common_names)"
            );
        }
    }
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
    // Declared with commands off too: shore then hears why nothing happens.
    let commands = session
        .declare_queryable(keys.command.clone())
        .wait()
        .map_err(|e| runtime(&format!("zenoh queryable {}", keys.command), &e))?;
    let mut daemon = Daemon {
        prefix: &args.prefix,
        bus: None,
        timeout: Duration::from_millis(args.command_timeout_ms),
    };
    tracing::info!(
        prefix = %args.prefix,
        state = %keys.state,
        events = %keys.events,
        state_rate_hz = args.state_rate_hz,
        command = %keys.command,
        allowed_commands = ?gate.allowed_names(),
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
        while let Ok(Some(query)) = commands.try_recv() {
            answer(&query, &gate, &mut daemon);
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

/// scomberd's command service, attached on the first command that passes the gate.
struct Daemon<'a> {
    prefix: &'a str,
    bus: Option<CommandBus<Ipc>>,
    timeout: Duration,
}

impl Daemon<'_> {
    fn send(&mut self, request: &scomber_daemon::bus::CommandRequest) -> Value {
        if self.bus.is_none() {
            let name = format!("gateway-{}-cmd", std::process::id());
            match CommandBus::<Ipc>::open(self.prefix, &name) {
                Ok(bus) => self.bus = Some(bus),
                Err(e) => return Refusal::NoAnswer(format!("vehicle bus: {e}")).json(),
            }
        }
        let Some(bus) = self.bus.as_mut() else {
            return Refusal::NoAnswer("vehicle bus: no command client".to_string()).json();
        };
        match bus.send_command(request, self.timeout) {
            Ok(reply) => command::reply_json(&reply),
            Err(e) => Refusal::NoAnswer(e.to_string()).json(),
        }
    }
}

/// Checks one command query against the gate, passes it to scomberd if allowed, and replies
/// with the outcome (logged either way).
fn answer(query: &Query, gate: &Gate, daemon: &mut Daemon<'_>) {
    let payload = query.payload().map(|p| p.to_bytes()).unwrap_or_default();
    let reply = match gate.check(&payload) {
        Ok(request) => {
            let reply = daemon.send(&request);
            tracing::info!(
                kind = request.kind().map(CommandKind::name).unwrap_or("?"),
                accepted = reply["accepted"].as_bool().unwrap_or(false),
                reason = %reply["reason"],
                message = %reply["message"],
                "command from shore"
            );
            reply
        }
        Err(refusal) => {
            tracing::warn!(
                reason = refusal.name(),
                message = %refusal.message(),
                "command from shore refused"
            );
            refusal.json()
        }
    };
    if let Err(e) = query
        .reply(query.key_expr().clone(), reply.to_string())
        .encoding(Encoding::APPLICATION_JSON)
        .wait()
    {
        tracing::warn!(error = %e, "zenoh reply failed");
    }
}
