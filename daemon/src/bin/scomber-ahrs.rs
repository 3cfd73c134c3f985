//! scomber-ahrs: the serial AHRS driver. See the README ("Deploying on a vehicle") and
//! `scomber-ahrs --help`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use scomber_daemon::ahrs::shell;
use scomber_daemon::service::sensor_process;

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
    sensor_process::main(
        "scomber-ahrs",
        "ahrs",
        &args.config,
        args.check,
        |cfg| cfg.ahrs.clone(),
        shell::run,
    )
}
