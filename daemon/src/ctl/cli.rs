//! scomberctl's command line (clap).

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

use crate::bus::DEFAULT_PREFIX;
use crate::vocabulary::Mode;

/// Operator tool for scomberd: watch the vehicle and command it over the shared-memory bus.
///
/// Exit codes: 0 accepted / done, 1 rejected by the daemon, 2 no scomberd on the bus prefix
/// (or a usage error), 3 bad input (e.g. mission file), 4 bus failure or no answer in time.
#[derive(Debug, Parser)]
#[command(name = "scomberctl", version)]
pub struct Cli {
    /// Bus service-name prefix (as in scomberd's config).
    #[arg(long, global = true, default_value = DEFAULT_PREFIX)]
    pub prefix: String,
    /// How long to wait for the daemon's reply or first state, ms.
    #[arg(long, global = true, default_value_t = 2000)]
    pub timeout_ms: u64,
    #[command(subcommand)]
    pub command: CtlCommand,
}

#[derive(Debug, Subcommand)]
pub enum CtlCommand {
    /// Live view of the vehicle state, redrawn in place at most 10 times a second (`--json`:
    /// every state).
    Monitor {
        /// One JSON object per line (states and events, each with a "type").
        #[arg(long)]
        json: bool,
        /// Print the first state and exit.
        #[arg(long)]
        once: bool,
    },
    /// Print the current state once.
    Status {
        #[arg(long)]
        json: bool,
    },
    /// Print the active faults and recent fault events.
    Faults {
        #[arg(long)]
        json: bool,
    },
    /// Hold heading DEG (degrees, counter-clockwise from world +x).
    Heading {
        #[arg(allow_negative_numbers = true)]
        deg: f64,
    },
    /// Set the speed setpoint, body lengths per second.
    Speed {
        #[arg(allow_negative_numbers = true)]
        bl_s: f64,
    },
    /// Upload a mission file (TOML: [[waypoint]] x_m = .. y_m = ..).
    Mission { file: PathBuf },
    /// Switch mode.
    Mode { mode: ModeArg },
    /// Drive the motors directly (mode manual).
    Manual {
        /// Fin-drive motor frequency, Hz; sign = direction (+ port / counter-clockwise).
        #[arg(long, allow_negative_numbers = true)]
        fin_hz: f64,
        /// Tail-beat frequency, Hz.
        #[arg(long, allow_negative_numbers = true)]
        tail_hz: f64,
    },
    /// Stop both motors, park the fins, mode idle.
    Stop,
    /// Record states and events to an MCAP file (JSON messages with JSON Schemas, opens in
    /// Foxglove) until Ctrl-C / SIGTERM; the file is finished and valid.
    Record {
        file: PathBuf,
        /// Stop after this many states.
        #[arg(long)]
        max_states: Option<u64>,
    },
    /// Plot a recording: path, heading against setpoint, fin activity, motor frequencies.
    Plot {
        file: PathBuf,
        /// PNG file to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// Export a recording.
    Export {
        file: PathBuf,
        /// As CSV (one row per message, nested fields as `a.b` columns).
        #[arg(long, required = true)]
        csv: bool,
        /// Export the events instead of the states.
        #[arg(long)]
        events: bool,
        /// Write here instead of standard output.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModeArg {
    Idle,
    HeadingHold,
    Mission,
    Manual,
}

impl From<ModeArg> for Mode {
    fn from(m: ModeArg) -> Mode {
        match m {
            ModeArg::Idle => Mode::Idle,
            ModeArg::HeadingHold => Mode::HeadingHold,
            ModeArg::Mission => Mode::Mission,
            ModeArg::Manual => Mode::Manual,
        }
    }
}
