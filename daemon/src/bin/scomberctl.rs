//! scomberctl: watch and command scomberd over the shared-memory bus. See `scomberctl --help`.

use std::io::IsTerminal;

use clap::Parser;
use scomber_daemon::ctl::{Cli, Io, run};

fn main() {
    let cli = Cli::parse();
    // iceoryx2 reports warnings and errors unless IOX2_LOG_LEVEL says otherwise.
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Warn);
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_env("SCOMBERCTL_LOG")
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .init();
    // SIGINT/SIGTERM end the monitor cleanly (ports and node released, nothing stale).
    if let Err(e) = scomber_daemon::signals::install_stop_handler() {
        eprintln!("scomberctl: cannot install the SIGINT/SIGTERM handler: {e}");
    }
    let stdout = std::io::stdout();
    let out_is_terminal = stdout.is_terminal();
    let mut out = stdout.lock();
    let mut err = std::io::stderr();
    let code = run(
        &cli,
        &mut Io {
            out: &mut out,
            err: &mut err,
            stop: &scomber_daemon::signals::STOP_REQUESTED,
            out_is_terminal,
        },
    );
    std::process::exit(code);
}
