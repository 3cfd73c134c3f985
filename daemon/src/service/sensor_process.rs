//! The `main` of a sensor process (`scomber-ahrs`, `scomber-gnss`): load the daemon's
//! configuration, take the process's own table from it, answer `--check`, install the stop
//! handler and run the process's shell until SIGTERM/SIGINT. A bad or incomplete configuration
//! exits 2 with the reason on standard error, before any port or bus service opens.

use std::fmt::Display;
use std::path::Path;
use std::process::ExitCode;

use crate::service::config::DaemonConfig;
use crate::service::logging;

/// Runs the sensor process `name` configured by the `[table]` of `config` (`pick` takes it out
/// of the loaded configuration); `run` is its shell, given the bus prefix and the table.
pub fn main<T, R, E: Display>(
    name: &str,
    table: &str,
    config: &Path,
    check: bool,
    pick: impl FnOnce(&DaemonConfig) -> Option<T>,
    run: impl FnOnce(&str, &T) -> Result<R, E>,
) -> ExitCode {
    logging::init("info");
    let cfg = match DaemonConfig::load(config) {
        Ok(cfg) => cfg,
        Err(e) => {
            eprintln!("{name}: {e}");
            return ExitCode::from(2);
        }
    };
    let Some(own) = pick(&cfg) else {
        eprintln!(
            "{name}: config file {}: no [{table}] table",
            config.display()
        );
        return ExitCode::from(2);
    };
    if check {
        println!("{name}: {} is valid", config.display());
        return ExitCode::SUCCESS;
    }
    if let Err(e) = crate::signals::install_stop_handler() {
        eprintln!("{name}: cannot install signal handlers: {e}");
        return ExitCode::FAILURE;
    }
    match run(&cfg.bus.prefix, &own) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{name} under bus prefix {:?}: {e}", cfg.bus.prefix);
            ExitCode::FAILURE
        }
    }
}
