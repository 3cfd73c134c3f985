//! scomber-ahrs: the serial AHRS driver. See the README ("Deploying on a vehicle") and
//! `scomber-ahrs --help`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use scomber_daemon::ahrs::shell;
use scomber_daemon::service::config::DaemonConfig;
use scomber_daemon::service::logging;

/// Reads a serial AHRS (VectorNav VN-100 `$VNYMR`, or NMEA 0183 `HDT`/`HDG` + `ROT`) and
/// publishes its heading and yaw rate as IMU samples on `<bus.prefix>/imu`.
#[derive(Debug, Parser)]
#[command(version)]
struct Args {
    /// The daemon's configuration file; its `[ahrs]` table configures the driver.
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
            eprintln!("scomber-ahrs: {e}");
            return ExitCode::from(2);
        }
    };
    let Some(ahrs) = cfg.ahrs else {
        eprintln!(
            "scomber-ahrs: config file {}: no [ahrs] table",
            args.config.display()
        );
        return ExitCode::from(2);
    };
    if args.check {
        println!("scomber-ahrs: {} is valid", args.config.display());
        return ExitCode::SUCCESS;
    }
    if let Err(e) = scomber_daemon::signals::install_stop_handler() {
        eprintln!("scomber-ahrs: cannot install signal handlers: {e}");
        return ExitCode::FAILURE;
    }
    match shell::run(&cfg.bus.prefix, &ahrs) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("cannot open the bus under {:?}: {e}", cfg.bus.prefix);
            ExitCode::FAILURE
        }
    }
}
