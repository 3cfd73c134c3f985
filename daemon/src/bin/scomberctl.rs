//! scomberctl: watch and command scomberd over the shared-memory bus. See `scomberctl --help`.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::Parser;
use scomber_daemon::ctl::{Cli, Io, run};

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn request_stop(_signal: libc::c_int) {
    STOP.store(true, Ordering::Relaxed);
}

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
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(
            libc::SIGINT,
            request_stop as *const () as libc::sighandler_t,
        );
        libc::signal(
            libc::SIGTERM,
            request_stop as *const () as libc::sighandler_t,
        );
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
            stop: &STOP,
            out_is_terminal,
        },
    );
    std::process::exit(code);
}
