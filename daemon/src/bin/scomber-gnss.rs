//! scomber-gnss: the GNSS position-fix source. See the README ("Deploying on a vehicle") and
//! `scomber-gnss --help`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use scomber_daemon::gnss::shell;
use scomber_daemon::service::config::DaemonConfig;
use scomber_daemon::service::logging;

/// Reads a GNSS receiver (NMEA 0183 `GGA`, `RMC`) and publishes its fixes in the world frame
/// (from `[gnss]` origin) as position fixes on `<bus.prefix>/position_fix`.
#[derive(Debug, Parser)]
#[command(version)]
struct Args {
    /// The daemon's configuration file; its `[gnss]` table configures the fix source.
    #[arg(long, value_name = "FILE")]
    config: PathBuf,
    /// Validate the configuration and exit.
    #[arg(long)]
    check: bool,
}

fn main() -> ExitCode {
    let args = Args::parse();
    logging::init("info");
    let cfg = match DaemonConfig::load(&args.config) {
        Ok(cfg) => cfg,
        Err(e) => {
            eprintln!("scomber-gnss: {e}");
            return ExitCode::from(2);
        }
    };
    let Some(gnss) = cfg.gnss else {
        eprintln!(
            "scomber-gnss: config file {}: no [gnss] table",
            args.config.display()
        );
        return ExitCode::from(2);
    };
    if args.check {
        println!("scomber-gnss: {} is valid", args.config.display());
        return ExitCode::SUCCESS;
    }
    if let Err(e) = scomber_daemon::signals::install_stop_handler() {
        eprintln!("scomber-gnss: cannot install signal handlers: {e}");
        return ExitCode::FAILURE;
    }
    match shell::run(&cfg.bus.prefix, &gnss) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("scomber-gnss under {:?}: {e}", cfg.bus.prefix);
            ExitCode::FAILURE
        }
    }
}
