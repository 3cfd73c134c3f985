//! Tracing set-up that suits the systemd journal: no colour and no timestamps (the journal adds
//! its own) when standard error is not a terminal; `RUST_LOG` overrides the default level.

use std::io::IsTerminal;

/// Installs the global subscriber; a second call is a no-op. iceoryx2's own console logger
/// reports warnings and errors unless `IOX2_LOG_LEVEL` says otherwise (its info level narrates
/// routine work).
pub fn init(default_level: &str) {
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Warn);
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default_level));
    let terminal = std::io::stderr().is_terminal();
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(terminal)
        .with_target(false);
    let result = if terminal {
        builder.try_init()
    } else {
        builder.without_time().try_init()
    };
    // Already installed (tests, or a library caller): keep the first.
    let _ = result;
}
