//! scomber-gnss: the GNSS position-fix source. See the README ("Deploying on a vehicle") and
//! `scomber-gnss --help`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use scomber_daemon::gnss::shell;
use scomber_daemon::service::sensor_process;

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
    sensor_process::main(
        "scomber-gnss",
        "gnss",
        &args.config,
        args.check,
        |cfg| cfg.gnss.clone(),
        shell::run,
    )
}
