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
        #[arg(allow_negative_numbers = true, value_parser = finite)]
        deg: f64,
    },
    /// Set the speed setpoint, body lengths per second.
    Speed {
        #[arg(allow_negative_numbers = true, value_parser = finite)]
        bl_s: f64,
    },
    /// Upload a mission file (TOML: `[[waypoint]]` x_m = .. y_m = ..).
    Mission { file: PathBuf },
    /// Switch mode.
    Mode { mode: ModeArg },
    /// Drive the motors directly (mode manual).
    Manual {
        /// Fin-drive motor frequency, Hz; sign = direction (+ port / counter-clockwise).
        #[arg(long, allow_negative_numbers = true, value_parser = finite)]
        fin_hz: f64,
        /// Tail-beat frequency, Hz.
        #[arg(long, allow_negative_numbers = true, value_parser = finite)]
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

/// A command's number: any finite value; negative numbers with or without `--` (`heading -90`,
/// `heading -- -90`; what does not look like a number, e.g. `-inf`, needs the `--`). NaN and
/// infinities are refused here, before the bus.
fn finite(text: &str) -> Result<f64, String> {
    let value: f64 = text
        .trim()
        .parse()
        .map_err(|e| format!("{text:?} is not a number ({e})"))?;
    if value.is_finite() {
        Ok(value)
    } else {
        Err(format!("{text:?} is not finite: give a finite number"))
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    fn heading(args: &[&str]) -> Result<f64, String> {
        let argv = [&["scomberctl", "heading"], args].concat();
        match Cli::try_parse_from(argv)
            .map_err(|e| e.to_string())?
            .command
        {
            CtlCommand::Heading { deg } => Ok(deg),
            other => panic!("parsed as {other:?}"),
        }
    }

    #[test]
    fn negative_numbers_parse_with_or_without_a_double_dash() {
        assert_eq!(heading(&["-90"]), Ok(-90.0));
        assert_eq!(heading(&["--", "-90"]), Ok(-90.0));
        assert_eq!(heading(&["-0.001"]), Ok(-0.001));
        let cli =
            Cli::try_parse_from(["scomberctl", "manual", "--fin-hz", "-1.5", "--tail-hz", "2"])
                .expect("negative --fin-hz");
        assert!(matches!(
            cli.command,
            CtlCommand::Manual { fin_hz, tail_hz } if fin_hz == -1.5 && tail_hz == 2.0
        ));
    }

    #[test]
    fn non_finite_numbers_are_refused_with_a_clear_message() {
        for bad in [&["--", "-inf"][..], &["inf"], &["NaN"], &["--", "-NaN"]] {
            let err = heading(bad).expect_err("refused");
            assert!(err.contains("is not finite"), "{bad:?}: {err}");
        }
        // Without `--`, clap takes `-inf` for options and says to use `--`.
        let err = heading(&["-inf"]).expect_err("refused");
        assert!(err.contains("use '-- "), "{err}");
        let err = heading(&["north"]).expect_err("refused");
        assert!(err.contains("is not a number"), "{err}");
        let speed = Cli::try_parse_from(["scomberctl", "speed", "--", "-inf"]);
        assert!(speed.is_err_and(|e| e.to_string().contains("is not finite")));
    }
}
